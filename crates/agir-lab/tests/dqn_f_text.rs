//! DQN and DQN-F on a generated text game at smoke scale (thesis 2.5.2, Fig. 2.9): the frontier
//! loss keeps the agent off the commands the game refuses while it learns.

use std::sync::Arc;

use agir_core::wrappers::Packed;
use agir_learn::dqn::{train_agent_on, DqnConfig, RunOptions};
use agir_text::generate::{generate, GenerateConfig};
use agir_text::{Game, TextEnv, TextEnvConfig, Vocabulary};

fn config(frontier: bool) -> DqnConfig {
    let preset = agir_lab::presets::shipped("dqn-f-text").unwrap();
    let mut cfg = agir_lab::RunConfig::from_toml(preset.text)
        .and_then(agir_lab::RunConfig::into_dqn)
        .unwrap();
    cfg.total_frames = 2500;
    cfg.eps_decay_frames = 1250;
    cfg.learning_starts = 300;
    cfg.eval_episodes = 3;
    cfg.log_every = 250;
    if !frontier {
        cfg.frontier = None;
    }
    cfg
}

fn env(cfg: &DqnConfig) -> Packed<TextEnv> {
    let t = &cfg.env.text;
    let json = generate(&GenerateConfig {
        world_size: t.world_size,
        nb_objects: t.nb_objects,
        quest_length: t.quest_length,
        seed: t.game_seed,
        one_object_quest: t.one_object_quest,
        ..GenerateConfig::default()
    })
    .unwrap()
    .to_json_string();
    let game = Arc::new(Game::from_json_str(&json).unwrap());
    let vocab = Arc::new(Vocabulary::for_game_json(&json).unwrap());
    let env_cfg = TextEnvConfig {
        tokens: t.tokens,
        max_steps: cfg.env.max_steps,
        ..TextEnvConfig::default()
    };
    Packed::new(TextEnv::new(game, vocab, env_cfg).unwrap())
}

#[test]
fn dqn_f_takes_fewer_refused_commands_than_dqn_on_a_text_game() {
    let mut forbidden = Vec::new();
    for frontier in [false, true] {
        let cfg = config(frontier);
        let mut e = env(&cfg);
        let mut probe = e.clone();
        let (out, _) = train_agent_on(&cfg, &mut e, &mut probe, RunOptions::default()).unwrap();
        assert_eq!(out.snapshots[0].q.len(), 46, "the thesis' 46 actions");
        let last = out.curve.last().unwrap().forbidden_per_episode;
        forbidden.push((last, out.eval_forbidden_per_episode()));
    }
    let msg = format!(
        "forbidden per episode (training window, greedy): DQN {:?}, DQN-F {:?}",
        forbidden[0], forbidden[1]
    );
    eprintln!("{msg}");
    // Fig. 2.9 (left): refused commands taken while learning, over the last 100 episodes.
    assert!(forbidden[1].0 < 0.5 * forbidden[0].0, "{msg}");
    assert!(forbidden[1].1 <= forbidden[0].1, "{msg}");
}
