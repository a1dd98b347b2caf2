//! # agir-text: a TextWorld-compatible text game engine
//!
//! Plays the games that Microsoft TextWorld 1.7.0's `tw-make` writes (its game JSON), with the
//! same logic, admissible commands, text, score and winning policy as the real package, and
//! fast enough to be the inner loop of reinforcement learning. It is written from the documented
//! behaviour (`shared/reference/textworld-model.md`) and checked against traces recorded from
//! TextWorld itself.
//!
//! - [`logic`]: types, predicates, facts packed into integers, and the TWL rules of `KB.logic`
//!   (games with rules the engine does not implement are rejected);
//! - [`game`]: loading a game JSON into an immutable [`Game`];
//! - [`state`]: the fact set, rule matching and application;
//! - [`admissible`]: TextWorld's admissible commands;
//! - [`parser`]: Inform 7's reading of free-text commands;
//! - [`text`]: descriptions, messages, Inform text substitutions;
//! - `policy`: the quests' winning policy as TextWorld tracks it (its dependency trees), which
//!   gives the intermediate reward;
//! - [`play`]: [`Session`], one episode: reset, step, infos, and the out-of-world commands
//!   (`save`, `restore`, `restart`, `quit`, `undo`);
//! - [`conformance`]: replay of traces recorded from TextWorld (results and known deviations in
//!   `CONFORMANCE.md`);
//! - [`vocab`]: words to token ids, per game or shared across games;
//! - [`env`]: [`TextEnv`], a game as an [`agir_core::Env`] (token observations, a fixed command
//!   list, `rejected` = the game refused the command);
//! - [`generate`]: new games in the manner of `tw-make custom` (rooms, objects, a quest with a
//!   verified shortest walkthrough), written as game JSON.
//!
//! ```
//! use std::sync::Arc;
//! use agir_text::{Game, Session};
//!
//! let json = include_str!("../conformance/textworld/g1.game.json");
//! let game = Arc::new(Game::from_json_str(json).unwrap());
//! let mut play = Session::new(game.clone());
//! let opening = play.reset();
//! assert!(opening.contains("-= Cookhouse =-"));
//! assert!(play.admissible_commands().contains(&"go south".to_string()));
//! let go = game.parse("go south");           // parse once...
//! let out = play.step_parsed(&go);           // ...step many times
//! assert!(out.turn_taken && out.logic_action.is_some());
//! for cmd in ["go east", "open locker", "take fly larva from locker"] {
//!     play.step(cmd);
//! }
//! assert!(play.won() && play.score() == 1);
//! ```
//!
//! This crate depends on nothing that learns.
#![deny(missing_docs)]

pub mod admissible;
pub mod conformance;
pub mod env;
pub mod error;
pub mod game;
pub mod generate;
pub mod logic;
pub mod parser;
pub mod play;
mod policy;
pub mod state;
pub mod text;
pub mod vocab;

pub use env::{ActionSet, RewardKind, TextEnv, TextEnvConfig, TextEnvError};
pub use error::GameError;
pub use game::{Entity, Event, Game, Quest};
pub use logic::{EntityId, Fact, Ty};
pub use parser::{ParsedCommand, Verb};
pub use play::{MetaCommand, Outcome, Session};
pub use state::ActionInst;
pub use vocab::{Vocabulary, VocabularyError};
