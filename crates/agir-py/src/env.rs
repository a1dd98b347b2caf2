//! One environment of any registered id, for the Python package's Gymnasium classes.

use agir_core::{Env, ObservationSpace, Step};
use agir_envs::{make, AnyEnv, EnvSpec, Family};
use agir_grid::GridWorld;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyString};

/// Runs `$body` with `$e` bound to the environment of any family whose observations are bytes
/// (`$text` for a text game, whose observations are token ids).
macro_rules! with_env {
    ($env:expr, $e:ident => $body:expr, $g:ident => $text:expr) => {
        match $env {
            AnyEnv::Grid($e) => $body,
            AnyEnv::Rewardless($e) => $body,
            AnyEnv::ForbiddenRooms($e) => $body,
            AnyEnv::FetchAttr($e) => $body,
            AnyEnv::Text($g) => $text,
        }
    };
}

/// Fills `mask` where the environment knows its available actions before acting.
fn known_mask(env: &AnyEnv, mask: &mut [bool]) -> bool {
    with_env!(env, e => e.action_mask(mask), g => g.env.action_mask(mask))
}

/// The family names the Python side dispatches on.
pub fn family_name(f: Family) -> &'static str {
    match f {
        Family::Grid => "grid",
        Family::ForbiddenRooms => "forbidden_rooms",
        Family::Text => "text",
        Family::FetchAttr => "fetch_attr",
    }
}

/// Parses the parameters the Python side sends as JSON (`json.dumps(kwargs)`).
pub fn spec_of(id: &str, params_json: &str) -> PyResult<EnvSpec> {
    let value: serde_json::Value = serde_json::from_str(params_json)
        .map_err(|e| PyValueError::new_err(format!("environment parameters: {e}")))?;
    let serde_json::Value::Object(params) = value else {
        return Err(PyValueError::new_err(
            "environment parameters must be keyword arguments (a JSON object)",
        ));
    };
    Ok(EnvSpec {
        id: id.to_string(),
        params,
    })
}

/// Checks a Python action (any integer) against `n` discrete actions.
pub fn check_action(action: i128, n: u64) -> PyResult<u32> {
    if action < 0 || action >= i128::from(n) {
        return Err(PyValueError::new_err(format!(
            "action {action} is outside the action space Discrete({n}): give an integer from 0 to {}",
            n.saturating_sub(1)
        )));
    }
    Ok(action as u32)
}

/// The largest frame `frame` draws.
const MAX_FRAME_BYTES: usize = 1 << 28;

/// One environment of agir with its observation buffer.
#[pyclass(name = "Env", module = "agir._agir")]
pub struct PyEnv {
    id: String,
    family: Family,
    env: AnyEnv,
    /// The observation space (fixed for an environment), kept so that stepping allocates it
    /// no more.
    space: ObservationSpace,
    obs: Vec<u8>,
    tokens: Vec<u32>,
    n_actions: u64,
    /// Whether the environment knows its available actions before acting.
    masked: bool,
    /// The last mission as a Python string, rebuilt only when it changes.
    mission: Option<(String, Py<PyString>)>,
    started: bool,
    done: bool,
}

impl PyEnv {
    fn from_env(id: String, family: Family, env: AnyEnv) -> PyResult<PyEnv> {
        let n_actions = env.action_space().cardinality().ok_or_else(|| {
            PyValueError::new_err(format!("{id}: only discrete action spaces are exposed"))
        })?;
        let space = env.observation_space();
        let len = space.len();
        let (obs, tokens) = match family {
            Family::Text => (Vec::new(), vec![0; len]),
            _ => (vec![0; len], Vec::new()),
        };
        let masked = known_mask(&env, &mut vec![false; n_actions as usize]);
        Ok(PyEnv {
            id,
            family,
            env,
            space,
            obs,
            tokens,
            n_actions,
            masked,
            mission: None,
            started: false,
            done: false,
        })
    }

    /// The grid world of grid-family environments.
    fn world(&self) -> PyResult<&GridWorld> {
        match &self.env {
            AnyEnv::Grid(e) => Ok(e.world()),
            AnyEnv::Rewardless(e) => Ok(e.world()),
            AnyEnv::ForbiddenRooms(e) => Ok(e.grid().world()),
            _ => Err(PyValueError::new_err(format!(
                "{} is not a MiniGrid level: it has no grid world",
                self.id
            ))),
        }
    }

    fn step_raw(&mut self, action: u32) -> PyResult<Step> {
        let r = with_env!(&mut self.env,
            e => e.step(&action, &mut self.obs),
            g => g.env.step(&action, &mut self.tokens));
        r.map_err(|e| PyValueError::new_err(format!("{}: {e}", self.id)))
    }

    /// The observation as Gymnasium sees it: MiniGrid's dict for grids, the stacked frames
    /// for ForbiddenRooms, FetchAttr's dict, the game's answer for text games.
    fn observation<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let shaped = |obs: &[u8], shape: &[usize]| -> PyResult<Bound<'py, PyAny>> {
            Ok(PyArray1::from_slice(py, obs).reshape(shape)?.into_any())
        };
        match &self.env {
            AnyEnv::Grid(_) | AnyEnv::Rewardless(_) => {
                let w = self.world()?;
                let v = w.view_size;
                let d = PyDict::new(py);
                d.set_item(intern!(py, "image"), shaped(&self.obs, &[v, v, 3])?)?;
                d.set_item(intern!(py, "direction"), w.agent_dir)?;
                let mission = w.mission.as_str();
                let cached = match &self.mission {
                    Some((text, s)) if text == mission => s.clone_ref(py),
                    _ => {
                        let s = PyString::new(py, mission).unbind();
                        self.mission = Some((mission.to_string(), s.clone_ref(py)));
                        s
                    }
                };
                d.set_item(intern!(py, "mission"), cached)?;
                Ok(d.into_any())
            }
            AnyEnv::ForbiddenRooms(_) => shaped(&self.obs, &self.space.shape),
            AnyEnv::FetchAttr(e) => {
                let d = PyDict::new(py);
                for part in &self.space.parts {
                    let key = if part.name == "mission" {
                        "mission_tokens"
                    } else {
                        part.name.as_str()
                    };
                    d.set_item(key, shaped(part.of(&self.obs), &part.shape)?)?;
                }
                d.set_item(intern!(py, "mission"), e.mission().text.as_str())?;
                Ok(d.into_any())
            }
            AnyEnv::Text(g) => Ok(g.env.last_feedback().into_pyobject(py)?.into_any()),
        }
    }

    /// The step's `info`: the feedback, the action mask where known, FetchAttr's hindsight
    /// sentence after a wrong pickup.
    fn info<'py>(&self, py: Python<'py>, st: &Step) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item(intern!(py, "rejected"), st.feedback.rejected)?;
        d.set_item(intern!(py, "effective"), st.feedback.effective)?;
        if let Some(mask) = self.mask(py) {
            d.set_item(intern!(py, "action_mask"), mask)?;
        }
        if let AnyEnv::FetchAttr(e) = &self.env {
            if let Some(m) = e.hindsight_mission() {
                d.set_item(intern!(py, "hindsight_mission"), m.text.as_str())?;
            }
        }
        Ok(d)
    }

    /// The action mask where the environment knows it (decided once: it is the same for every
    /// state of an environment).
    fn mask<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<bool>>> {
        if !self.masked {
            return None;
        }
        let mut mask = vec![false; self.n_actions as usize];
        known_mask(&self.env, &mut mask).then(|| PyArray1::from_vec(py, mask))
    }
}

#[pymethods]
impl PyEnv {
    /// `Env(id, params_json)`: the environment `id` with its parameters.
    #[new]
    fn new(id: &str, params_json: &str) -> PyResult<PyEnv> {
        let spec = spec_of(id, params_json)?;
        let entry = agir_envs::lookup(id).map_err(|e| PyValueError::new_err(e.to_string()))?;
        let env = make(&spec).map_err(|e| PyValueError::new_err(e.to_string()))?;
        PyEnv::from_env(entry.id.to_string(), entry.family, env)
    }

    /// An environment whose every episode starts from episode `episode` of a MiniGrid
    /// conformance trace (`bytes`: the `.json.gz` file), to replay it through Python.
    #[staticmethod]
    fn from_trace(bytes: &Bound<'_, PyBytes>, episode: usize) -> PyResult<PyEnv> {
        let trace = agir_grid::conformance::parse(bytes.as_bytes(), "trace")
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let ep = trace.episodes.get(episode).ok_or_else(|| {
            PyValueError::new_err(format!(
                "episode {episode}: the trace has {} episodes, 0 to {}",
                trace.episodes.len(),
                trace.episodes.len().saturating_sub(1)
            ))
        })?;
        let world = ep
            .initial
            .to_world()
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let env = AnyEnv::Grid(agir_grid::GridEnv::from_world(world));
        PyEnv::from_env(trace.env_id, Family::Grid, env)
    }

    /// The registered id.
    #[getter]
    fn id(&self) -> &str {
        &self.id
    }

    /// `grid`, `forbidden_rooms`, `fetch_attr` or `text`.
    #[getter]
    fn family(&self) -> &'static str {
        family_name(self.family)
    }

    /// The number of discrete actions.
    #[getter]
    fn n_actions(&self) -> u64 {
        self.n_actions
    }

    /// The shape of the raw observation buffer (image families: the image, then any token part).
    #[getter]
    fn obs_shape(&self) -> Vec<usize> {
        self.space.shape.clone()
    }

    /// Named parts of the observation as `(name, offset, shape)`.
    #[getter]
    fn obs_parts(&self) -> Vec<(String, usize, Vec<usize>)> {
        self.space
            .parts
            .iter()
            .map(|p| (p.name.to_string(), p.offset, p.shape.clone()))
            .collect()
    }

    /// Starts the episode of `seed` and returns its first observation.
    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> PyResult<Bound<'py, PyAny>> {
        with_env!(&mut self.env,
            e => e.reset(seed, &mut self.obs),
            g => g.env.reset(seed, &mut self.tokens));
        self.started = true;
        self.done = false;
        self.observation(py)
    }

    /// Applies `action`: Gymnasium's `(observation, reward, terminated, truncated, info)`, with
    /// the feedback (`rejected`, `effective`) and the action mask in `info`.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: i128,
    ) -> PyResult<(Bound<'py, PyAny>, f64, bool, bool, Bound<'py, PyDict>)> {
        if !self.started {
            return Err(PyRuntimeError::new_err(format!(
                "{}: call reset() before step()",
                self.id
            )));
        }
        if self.done {
            return Err(PyRuntimeError::new_err(format!(
                "{}: the episode has ended (terminated or truncated): call reset() to start the next one",
                self.id
            )));
        }
        let a = check_action(action, self.n_actions)?;
        let st = self.step_raw(a)?;
        self.done = st.done();
        Ok((
            self.observation(py)?,
            st.reward,
            st.terminated,
            st.truncated,
            self.info(py, &st)?,
        ))
    }

    /// The available actions where the environment knows them before acting (ForbiddenRooms,
    /// the text games), else `None`.
    fn action_mask<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<bool>>> {
        self.mask(py)
    }

    // --- grid worlds: what MiniGrid's wrappers read -------------------------------------

    /// `(width, height)` of the grid, walls included.
    #[getter]
    fn grid_size(&self) -> PyResult<(usize, usize)> {
        let w = self.world()?;
        Ok((w.grid.width(), w.grid.height()))
    }

    /// The agent's cell `(x, y)`.
    #[getter]
    fn agent_pos(&self) -> PyResult<(i32, i32)> {
        let w = self.world()?;
        Ok((w.agent_pos.x, w.agent_pos.y))
    }

    /// The agent's direction (0 right, 1 down, 2 left, 3 up).
    #[getter]
    fn agent_dir(&self) -> PyResult<u8> {
        Ok(self.world()?.agent_dir)
    }

    /// The cell in front of the agent `(x, y)`.
    #[getter]
    fn front_pos(&self) -> PyResult<(i32, i32)> {
        let p = self.world()?.front_pos();
        Ok((p.x, p.y))
    }

    /// Steps taken in the episode and the step limit.
    #[getter]
    fn steps(&self) -> PyResult<(u32, u32)> {
        match &self.env {
            AnyEnv::FetchAttr(e) => Ok((e.steps(), e.config().max_steps)),
            AnyEnv::Text(g) => Ok((g.env.session().moves(), 0)),
            _ => {
                let w = self.world()?;
                Ok((w.step_count, w.max_steps))
            }
        }
    }

    /// The side of the egocentric view.
    #[getter]
    fn view_size(&self) -> PyResult<usize> {
        Ok(self.world()?.view_size)
    }

    /// Whether walls hide what is behind them (false) or not.
    #[getter]
    fn see_through_walls(&self) -> PyResult<bool> {
        Ok(self.world()?.see_through_walls)
    }

    /// The carried object as MiniGrid's `(type, colour, state)` encoding, or `None`.
    #[getter]
    fn carrying(&self) -> PyResult<Option<(u8, u8, u8)>> {
        Ok(self.world()?.carrying.map(|o| {
            let [a, b, c] = o.encode();
            (a, b, c)
        }))
    }

    /// The whole grid as MiniGrid's `grid.encode()`: a flat `[x][y][channel]` u8 buffer of
    /// `width * height * 3` (the agent is not in it).
    fn grid_encode<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<u8>>> {
        let g = &self.world()?.grid;
        let mut out = vec![0u8; g.width() * g.height() * 3];
        g.encode_into(&mut out);
        Ok(PyArray1::from_vec(py, out))
    }

    /// A frame as a flat `height x width x 3` RGB buffer with its `(height, width)`:
    /// the whole level (`agent_pov` false, the agent's view highlighted when `highlight`) or
    /// what the agent sees (`agent_pov` true), `tile` pixels per cell.
    fn frame<'py>(
        &self,
        py: Python<'py>,
        highlight: bool,
        tile: usize,
        agent_pov: bool,
    ) -> PyResult<(Bound<'py, PyArray1<u8>>, usize, usize)> {
        if tile == 0 || tile > 256 {
            return Err(PyValueError::new_err(format!(
                "tile_size must be from 1 to 256 pixels, got {tile}"
            )));
        }
        let cells = match &self.env {
            AnyEnv::FetchAttr(e) => e.config().size * e.config().size,
            AnyEnv::Text(_) => 0,
            _ if agent_pov => self.world()?.view_size.pow(2),
            _ => {
                let g = &self.world()?.grid;
                g.width() * g.height()
            }
        };
        if cells * tile * tile * 3 > MAX_FRAME_BYTES {
            return Err(PyValueError::new_err(format!(
                "a frame of {cells} cells at {tile} pixels per cell would take more than \
                 {} MiB: choose a smaller tile_size",
                MAX_FRAME_BYTES >> 20
            )));
        }
        let frame = match &self.env {
            AnyEnv::FetchAttr(e) => agir_grid::render::render_fetch_attr(e, tile),
            AnyEnv::Text(_) => {
                return Err(PyValueError::new_err(
                    "text games have no frames: render_mode='ansi' prints the game's text",
                ))
            }
            _ if agent_pov => agir_grid::render::render_pov(self.world()?, tile),
            _ => agir_grid::render::render_world(self.world()?, tile, highlight),
        };
        let (h, w) = (frame.height, frame.width);
        Ok((PyArray1::from_vec(py, frame.rgb), h, w))
    }

    // --- FetchAttr -------------------------------------------------------------------------

    /// FetchAttr: the mission's token ids (`BEG words END`, padded).
    fn mission_tokens<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<u8>>> {
        match &self.env {
            AnyEnv::FetchAttr(e) => Ok(PyArray1::from_slice(py, &e.mission().tokens)),
            _ => Err(PyValueError::new_err(format!(
                "{} has no mission tokens",
                self.id
            ))),
        }
    }

    /// FetchAttr: after a wrong pickup, the sentence describing the picked object (the
    /// hindsight signal), else `None`.
    fn hindsight_mission(&self) -> Option<String> {
        match &self.env {
            AnyEnv::FetchAttr(e) => e.hindsight_mission().map(|m| m.text.clone()),
            _ => None,
        }
    }

    /// FetchAttr's vocabulary (token id = index).
    #[staticmethod]
    fn fetch_attr_vocabulary() -> Vec<&'static str> {
        agir_grid::envs::fetch_attr::VOCABULARY.to_vec()
    }

    // --- text games --------------------------------------------------------------------------

    /// Text games: the commands, in action order.
    fn commands(&self) -> PyResult<Vec<String>> {
        match &self.env {
            AnyEnv::Text(g) => Ok(g.env.commands().to_vec()),
            _ => Err(PyValueError::new_err(format!(
                "{} is not a text game",
                self.id
            ))),
        }
    }

    /// Text games: `(description, inventory, admissible commands, score, max score, won,
    /// lost)`.
    #[allow(clippy::type_complexity)]
    fn text_state(&self) -> PyResult<(String, String, Vec<String>, i64, i64, bool, bool)> {
        match &self.env {
            AnyEnv::Text(g) => {
                let s = g.env.session();
                Ok((
                    s.description(),
                    s.inventory(),
                    s.admissible_commands(),
                    s.score(),
                    g.env.game().max_score(),
                    s.won(),
                    s.lost(),
                ))
            }
            _ => Err(PyValueError::new_err(format!(
                "{} is not a text game",
                self.id
            ))),
        }
    }
}
