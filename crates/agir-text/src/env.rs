//! A text game as a reinforcement-learning environment (thesis 2.5.2): observations are the
//! game's feedback, the room description and the inventory as token ids; actions are a fixed
//! list of commands; the feedback says which commands the game refused.
//!
//! Which signal DQN-F learns from: [`Feedback::rejected`] is "the game refused the command" —
//! a parser error or an action that failed (`You can't see any such thing.`, `That's already
//! open.`): no logic action fired. That is what the game itself tells a player, the analogue of
//! ForbiddenRooms' rejection, and the state is unchanged whenever it is set. The authors' code
//! instead flagged a step when the set of admissible commands was the same after it as before
//! (TextWorld does not say "refused"), which also flags `look`, `examine` and `inventory`;
//! [`TextEnv::admissible_unchanged`] gives that signal for comparison.

use std::collections::HashMap;
use std::sync::Arc;

use agir_core::{ActionSpace, DType, Env, Feedback, ObservationSpace, SpaceError, Step};

use crate::parser::ParsedCommand;
use crate::vocab::Vocabulary;
use crate::{Game, Session};

/// The verbs of the verb-object action space, in its order.
pub const ACTION_VERBS: [&str; 6] = ["close", "drop", "eat", "examine", "open", "take"];

/// The four moves, appended to the verb-object action space.
pub const MOVES: [&str; 4] = ["go north", "go south", "go east", "go west"];

/// Which commands the agent chooses from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ActionSet {
    /// Every verb of [`ACTION_VERBS`] with every object name (in the game's order), then the
    /// four moves: 46 commands in the thesis' games (7 objects).
    VerbObject,
    /// Every command template instantiated with type-compatible objects (TextWorld's
    /// `possible_admissible_commands`), two-object commands (`unlock X with Y`) included.
    Templates,
}

/// The reward the environment pays.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RewardKind {
    /// TextWorld's intermediate reward: +1 for a step that shortens the winning policy, -1 for
    /// one that lengthens it, 1 on winning (the authors' setting).
    Intermediate,
    /// The score change: 1 on winning, else 0.
    Score,
}

/// How a game is presented to an agent.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TextEnvConfig {
    /// The commands.
    pub actions: ActionSet,
    /// The reward.
    pub reward: RewardKind,
    /// Tokens kept of each of the three texts.
    pub tokens: usize,
    /// Steps per episode (the authors' wrapper: 100).
    pub max_steps: u32,
}

impl Default for TextEnvConfig {
    fn default() -> Self {
        TextEnvConfig {
            actions: ActionSet::VerbObject,
            reward: RewardKind::Intermediate,
            tokens: 64,
            max_steps: 100,
        }
    }
}

/// The most tokens kept of each text (the thesis keeps 64; a game's longest text is a few
/// hundred words).
pub const MAX_TOKENS: usize = 1 << 16;

/// The texts of an observation, in order.
pub const FIELDS: [&str; 3] = ["feedback", "description", "inventory"];

/// A text game as an [`Env`]: observations `[3, tokens]` token ids (feedback, description,
/// inventory; padded with 0), discrete actions over a fixed command list.
#[derive(Clone, Debug)]
pub struct TextEnv {
    game: Arc<Game>,
    vocab: Arc<Vocabulary>,
    cfg: TextEnvConfig,
    commands: Vec<String>,
    parsed: Vec<ParsedCommand>,
    index: HashMap<String, usize>,
    session: Session,
    steps: u32,
    before: Vec<crate::logic::Fact>,
    admissible_before: Vec<crate::ActionInst>,
    admissible_after: Vec<crate::ActionInst>,
    admissible_unchanged: bool,
    last_feedback: String,
    description: String,
    inventory: String,
}

/// Why an environment could not be built.
#[derive(Debug, thiserror::Error)]
pub enum TextEnvError {
    /// The configuration is unusable.
    #[error("{0}")]
    Config(String),
}

impl TextEnv {
    /// An environment on `game`, tokenizing with `vocab` (build it with
    /// [`Vocabulary::for_game_json`] or share one across games).
    pub fn new(
        game: Arc<Game>,
        vocab: Arc<Vocabulary>,
        cfg: TextEnvConfig,
    ) -> Result<TextEnv, TextEnvError> {
        if cfg.tokens == 0 || cfg.tokens > MAX_TOKENS {
            return Err(TextEnvError::Config(format!(
                "tokens must be from 1 to {MAX_TOKENS} (tokens kept of each text), got {}",
                cfg.tokens
            )));
        }
        if cfg.max_steps == 0 {
            return Err(TextEnvError::Config("max_steps must be > 0".into()));
        }
        let commands = match cfg.actions {
            ActionSet::VerbObject => {
                let objects = game.objects_names();
                let mut c: Vec<String> = ACTION_VERBS
                    .iter()
                    .flat_map(|v| objects.iter().map(move |o| format!("{v} {o}")))
                    .collect();
                c.extend(MOVES.iter().map(|m| m.to_string()));
                c
            }
            ActionSet::Templates => game.possible_admissible_commands(),
        };
        let parsed = commands.iter().map(|c| game.parse(c)).collect();
        let index = commands
            .iter()
            .enumerate()
            .map(|(i, c)| (c.clone(), i))
            .collect();
        let session = Session::new(game.clone());
        Ok(TextEnv {
            game,
            vocab,
            cfg,
            commands,
            parsed,
            index,
            session,
            steps: 0,
            before: Vec::new(),
            admissible_before: Vec::new(),
            admissible_after: Vec::new(),
            admissible_unchanged: false,
            last_feedback: String::new(),
            description: String::new(),
            inventory: String::new(),
        })
    }

    /// The commands, in action order.
    pub fn commands(&self) -> &[String] {
        &self.commands
    }

    /// The game.
    pub fn game(&self) -> &Arc<Game> {
        &self.game
    }

    /// The vocabulary.
    pub fn vocabulary(&self) -> &Arc<Vocabulary> {
        &self.vocab
    }

    /// The running episode (facts, score, admissible commands, texts).
    pub fn session(&self) -> &Session {
        &self.session
    }

    /// The game's last answer, as text.
    pub fn last_feedback(&self) -> &str {
        &self.last_feedback
    }

    /// Whether the admissible commands (as rule instances) were the same after the last step as
    /// before it (the authors' feedback signal; see the module documentation).
    pub fn admissible_unchanged(&self) -> bool {
        self.admissible_unchanged
    }

    /// Tokenizes the last feedback, the room description and the inventory into `obs`.
    fn write_obs(&mut self, obs: &mut [u32]) {
        let t = self.cfg.tokens;
        self.session.description_into(&mut self.description);
        self.session.inventory_into(&mut self.inventory);
        let texts = [&self.last_feedback, &self.description, &self.inventory];
        for (text, dst) in texts.into_iter().zip(obs.chunks_exact_mut(t)) {
            self.vocab.encode_into(text, dst);
        }
    }
}

/// The sorted admissible rule instances of `session`'s state, into `out`.
fn sorted_admissible(session: &Session, out: &mut Vec<crate::ActionInst>) {
    session.admissible_actions_into(out);
    out.sort_unstable();
}

impl Env for TextEnv {
    type Obs = u32;
    type Action = u32;

    fn action_space(&self) -> ActionSpace {
        ActionSpace::Discrete {
            n: self.commands.len() as u32,
        }
    }

    fn observation_space(&self) -> ObservationSpace {
        // Token ids of the game's vocabulary (0 = padding).
        ObservationSpace::categorical(
            vec![FIELDS.len(), self.cfg.tokens],
            DType::U32,
            self.vocab.len(),
        )
    }

    /// Text games have no randomness: every reset starts the same game; `seed` is unused.
    fn reset(&mut self, _seed: u64, obs: &mut [u32]) {
        self.session = Session::new(self.game.clone());
        self.last_feedback = self.session.reset();
        self.steps = 0;
        self.admissible_unchanged = false;
        sorted_admissible(&self.session, &mut self.admissible_after);
        self.write_obs(obs);
    }

    fn check_action(&self, action: &u32) -> Result<(), SpaceError> {
        let n = self.commands.len() as u64;
        if u64::from(*action) < n {
            Ok(())
        } else {
            Err(SpaceError::OutOfRange {
                index: u64::from(*action),
                n,
            })
        }
    }

    fn step(&mut self, action: &u32, obs: &mut [u32]) -> Result<Step, SpaceError> {
        self.check_action(action)?;
        self.before.clear();
        self.before.extend_from_slice(self.session.world().facts());
        // The admissible set before this step is the one computed after the previous step (or
        // at reset).
        std::mem::swap(&mut self.admissible_before, &mut self.admissible_after);
        let out = self.session.step_parsed(&self.parsed[*action as usize]);
        self.steps += 1;
        let effective = self.session.world().facts() != self.before.as_slice();
        sorted_admissible(&self.session, &mut self.admissible_after);
        self.admissible_unchanged = self.admissible_after == self.admissible_before;
        let reward = match self.cfg.reward {
            RewardKind::Intermediate => f64::from(out.intermediate_reward),
            RewardKind::Score => out.reward as f64,
        };
        let terminated = out.done;
        self.last_feedback = out.feedback;
        self.write_obs(obs);
        Ok(Step {
            reward,
            terminated,
            truncated: !terminated && self.steps >= self.cfg.max_steps,
            feedback: Feedback {
                rejected: out.logic_action.is_none(),
                effective,
            },
        })
    }

    /// The admissible commands among the action list.
    fn action_mask(&self, mask: &mut [bool]) -> bool {
        mask.iter_mut().for_each(|m| *m = false);
        for c in self.session.admissible_commands() {
            if let Some(&i) = self.index.get(&c) {
                if let Some(m) = mask.get_mut(i) {
                    *m = true;
                }
            }
        }
        true
    }
}
