//! # agir-envs: one registry of every environment agir ships
//!
//! A thin facade over the environment crates (`agir-grid`, `agir-text`, and later
//! `agir-speech`), so that the command line, the experiments library and the Python package
//! name environments one way: an [`EnvSpec`] (an id and its parameters, Gymnasium's
//! `make(id, **kwargs)`) turned into an environment by [`make`]. [`entries`] lists every id
//! with its family, description and parameters.
//!
//! - [`spec`]: [`EnvSpec`] and the error type;
//! - [`params`]: the parameters of each family, as serde structs with their defaults;
//! - [`registry`]: the ids, [`lookup`] with the closest ids on a typo, and [`make`].
//!
//! ```
//! use agir_envs::{make, AnyEnv, EnvSpec};
//!
//! # fn main() -> Result<(), agir_envs::EnvError> {
//! let spec = EnvSpec::new("MiniGrid-KeyCorridorS4R3-v0").with("rewardless", true);
//! let AnyEnv::Rewardless(_env) = make(&spec)? else { unreachable!() };
//! let maze = make(&EnvSpec::new("ForbiddenRooms-v0").with("zones", 3))?;
//! assert_eq!(maze.action_space().cardinality(), Some(9));
//! let game = make(&EnvSpec::new("TextWorld-v0").with("game_seed", 7))?;
//! assert!(matches!(game, AnyEnv::Text(_)));
//! # Ok(())
//! # }
//! ```
//!
//! Like the crates below it, this one depends on nothing that learns.
#![deny(missing_docs)]

pub mod params;
pub mod registry;
pub mod spec;

pub use params::{FetchAttrParams, ForbiddenRoomsParams, GridParams, TextGameParams};
pub use registry::{entries, lookup, make, AnyEnv, Entry, Family, TextGame};
pub use spec::{EnvError, EnvSpec};
