//! Interactive speaker recognition (thesis ch. 5): the game, its guesser and the enquirer's
//! baselines. The enquirer (PPO) comes next (docs/isr.md).
//!
//! The inputs are plain embeddings ([`game::Speakers`]): agir-learn knows nothing of audio;
//! agir-speech makes the embeddings and agir-lab hands them over.

pub mod baselines;
pub mod game;
pub mod guesser;

pub use game::{Game, GameSampler, Speakers};
pub use guesser::{train_guesser, Guesser, GuesserConfig, GuesserTraining, TrainedGuesser};
