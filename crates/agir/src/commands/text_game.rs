//! The text games of `agir train` / `agir eval` / `agir repro dqn-f-text`: the game a config
//! names (a file, or one generated from its parameters), as a DQN-ready environment.

use std::path::Path;
use std::sync::Arc;

use agir_learn::dqn::{DqnConfig, ObsLayout, TokenBytes};
use agir_text::{ActionSet, Game, RewardKind, TextEnv, TextEnvConfig, Vocabulary};
use anyhow::{bail, Context, Result};

/// A text game ready for DQN: the environment, its replay layout and the game's JSON (saved
/// beside a run so that it can be evaluated and replayed).
pub struct TextGame {
    /// The environment (token observations as replay bytes).
    pub env: TokenBytes<TextEnv>,
    /// The observation layout of the Q-network.
    pub layout: ObsLayout,
    /// The game JSON played.
    pub json: String,
}

/// The game JSON a config names: `env.text.game` read from disk, or a generated game.
pub fn game_json(cfg: &DqnConfig) -> Result<String> {
    let t = &cfg.env.text;
    if !t.game.is_empty() {
        return std::fs::read_to_string(&t.game)
            .with_context(|| format!("env.text.game: cannot read {}", t.game));
    }
    let gen = agir_text::generate::GenerateConfig {
        world_size: t.world_size,
        nb_objects: t.nb_objects,
        quest_length: t.quest_length,
        seed: t.game_seed,
        one_object_quest: t.one_object_quest,
        ..agir_text::generate::GenerateConfig::default()
    };
    agir_text::generate::generate(&gen)
        .map(|g| g.to_json_string())
        .map_err(|e| anyhow::anyhow!("generating the game: {e}"))
}

/// The environment of `json` as `cfg` presents it.
pub fn from_json(cfg: &DqnConfig, json: String) -> Result<TextGame> {
    let t = &cfg.env.text;
    let game = Arc::new(Game::from_json_str(&json).map_err(|e| anyhow::anyhow!("the game: {e}"))?);
    let vocab = Arc::new(Vocabulary::for_game_json(&json).map_err(|e| anyhow::anyhow!("{e}"))?);
    let env_cfg = TextEnvConfig {
        actions: match t.actions.as_str() {
            "verb-object" => ActionSet::VerbObject,
            "templates" => ActionSet::Templates,
            other => bail!("env.text.actions: unknown `{other}`"),
        },
        reward: match t.reward.as_str() {
            "intermediate" => RewardKind::Intermediate,
            "score" => RewardKind::Score,
            other => bail!("env.text.reward: unknown `{other}`"),
        },
        tokens: t.tokens,
        max_steps: cfg.env.max_steps,
    };
    let vocab_len = vocab.len();
    let env = TextEnv::new(game, vocab, env_cfg).map_err(|e| anyhow::anyhow!("{e}"))?;
    let env = TokenBytes::new(env).map_err(|e| anyhow::anyhow!(e))?;
    let layout = env.layout(vocab_len);
    Ok(TextGame { env, layout, json })
}

/// The game of a config.
pub fn build(cfg: &DqnConfig) -> Result<TextGame> {
    from_json(cfg, game_json(cfg)?)
}

/// The game of a run directory (the `game.json` saved when it was trained).
pub fn of_run(cfg: &DqnConfig, dir: &Path) -> Result<TextGame> {
    let path = dir.join("game.json");
    let json = std::fs::read_to_string(&path)
        .with_context(|| format!("{} has no game.json", dir.display()))?;
    from_json(cfg, json)
}
