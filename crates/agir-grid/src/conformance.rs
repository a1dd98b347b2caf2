//! Replay of conformance traces recorded from the real MiniGrid (format
//! `minigrid-conformance-trace/1`): every episode is loaded from its recorded initial state, the
//! recorded actions are applied, and every recorded field is compared after every step.

use std::fmt;
use std::io::Read;
use std::path::Path;

use serde::Deserialize;
use thiserror::Error;

use crate::envs::registry::{lookup, UnknownEnv};
use crate::envs::GridEnv;
use crate::object::Object;
use crate::state::{encode_grid, nest_image, Encoded, InitialState};
use crate::world::GridAction;

/// The schema these traces declare.
pub const SCHEMA: &str = "minigrid-conformance-trace/1";

/// One recorded step.
#[derive(Clone, Debug, Deserialize)]
pub struct TraceStep {
    /// The action index applied.
    pub action: u32,
    /// `obs["image"]` after the step.
    pub image: Encoded,
    /// `obs["direction"]`.
    pub direction: u8,
    /// The reward (exact f64).
    pub reward: f64,
    /// Terminated flag.
    pub terminated: bool,
    /// Truncated flag.
    pub truncated: bool,
    /// Agent cell.
    pub agent_pos: [i32; 2],
    /// Agent direction.
    pub agent_dir: u8,
    /// Carried object encoding.
    pub carrying: Option<[u8; 3]>,
    /// Contents of a carried box.
    #[serde(default)]
    pub carrying_contains: Option<[u8; 3]>,
    /// Steps taken.
    pub step_count: u32,
    /// Full `grid.encode()`.
    pub grid: Encoded,
}

/// One recorded episode.
#[derive(Clone, Debug, Deserialize)]
pub struct TraceEpisode {
    /// The seed Python's `reset` was given.
    pub reset_seed: u64,
    /// The state after reset.
    pub initial: InitialState,
    /// The steps, in order.
    pub steps: Vec<TraceStep>,
}

/// A trace file.
#[derive(Clone, Debug, Deserialize)]
pub struct Trace {
    /// Must be [`SCHEMA`].
    pub schema: String,
    /// The MiniGrid id.
    pub env_id: String,
    /// The episodes.
    pub episodes: Vec<TraceEpisode>,
}

/// Why a trace could not be replayed.
#[derive(Debug, Error)]
pub enum TraceError {
    /// The file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not a trace.
    #[error("{path} is not a MiniGrid conformance trace: {reason}")]
    NotATrace {
        /// The file.
        path: String,
        /// What is wrong.
        reason: String,
    },
    /// The trace is of an environment agir does not know.
    #[error("{path}: {source}")]
    UnknownEnv {
        /// The file.
        path: String,
        /// The unknown id.
        source: UnknownEnv,
    },
}

/// The first field that differed.
#[derive(Clone, Debug, PartialEq)]
pub struct Difference {
    /// Episode index in the file.
    pub episode: usize,
    /// Step index in the episode (`None`: the initial state).
    pub step: Option<usize>,
    /// The field.
    pub field: String,
    /// The recorded value.
    pub expected: String,
    /// agir's value.
    pub got: String,
}

impl fmt::Display for Difference {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.step {
            Some(s) => write!(f, "episode {}, step {} ", self.episode, s + 1)?,
            None => write!(f, "episode {}, initial state ", self.episode)?,
        }
        write!(
            f,
            "field `{}`: expected {}, got {}",
            self.field, self.expected, self.got
        )
    }
}

/// The outcome of replaying one trace.
#[derive(Clone, Debug)]
pub struct Replay {
    /// The environment id.
    pub env_id: String,
    /// Episodes replayed.
    pub episodes: usize,
    /// Steps compared.
    pub steps: usize,
    /// The first difference, if any (replay stops there).
    pub difference: Option<Difference>,
}

/// Reads a trace, gzip-compressed (`.gz`) or plain JSON.
pub fn load(path: &Path) -> Result<Trace, TraceError> {
    let p = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| TraceError::Io {
        path: p.clone(),
        source,
    })?;
    parse(&bytes, &p)
}

/// Parses trace bytes (gzip or plain JSON); `name` is used in errors.
pub fn parse(bytes: &[u8], name: &str) -> Result<Trace, TraceError> {
    let not_trace = |reason: String| TraceError::NotATrace {
        path: name.to_string(),
        reason,
    };
    let text = if bytes.starts_with(&[0x1f, 0x8b]) {
        let mut s = Vec::new();
        flate2::read::GzDecoder::new(bytes)
            .read_to_end(&mut s)
            .map_err(|e| not_trace(format!("bad gzip data ({e})")))?;
        s
    } else {
        bytes.to_vec()
    };
    #[derive(Deserialize)]
    struct Header {
        schema: Option<String>,
    }
    let header: Header =
        serde_json::from_slice(&text).map_err(|e| not_trace(format!("not JSON ({e})")))?;
    match header.schema.as_deref() {
        Some(SCHEMA) => {}
        Some(other) => return Err(not_trace(format!("schema `{other}`, expected `{SCHEMA}`"))),
        None => {
            return Err(not_trace(format!(
                "no `schema` field (expected `{SCHEMA}`)"
            )))
        }
    }
    let trace: Trace = serde_json::from_slice(&text).map_err(|e| not_trace(e.to_string()))?;
    lookup(&trace.env_id).map_err(|source| TraceError::UnknownEnv {
        path: name.to_string(),
        source,
    })?;
    Ok(trace)
}

fn show<T: fmt::Debug>(v: &T) -> String {
    format!("{v:?}")
}

/// The first cell where two encodings differ: (`[x][y]`, expected, got).
fn first_cell_difference(expected: &Encoded, got: &Encoded) -> Option<(String, String, String)> {
    if expected.len() != got.len() {
        return Some((
            "".into(),
            format!("{} columns", expected.len()),
            format!("{} columns", got.len()),
        ));
    }
    for (x, (a, b)) in expected.iter().zip(got).enumerate() {
        if a.len() != b.len() {
            return Some((
                format!("[{x}]"),
                format!("{} cells", a.len()),
                format!("{} cells", b.len()),
            ));
        }
        for (y, (ca, cb)) in a.iter().zip(b).enumerate() {
            if ca != cb {
                return Some((format!("[{x}][{y}]"), show(ca), show(cb)));
            }
        }
    }
    None
}

/// Replays every episode of `trace`, stopping at the first difference.
pub fn replay(trace: &Trace) -> Replay {
    let mut out = Replay {
        env_id: trace.env_id.clone(),
        episodes: 0,
        steps: 0,
        difference: None,
    };
    let registered = lookup(&trace.env_id)
        .ok()
        .and_then(|info| (info.level)().ok())
        .and_then(|level| GridEnv::new(level).ok());
    for (e, ep) in trace.episodes.iter().enumerate() {
        out.episodes += 1;
        let diff = |step: Option<usize>, field: &str, expected: String, got: String| Difference {
            episode: e,
            step,
            field: field.to_string(),
            expected,
            got,
        };
        // The registered generator must agree with the recorded level on its fixed parameters.
        if let Some(env) = &registered {
            let w = env.world();
            let checks = [
                ("initial.width", ep.initial.width, w.grid.width()),
                ("initial.height", ep.initial.height, w.grid.height()),
                (
                    "initial.max_steps",
                    ep.initial.max_steps as usize,
                    w.max_steps as usize,
                ),
                (
                    "initial.see_through_walls",
                    ep.initial.see_through_walls as usize,
                    w.see_through_walls as usize,
                ),
            ];
            if let Some((f, a, b)) = checks.into_iter().find(|(_, a, b)| a != b) {
                out.difference = Some(diff(None, f, a.to_string(), b.to_string()));
                return out;
            }
        }
        let world = match ep.initial.to_world() {
            Ok(w) => w,
            Err(err) => {
                out.difference = Some(diff(
                    None,
                    "initial",
                    "a loadable state".into(),
                    err.to_string(),
                ));
                return out;
            }
        };
        let v = world.view_size;
        let mut env = GridEnv::from_world(world);
        let mut obs = vec![0u8; v * v * 3];
        env.observe(&mut obs);
        if let Some(expected) = &ep.initial.image {
            let got = nest_image(&obs, v);
            if let Some((at, a, b)) = first_cell_difference(expected, &got) {
                out.difference = Some(diff(None, &format!("image{at}"), a, b));
                return out;
            }
        }
        for (s, st) in ep.steps.iter().enumerate() {
            let Some(action) = GridAction::from_index(st.action) else {
                out.difference = Some(diff(
                    Some(s),
                    "action",
                    "an action in 0..7".into(),
                    st.action.to_string(),
                ));
                return out;
            };
            let r = env.step_action(action, &mut obs);
            out.steps += 1;
            let w = env.world();
            let carrying = w.carrying.map(|c| c.encode());
            let contains = w
                .carrying
                .and_then(|c| c.contains)
                .map(|c| Object::from(c).encode());
            let scalar: [(&str, String, String); 9] = [
                (
                    "reward",
                    format!("{:?}", st.reward),
                    format!("{:?}", r.reward),
                ),
                ("terminated", show(&st.terminated), show(&r.terminated)),
                ("truncated", show(&st.truncated), show(&r.truncated)),
                (
                    "agent_pos",
                    show(&st.agent_pos),
                    show(&[w.agent_pos.x, w.agent_pos.y]),
                ),
                ("agent_dir", show(&st.agent_dir), show(&w.agent_dir)),
                ("direction", show(&st.direction), show(&w.agent_dir)),
                ("carrying", show(&st.carrying), show(&carrying)),
                (
                    "carrying_contains",
                    show(&st.carrying_contains),
                    show(&contains),
                ),
                ("step_count", show(&st.step_count), show(&w.step_count)),
            ];
            // Rewards compare bit for bit: `{:?}` of an f64 round-trips exactly.
            if let Some((f, a, b)) = scalar.into_iter().find(|(_, a, b)| a != b) {
                out.difference = Some(diff(Some(s), f, a, b));
                return out;
            }
            if let Some((at, a, b)) = first_cell_difference(&st.image, &nest_image(&obs, v)) {
                out.difference = Some(diff(Some(s), &format!("image{at}"), a, b));
                return out;
            }
            if let Some((at, a, b)) = first_cell_difference(&st.grid, &encode_grid(&w.grid)) {
                out.difference = Some(diff(Some(s), &format!("grid{at}"), a, b));
                return out;
            }
        }
    }
    out
}

/// The traces shipped with agir: seeds 0-2 of 20 environment configurations, recorded from
/// minigrid 3.2.0 (see `conformance/minigrid/TRACE_FORMAT.md` in this crate).
pub static SHIPPED: include_dir::Dir<'_> =
    include_dir::include_dir!("$CARGO_MANIFEST_DIR/conformance/minigrid");

/// The shipped traces as (file name, bytes), sorted by name.
pub fn shipped() -> Vec<(&'static str, &'static [u8])> {
    let mut files: Vec<_> = SHIPPED
        .files()
        .filter(|f| f.path().to_string_lossy().ends_with(".json.gz"))
        .map(|f| (f.path().to_str().unwrap_or("?"), f.contents()))
        .collect();
    files.sort();
    files
}
