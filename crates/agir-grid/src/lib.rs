//! # agir-grid: a MiniGrid-compatible grid world
//!
//! A port of Farama MiniGrid 3.2.0, written from its documented behaviour and checked against
//! traces recorded from the real package: the same objects (walls, coloured floors, doors, keys,
//! balls, boxes with hidden contents, goal, lava), the same dynamics with every edge case, the
//! same 7x7 egocentric observation byte for byte, and MiniGrid's layout generators under
//! MiniGrid's ids. It adds what the thesis needs: the `effective` feedback of every step (did the
//! full state change?) and fast, allocation-free stepping.
//!
//! - [`object`], [`grid`]: cells and their encodings;
//! - [`world`]: the state of an episode and its dynamics;
//! - [`observe`]: the egocentric view;
//! - [`generate`]: MiniGrid's random placement helpers;
//! - [`envs`]: the levels (Empty, DoorKey, LavaGap, MultiRoom, KeyCorridor, ObstructedMaze, and
//!   the thesis' own ForbiddenRooms, Playground, BallPit and ColorMaze), their registry, and
//!   [`GridEnv`], the [`agir_core::Env`] that plays them (with a rewardless option), and
//!   [`envs::AmigoEnv`], the goal-setting wrapper of AMIGo's student;
//! - [`inspect`]: the full state the intrinsic rewards count ([`agir_core::FullState`]);
//! - [`script`]: the scripted trajectory of the forced-path analysis (thesis Fig. 3.10);
//! - [`state`]: MiniGrid-encoded states, to load any level (hand-designed or recorded) and to
//!   export generated ones;
//! - [`conformance`]: replay of traces recorded from the real MiniGrid;
//! - [`render`]: PNG/GIF pictures and terminal drawing.
//!
//! ```
//! use agir_core::{Env, VecEnv};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let mut env = agir_grid::make("MiniGrid-KeyCorridorS4R3-v0")?;
//! let mut obs = [0u8; 7 * 7 * 3]; // [x][y][object, colour, state], as MiniGrid
//! env.reset(42, &mut obs);
//! let step = env.step(&2, &mut obs)?; // 2 = forward
//! assert!(!step.feedback.rejected);
//!
//! // 16 copies, auto-reset, observations in one [16, 7, 7, 3] buffer, on 2 threads.
//! let envs = (0..16)
//!     .map(|_| agir_grid::make("DoorKey-8x8-v0"))
//!     .collect::<Result<Vec<_>, _>>()?;
//! let mut venv = VecEnv::new(envs)?.with_threads(2)?;
//! venv.reset(0);
//! venv.step(&[2; 16])?;
//! assert_eq!(venv.observations().len(), 16 * 147);
//! assert_eq!(venv.effective().len(), 16);
//! # Ok(())
//! # }
//! ```
//!
//! This crate depends on nothing that learns.
#![deny(missing_docs)]

pub mod conformance;
pub mod envs;
pub mod generate;
pub mod grid;
pub mod inspect;
pub mod object;
pub mod observe;
pub mod render;
pub mod script;
pub mod state;
pub mod world;

pub use envs::{make, GridEnv, Level};
pub use grid::{Grid, Pos};
pub use object::{Color, DoorState, Kind, Object};
pub use world::{GridAction, GridWorld, Success};
