//! N copies of an environment stepped in Rust, for the Python package's
//! `gymnasium.vector.VectorEnv`.
//!
//! One call per step for all copies, the GIL released while they step (on `threads` worker
//! threads), each step's observations written by the environments into the buffer that becomes
//! the returned numpy array (no copy after). Auto-reset is Gymnasium 1.x's default, next-step
//! ([`agir_core::AutoReset::NextStep`]); copy `i`'s episode `e` is seeded with
//! `episode_seed(seed, i, e)`, so trajectories do not depend on the number of threads.

use agir_core::{AutoReset, Env, VecEnv};
use agir_envs::{make, AnyEnv, Family};
use agir_grid::envs::{FetchAttr, ForbiddenRooms, GridEnv, Rewardless};
use agir_grid::GridWorld;
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, PyReadonlyArray1};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyString, PyTuple};

use crate::env::{family_name, spec_of};

/// The vectors of each environment type with byte observations.
enum Vectors {
    Grid(VecEnv<GridEnv>),
    Rewardless(VecEnv<Rewardless>),
    ForbiddenRooms(VecEnv<ForbiddenRooms>),
    FetchAttr(VecEnv<FetchAttr>),
}

/// Runs `$body` with `$v` bound to the vector, whatever its environment type.
macro_rules! each {
    ($self:expr, $v:ident => $body:expr) => {
        match $self {
            Vectors::Grid($v) => $body,
            Vectors::Rewardless($v) => $body,
            Vectors::ForbiddenRooms($v) => $body,
            Vectors::FetchAttr($v) => $body,
        }
    };
}

impl Vectors {
    fn world(&self, i: usize) -> Option<&GridWorld> {
        match self {
            Vectors::Grid(v) => v.envs().get(i).map(GridEnv::world),
            Vectors::Rewardless(v) => v.envs().get(i).map(Rewardless::world),
            Vectors::ForbiddenRooms(v) => v.envs().get(i).map(|e| e.grid().world()),
            Vectors::FetchAttr(_) => None,
        }
    }
}

fn vector<E: Env + Send>(
    envs: Vec<E>,
    threads: usize,
) -> Result<VecEnv<E>, agir_core::vector::VecError> {
    Ok(VecEnv::new(envs)?
        .with_threads(threads)?
        .with_autoreset(AutoReset::NextStep))
}

/// The largest observation batch (bytes) a vector steps into.
const MAX_BATCH_BYTES: usize = 1 << 31;

/// N copies of one environment stepped together.
#[pyclass(name = "VecEnv", module = "agir._agir")]
pub struct PyVecEnv {
    id: String,
    family: Family,
    vectors: Vectors,
    n: usize,
    n_actions: u64,
    obs_shape: Vec<usize>,
    actions: Vec<u32>,
    mask: Vec<bool>,
    /// Whether the environment knows its available actions before acting (decided once).
    masked: bool,
    /// Each copy's mission as a Python string, rebuilt only when it changes.
    missions: Vec<Option<(String, Py<PyString>)>>,
    started: bool,
}

impl PyVecEnv {
    /// The per-step outputs besides the observation batch.
    fn outputs<'py>(&mut self, py: Python<'py>, obs: Vec<u8>) -> PyResult<Bound<'py, PyTuple>> {
        let mut shape = vec![self.n];
        shape.extend_from_slice(&self.obs_shape);
        let batch: Bound<'py, PyArrayDyn<u8>> = PyArray1::from_vec(py, obs).reshape(shape)?;
        let (rewards, term, trunc, rej, eff) = each!(&self.vectors, v => (
            PyArray1::from_slice(py, v.rewards()),
            PyArray1::from_slice(py, v.terminated()),
            PyArray1::from_slice(py, v.truncated()),
            PyArray1::from_slice(py, v.rejected()),
            PyArray1::from_slice(py, v.effective()),
        ));
        let extras = self.extras(py)?;
        let mask = self.masks(py)?;
        (batch, extras, rewards, term, trunc, rej, eff, mask).into_pyobject(py)
    }

    /// Grid families: `(directions, missions)`; FetchAttr: `missions`; else `None`.
    fn extras<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        if matches!(self.vectors, Vectors::ForbiddenRooms(_)) {
            return Ok(py.None().into_bound(py));
        }
        let mut dirs = Vec::with_capacity(self.n);
        for i in 0..self.n {
            let mission = match &self.vectors {
                Vectors::FetchAttr(v) => v.envs()[i].mission().text.as_str(),
                vectors => {
                    let w = vectors
                        .world(i)
                        .ok_or_else(|| PyRuntimeError::new_err("a copy has no grid world"))?;
                    dirs.push(i64::from(w.agent_dir));
                    w.mission.as_str()
                }
            };
            if !matches!(&self.missions[i], Some((text, _)) if text == mission) {
                self.missions[i] = Some((mission.to_string(), PyString::new(py, mission).unbind()));
            }
        }
        let missions = PyTuple::new(
            py,
            self.missions
                .iter()
                .map(|m| m.as_ref().map(|(_, s)| s.clone_ref(py))),
        )?;
        if matches!(self.vectors, Vectors::FetchAttr(_)) {
            return Ok(missions.into_any());
        }
        Ok((PyArray1::from_vec(py, dirs), missions)
            .into_pyobject(py)?
            .into_any())
    }

    /// `[N, actions]` availability where the environment knows it before acting, else `None`.
    fn masks<'py>(&mut self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        if !self.masked {
            return Ok(None);
        }
        let k = self.n_actions as usize;
        each!(&self.vectors, v => {
            for (e, row) in v.envs().iter().zip(self.mask.chunks_exact_mut(k)) {
                e.action_mask(row);
            }
        });
        let m = PyArray1::from_slice(py, &self.mask).reshape([self.n, k])?;
        Ok(Some(m.into_any()))
    }
}

#[pymethods]
impl PyVecEnv {
    /// `VecEnv(id, params_json, num_envs, threads)`.
    #[new]
    fn new(id: &str, params_json: &str, num_envs: usize, threads: usize) -> PyResult<PyVecEnv> {
        if num_envs == 0 || num_envs > 1 << 16 {
            return Err(PyValueError::new_err(format!(
                "num_envs must be from 1 to 65536, got {num_envs}"
            )));
        }
        if threads == 0 || threads > 1024 {
            return Err(PyValueError::new_err(format!(
                "threads must be from 1 to 1024, got {threads}"
            )));
        }
        let spec = spec_of(id, params_json)?;
        let entry = agir_envs::lookup(id).map_err(|e| PyValueError::new_err(e.to_string()))?;
        let first = make(&spec).map_err(|e| PyValueError::new_err(e.to_string()))?;
        let obs_len = first.observation_space().len();
        if num_envs.saturating_mul(obs_len) > MAX_BATCH_BYTES {
            return Err(PyValueError::new_err(format!(
                "{num_envs} copies of {obs_len} observation elements would take more than {} MiB \
                 per batch: use fewer copies or smaller observations",
                MAX_BATCH_BYTES >> 20
            )));
        }
        let mut envs = Vec::with_capacity(num_envs);
        envs.push(first);
        for _ in 1..num_envs {
            envs.push(make(&spec).map_err(|e| PyValueError::new_err(e.to_string()))?);
        }
        let n_actions = envs[0].action_space().cardinality().unwrap_or(0);
        let obs_shape = envs[0].observation_space().shape;
        let kind = envs_kind(&envs[0]);
        let bad = |e: agir_core::vector::VecError| PyValueError::new_err(e.to_string());
        let all = envs.into_iter();
        macro_rules! collect {
            ($variant:ident) => {
                all.map(|e| match e {
                    AnyEnv::$variant(x) => Ok(x),
                    _ => Err(PyRuntimeError::new_err("copies of different types")),
                })
                .collect::<PyResult<Vec<_>>>()?
            };
        }
        let vectors = match kind {
            Kind::Grid => Vectors::Grid(vector(collect!(Grid), threads).map_err(bad)?),
            Kind::Rewardless => {
                Vectors::Rewardless(vector(collect!(Rewardless), threads).map_err(bad)?)
            }
            Kind::ForbiddenRooms => {
                Vectors::ForbiddenRooms(vector(collect!(ForbiddenRooms), threads).map_err(bad)?)
            }
            Kind::FetchAttr => {
                Vectors::FetchAttr(vector(collect!(FetchAttr), threads).map_err(bad)?)
            }
            Kind::Text => {
                return Err(PyValueError::new_err(format!(
                    "{}: text games have no native vector environment; use \
                     gymnasium.make_vec(..., vectorization_mode='sync')",
                    entry.id
                )));
            }
        };
        let mut probe = vec![false; n_actions as usize];
        let masked = each!(&vectors, v => v.envs()[0].action_mask(&mut probe));
        Ok(PyVecEnv {
            masked,
            id: entry.id.to_string(),
            family: entry.family,
            vectors,
            n: num_envs,
            n_actions,
            obs_shape,
            actions: vec![0; num_envs],
            mask: vec![false; num_envs * n_actions as usize],
            missions: (0..num_envs).map(|_| None).collect(),
            started: false,
        })
    }

    /// The registered id.
    #[getter]
    fn id(&self) -> &str {
        &self.id
    }

    /// The environment family.
    #[getter]
    fn family(&self) -> &'static str {
        family_name(self.family)
    }

    /// Copies in the vector.
    #[getter]
    fn num_envs(&self) -> usize {
        self.n
    }

    /// Discrete actions per copy.
    #[getter]
    fn n_actions(&self) -> u64 {
        self.n_actions
    }

    /// The shape of one copy's raw observation.
    #[getter]
    fn obs_shape(&self) -> Vec<usize> {
        self.obs_shape.clone()
    }

    /// Resets every copy for a run seeded with `seed`; returns
    /// `(observations, extras, rewards, terminated, truncated, rejected, effective, masks)`.
    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> PyResult<Bound<'py, PyTuple>> {
        let vectors = &mut self.vectors;
        let obs = py.allow_threads(|| {
            each!(vectors, v => {
                v.reset(seed);
                v.take_observations()
            })
        });
        self.started = true;
        self.outputs(py, obs)
    }

    /// Steps copy `i` with `actions[i]` (copies whose episode ended on the last step are
    /// reset instead, their action ignored); returns what [`PyVecEnv::reset`] returns.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray1<'py, i64>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        if !self.started {
            return Err(PyRuntimeError::new_err(format!(
                "{}: call reset() before step()",
                self.id
            )));
        }
        let given = actions.as_slice()?;
        if given.len() != self.n {
            return Err(PyValueError::new_err(format!(
                "got {} actions for {} environments: give one action per copy",
                given.len(),
                self.n
            )));
        }
        for (i, (&a, slot)) in given.iter().zip(self.actions.iter_mut()).enumerate() {
            *slot = crate::env::check_action(i128::from(a), self.n_actions)
                .map_err(|e| PyValueError::new_err(format!("environment {i}: {e}")))?;
        }
        let (vectors, acts) = (&mut self.vectors, &self.actions);
        let obs =
            py.allow_threads(|| each!(vectors, v => v.step(acts).map(|()| v.take_observations())));
        let obs = obs.map_err(|e| PyValueError::new_err(format!("{}: {e}", self.id)))?;
        self.outputs(py, obs)
    }
}

/// Which vector an environment goes into.
enum Kind {
    Grid,
    Rewardless,
    ForbiddenRooms,
    FetchAttr,
    Text,
}

fn envs_kind(e: &AnyEnv) -> Kind {
    match e {
        AnyEnv::Grid(_) => Kind::Grid,
        AnyEnv::Rewardless(_) => Kind::Rewardless,
        AnyEnv::ForbiddenRooms(_) => Kind::ForbiddenRooms,
        AnyEnv::FetchAttr(_) => Kind::FetchAttr,
        AnyEnv::Text(_) => Kind::Text,
    }
}
