//! Vector environments: N copies stepped together, with auto-reset.

use rayon::prelude::*;
use thiserror::Error;

use crate::seed::episode_seed;
use crate::{Env, SpaceError};

/// Why a vector step was refused. Nothing was stepped.
#[derive(Debug, Error, PartialEq)]
pub enum VecError {
    /// The number of actions is not the number of environments.
    #[error("got {got} actions for {expected} environments: give exactly one action per copy")]
    WrongActionCount {
        /// Environments in the vector.
        expected: usize,
        /// Actions given.
        got: usize,
    },
    /// One action is outside the action space.
    #[error("action of environment {index}: {source}")]
    BadAction {
        /// Which copy.
        index: usize,
        /// What is wrong with its action.
        source: SpaceError,
    },
    /// A vector was built with invalid parameters.
    #[error("invalid vector environment: {0}")]
    Invalid(String),
}

/// When a copy whose episode ended starts its next one.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum AutoReset {
    /// In the step that ends the episode: the step's observation is the new episode's first,
    /// the ended episode's last one is in [`VecEnv::final_observations`] (agir's learners).
    #[default]
    SameStep,
    /// In the step after: the step that ends the episode returns its last observation, and
    /// the next step ignores the copy's action, resets it and returns the new episode's first
    /// observation with reward 0 and both flags false (Gymnasium 1.x's default,
    /// `AutoresetMode.NEXT_STEP`).
    NextStep,
}

/// N copies of an environment, stepped together.
///
/// Observations live in one contiguous buffer of shape `[N, ...obs shape]` (for the grid
/// `[N, 7, 7, 3]` u8); rewards, `terminated`, `truncated`, `rejected` and `effective` in one slice
/// each. Auto-reset is *same-step*: when copy `i` ends an episode, its final observation is
/// copied to [`VecEnv::final_observations`], the copy is reset at once with the next episode seed
/// and [`VecEnv::observations`] holds the first observation of the new episode; the flags and
/// reward of that step describe the episode that ended, and [`VecEnv::episode_returns`] and
/// [`VecEnv::episode_lengths`] its totals. [`VecEnv::with_autoreset`] chooses Gymnasium's
/// next-step reset instead ([`AutoReset::NextStep`]).
///
/// Episode `e` of copy `i` is seeded with [`episode_seed`]`(seed, i, e)`, so a run is
/// reproducible whatever the number of threads. After construction nothing is allocated per step.
pub struct VecEnv<E: Env> {
    envs: Vec<E>,
    obs_len: usize,
    obs: Vec<E::Obs>,
    final_obs: Vec<E::Obs>,
    rewards: Vec<f64>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
    rejected: Vec<bool>,
    effective: Vec<bool>,
    episode: Vec<u64>,
    running_return: Vec<f64>,
    running_length: Vec<u64>,
    episode_returns: Vec<f64>,
    episode_lengths: Vec<u64>,
    seed: u64,
    /// The number of copy 0 in episode seeds ([`VecEnv::reset_numbered`]).
    first_id: u64,
    autoreset: AutoReset,
    /// Copies whose episode ended on the last step and that the next step resets
    /// ([`AutoReset::NextStep`] only).
    pending: Vec<bool>,
    pool: Option<rayon::ThreadPool>,
}

impl<E: Env + Send> VecEnv<E> {
    /// A vector of the given copies (at least one, all with the same observation size).
    pub fn new(envs: Vec<E>) -> Result<Self, VecError> {
        let Some(first) = envs.first() else {
            return Err(VecError::Invalid(
                "a vector needs at least one environment".into(),
            ));
        };
        let obs_len = first.observation_space().len();
        if let Some(i) = envs
            .iter()
            .position(|e| e.observation_space().len() != obs_len)
        {
            return Err(VecError::Invalid(format!(
                "environment {i} has observations of {} elements, environment 0 of {obs_len}",
                envs[i].observation_space().len()
            )));
        }
        let n = envs.len();
        Ok(VecEnv {
            envs,
            obs_len,
            obs: vec![E::Obs::default(); n * obs_len],
            final_obs: vec![E::Obs::default(); n * obs_len],
            rewards: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            rejected: vec![false; n],
            effective: vec![false; n],
            episode: vec![0; n],
            running_return: vec![0.0; n],
            running_length: vec![0; n],
            episode_returns: vec![0.0; n],
            episode_lengths: vec![0; n],
            seed: 0,
            first_id: 0,
            autoreset: AutoReset::SameStep,
            pending: vec![false; n],
            pool: None,
        })
    }

    /// Steps the copies on `threads` worker threads (1 = on the calling thread).
    pub fn with_threads(mut self, threads: usize) -> Result<Self, VecError> {
        if threads == 0 {
            return Err(VecError::Invalid("threads must be at least 1".into()));
        }
        self.pool = if threads == 1 {
            None
        } else {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .map_err(|e| {
                        VecError::Invalid(format!("cannot start {threads} threads: {e}"))
                    })?,
            )
        };
        Ok(self)
    }

    /// Resets copies whose episode ended as `mode` says (the default is
    /// [`AutoReset::SameStep`]).
    pub fn with_autoreset(mut self, mode: AutoReset) -> Self {
        self.autoreset = mode;
        self
    }

    /// The auto-reset mode.
    pub fn autoreset(&self) -> AutoReset {
        self.autoreset
    }

    /// The number of copies.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Whether the vector is empty (never: construction requires one copy).
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// The elements of one observation.
    pub fn observation_len(&self) -> usize {
        self.obs_len
    }

    /// The copies.
    pub fn envs(&self) -> &[E] {
        &self.envs
    }

    /// Resets every copy for a run seeded with `seed`.
    pub fn reset(&mut self, seed: u64) {
        self.reset_numbered(seed, 0, 0);
    }

    /// [`VecEnv::reset`] for a vector that is part of a larger set: copy `i` is environment
    /// `first_id + i` of the run and its episodes are numbered from `first_episode`, so episode
    /// `e` of copy `i` is seeded with [`episode_seed`]`(seed, first_id + i, e)` (IMPALA's actor
    /// threads each hold such a slice; a resumed run starts its episode numbers above every
    /// one used before).
    pub fn reset_numbered(&mut self, seed: u64, first_id: u64, first_episode: u64) {
        self.seed = seed;
        self.first_id = first_id;
        let len = self.obs_len;
        for (i, (env, obs)) in self
            .envs
            .iter_mut()
            .zip(self.obs.chunks_mut(len))
            .enumerate()
        {
            env.reset(episode_seed(seed, first_id + i as u64, first_episode), obs);
        }
        self.episode.fill(first_episode);
        self.pending.fill(false);
        self.running_return.fill(0.0);
        self.running_length.fill(0);
        self.rewards.fill(0.0);
        self.terminated.fill(false);
        self.truncated.fill(false);
        self.rejected.fill(false);
        self.effective.fill(false);
    }

    /// Steps copy `i` with `actions[i]`, auto-resetting copies whose episode ended.
    pub fn step(&mut self, actions: &[E::Action]) -> Result<(), VecError> {
        // Unit answers take no memory: nothing is allocated.
        let mut none = vec![(); self.envs.len()];
        self.step_inspect(actions, &mut none, |_| ())
    }

    /// [`VecEnv::step`], reading each copy right after its step and before any auto-reset:
    /// `out[i] = inspect(&copy i)`. This is how a caller sees the full state an episode ended
    /// in (a state key, a goal test) though the copy has already started its next episode when
    /// the step returns; the new episode's state is read from [`VecEnv::envs`] after it.
    pub fn step_inspect<R: Send>(
        &mut self,
        actions: &[E::Action],
        out: &mut [R],
        inspect: impl Fn(&E) -> R + Sync,
    ) -> Result<(), VecError> {
        if actions.len() != self.envs.len() || out.len() != self.envs.len() {
            return Err(VecError::WrongActionCount {
                expected: self.envs.len(),
                got: actions.len().min(out.len()),
            });
        }
        for (index, (env, a)) in self.envs.iter().zip(actions).enumerate() {
            env.check_action(a)
                .map_err(|source| VecError::BadAction { index, source })?;
        }
        let len = self.obs_len;
        let (seed, first_id) = (self.seed, self.first_id);
        let mode = self.autoreset;
        let inspect = &inspect;
        match &self.pool {
            None => {
                for (i, (action, out)) in actions.iter().zip(out.iter_mut()).enumerate() {
                    step_one(
                        (seed, first_id),
                        i,
                        mode,
                        (inspect, out),
                        Slot {
                            env: &mut self.envs[i],
                            action,
                            obs: &mut self.obs[i * len..(i + 1) * len],
                            final_obs: &mut self.final_obs[i * len..(i + 1) * len],
                            reward: &mut self.rewards[i],
                            terminated: &mut self.terminated[i],
                            truncated: &mut self.truncated[i],
                            rejected: &mut self.rejected[i],
                            effective: &mut self.effective[i],
                            episode: &mut self.episode[i],
                            pending: &mut self.pending[i],
                            running_return: &mut self.running_return[i],
                            running_length: &mut self.running_length[i],
                            episode_return: &mut self.episode_returns[i],
                            episode_length: &mut self.episode_lengths[i],
                        },
                    )?;
                }
                Ok(())
            }
            Some(pool) => {
                let slots = (
                    out.par_iter_mut(),
                    self.envs.par_iter_mut(),
                    actions.par_iter(),
                    self.obs.par_chunks_mut(len),
                    self.final_obs.par_chunks_mut(len),
                    self.rewards.par_iter_mut(),
                    self.terminated.par_iter_mut(),
                    self.truncated.par_iter_mut(),
                    self.rejected.par_iter_mut(),
                    self.effective.par_iter_mut(),
                    self.episode.par_iter_mut(),
                    (
                        self.running_return.par_iter_mut(),
                        self.running_length.par_iter_mut(),
                        self.episode_returns.par_iter_mut(),
                        self.episode_lengths.par_iter_mut(),
                        self.pending.par_iter_mut(),
                    )
                        .into_par_iter(),
                );
                pool.install(|| {
                    slots.into_par_iter().enumerate().try_for_each(|(i, s)| {
                        let (out, env, action, obs, fin, r, term, trunc, rej, eff, ep, stats) = s;
                        let (ret, length, ep_ret, ep_len, pending) = stats;
                        step_one(
                            (seed, first_id),
                            i,
                            mode,
                            (inspect, out),
                            Slot {
                                env,
                                action,
                                obs,
                                final_obs: fin,
                                reward: r,
                                terminated: term,
                                truncated: trunc,
                                rejected: rej,
                                effective: eff,
                                episode: ep,
                                pending,
                                running_return: ret,
                                running_length: length,
                                episode_return: ep_ret,
                                episode_length: ep_len,
                            },
                        )
                    })
                })
            }
        }
    }

    /// Puts copy `i` back into its episode `episode` after `actions`: resets it with that
    /// episode's seed and replays them (every environment is deterministic given its seed and
    /// actions), its running return and length those of the replayed steps. For resuming a run
    /// from a checkpoint that keeps the actions of each running episode. An error if an action
    /// is refused or the episode ends before the last one (the checkpoint is not of this
    /// environment).
    pub fn restore_copy(
        &mut self,
        i: usize,
        episode: u64,
        actions: &[E::Action],
    ) -> Result<(), VecError> {
        let n = self.envs.len();
        let Some(env) = self.envs.get_mut(i) else {
            return Err(VecError::Invalid(format!(
                "copy {i} of a vector of {n} environments"
            )));
        };
        let len = self.obs_len;
        let obs = &mut self.obs[i * len..(i + 1) * len];
        env.reset(
            episode_seed(self.seed, self.first_id + i as u64, episode),
            obs,
        );
        let (mut ret, mut length) = (0.0, 0);
        for (k, a) in actions.iter().enumerate() {
            let st = env
                .step(a, obs)
                .map_err(|source| VecError::BadAction { index: i, source })?;
            ret += st.reward;
            length += 1;
            if st.done() {
                return Err(VecError::Invalid(format!(
                    "replaying environment {i}'s episode: it ended at step {} of {}",
                    k + 1,
                    actions.len()
                )));
            }
        }
        self.episode[i] = episode;
        self.pending[i] = false;
        self.running_return[i] = ret;
        self.running_length[i] = length;
        Ok(())
    }

    /// The index of each copy's current episode (the `e` of its seed).
    pub fn episodes(&self) -> &[u64] {
        &self.episode
    }

    /// The current observations, `[N, ...obs shape]`.
    pub fn observations(&self) -> &[E::Obs] {
        &self.obs
    }

    /// Moves the current observations out, leaving a buffer of defaults that the next step
    /// fills (every step writes every copy's observation). For callers that hand each step's
    /// batch on, e.g. as a numpy array, without copying it.
    pub fn take_observations(&mut self) -> Vec<E::Obs> {
        let fresh = vec![E::Obs::default(); self.obs.len()];
        std::mem::replace(&mut self.obs, fresh)
    }

    /// Mutable access to copy `i` (for callers that read more of its state after a step,
    /// e.g. a grid's direction and mission).
    pub fn env_mut(&mut self, i: usize) -> Option<&mut E> {
        self.envs.get_mut(i)
    }

    /// The last observation of the episodes that ended on the last step (valid where
    /// `terminated[i] || truncated[i]`).
    pub fn final_observations(&self) -> &[E::Obs] {
        &self.final_obs
    }

    /// Rewards of the last step, exactly as the environments computed them.
    pub fn rewards(&self) -> &[f64] {
        &self.rewards
    }

    /// `terminated` flags of the last step.
    pub fn terminated(&self) -> &[bool] {
        &self.terminated
    }

    /// `truncated` flags of the last step.
    pub fn truncated(&self) -> &[bool] {
        &self.truncated
    }

    /// `rejected` feedback of the last step.
    pub fn rejected(&self) -> &[bool] {
        &self.rejected
    }

    /// `effective` feedback of the last step.
    pub fn effective(&self) -> &[bool] {
        &self.effective
    }

    /// The undiscounted return of the episodes that ended on the last step (valid where done).
    pub fn episode_returns(&self) -> &[f64] {
        &self.episode_returns
    }

    /// The length in steps of the episodes that ended on the last step (valid where done).
    pub fn episode_lengths(&self) -> &[u64] {
        &self.episode_lengths
    }
}

/// The per-copy views one step of one copy writes to.
struct Slot<'a, E: Env> {
    env: &'a mut E,
    action: &'a E::Action,
    obs: &'a mut [E::Obs],
    final_obs: &'a mut [E::Obs],
    reward: &'a mut f64,
    terminated: &'a mut bool,
    truncated: &'a mut bool,
    rejected: &'a mut bool,
    effective: &'a mut bool,
    episode: &'a mut u64,
    pending: &'a mut bool,
    running_return: &'a mut f64,
    running_length: &'a mut u64,
    episode_return: &'a mut f64,
    episode_length: &'a mut u64,
}

/// Steps copy `i`, recording its outputs, then `inspect`s it, then auto-resets it when its
/// episode ended. `seeds` is the run's seed and the number of copy 0.
fn step_one<E: Env, R>(
    seeds: (u64, u64),
    i: usize,
    mode: AutoReset,
    (inspect, out): (&impl Fn(&E) -> R, &mut R),
    s: Slot<'_, E>,
) -> Result<(), VecError> {
    let (seed, id) = (seeds.0, seeds.1 + i as u64);
    if *s.pending {
        // NextStep: the episode ended on the last step; this step starts the next one.
        *s.pending = false;
        s.env.reset(episode_seed(seed, id, *s.episode), s.obs);
        *out = inspect(s.env);
        *s.reward = 0.0;
        *s.terminated = false;
        *s.truncated = false;
        *s.rejected = false;
        *s.effective = false;
        return Ok(());
    }
    let st = s
        .env
        .step(s.action, s.obs)
        .map_err(|source| VecError::BadAction { index: i, source })?;
    *s.reward = st.reward;
    *s.terminated = st.terminated;
    *s.truncated = st.truncated;
    *s.rejected = st.feedback.rejected;
    *s.effective = st.feedback.effective;
    *s.running_return += st.reward;
    *s.running_length += 1;
    *out = inspect(s.env);
    if st.done() {
        *s.episode_return = *s.running_return;
        *s.episode_length = *s.running_length;
        *s.running_return = 0.0;
        *s.running_length = 0;
        *s.episode += 1;
        match mode {
            AutoReset::SameStep => {
                s.final_obs.copy_from_slice(s.obs);
                s.env.reset(episode_seed(seed, id, *s.episode), s.obs);
            }
            AutoReset::NextStep => *s.pending = true,
        }
    }
    Ok(())
}
