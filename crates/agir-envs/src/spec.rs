//! An environment named with its parameters, and why one could not be made.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// An environment id and its parameters, e.g. `MiniGrid-KeyCorridorS4R3-v0` with
/// `{"rewardless": true}`. Parameters left out take their defaults ([`crate::params`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EnvSpec {
    /// The registered id (`agir envs` lists them; MiniGrid ids may leave out `MiniGrid-`).
    pub id: String,
    /// The family's parameters by name.
    #[serde(default, skip_serializing_if = "serde_json::Map::is_empty")]
    pub params: serde_json::Map<String, serde_json::Value>,
}

impl EnvSpec {
    /// `id` with default parameters.
    pub fn new(id: impl Into<String>) -> EnvSpec {
        EnvSpec {
            id: id.into(),
            params: serde_json::Map::new(),
        }
    }

    /// This spec with parameter `key` set to `value`.
    pub fn with(mut self, key: &str, value: impl Into<serde_json::Value>) -> EnvSpec {
        self.params.insert(key.to_string(), value.into());
        self
    }

    /// The parameters read as `P` (unknown names and wrong types are errors that say so).
    pub fn params<P: serde::de::DeserializeOwned>(&self, id: &str) -> Result<P, EnvError> {
        serde_json::from_value(serde_json::Value::Object(self.params.clone())).map_err(|e| {
            EnvError::Params {
                id: id.to_string(),
                message: e.to_string(),
            }
        })
    }
}

/// Why an environment could not be made.
#[derive(Debug, Error)]
pub enum EnvError {
    /// The id is not registered.
    #[error("unknown environment `{id}`; closest: {}. `agir envs` lists them all", .closest.join(", "))]
    Unknown {
        /// The id asked for.
        id: String,
        /// The closest registered ids.
        closest: Vec<String>,
    },
    /// A parameter is unknown or has the wrong type.
    #[error("environment `{id}`: {message}")]
    Params {
        /// The environment.
        id: String,
        /// What is wrong (serde's words: the field and what was expected).
        message: String,
    },
    /// The environment refused its parameters or could not generate a level or game.
    #[error("environment `{id}`: {message}")]
    Build {
        /// The environment.
        id: String,
        /// What went wrong, from the environment crate.
        message: String,
    },
}
