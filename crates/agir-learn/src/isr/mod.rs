//! Interactive speaker recognition (thesis ch. 5): the game, the guesser, the enquirer
//! trained with PPO, and the enquirer's baselines.
//!
//! The inputs are plain embeddings ([`game::Speakers`]): agir-learn knows nothing of audio;
//! agir-speech makes the embeddings and agir-lab hands them over.

pub mod baselines;
pub mod enquirer;
pub mod game;
pub mod guesser;

pub use enquirer::{
    train_enquirer, EnquirerConfig, EnquirerNet, EnquirerTraining, TrainedEnquirer,
};
pub use game::{Game, GameSampler, Speakers};
pub use guesser::{train_guesser, Guesser, GuesserConfig, GuesserTraining, TrainedGuesser};
