//! Rollouts, shared by the policy-gradient learners (IMPALA, PPO): the [`Actor`] of IMPALA
//! (Espeholt et al. 2018, sec. 3), a vector of environments stepped together with one batched
//! inference per step by a copy of the learner's policy, producing [`Unroll`]s of T steps per
//! environment with the behaviour policy's log-probabilities; and what learners do with unrolls
//! (intrinsic scoring, action-mask biases, stacked recurrent states).

use agir_core::seed::splitmix64;
use agir_core::{Env, VecEnv};
use burn::tensor::{Device, Tensor, TensorData};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use crate::checkpoint::CheckpointError;
use crate::intrinsic::{
    EpisodicCounts, FullState, IntrinsicLosses, IntrinsicReward, TransitionBatch,
};
use crate::nn::LstmState;
use crate::nn::{cpu, to_vec, GridView};
use crate::nn::{CoreState, PolicyNet};
use crate::TrainError;

/// T steps of one environment, as the learner consumes them. Time index `t` in `0..T` for
/// steps, `0..=T` for observations.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Unroll {
    /// Steps T.
    pub len: usize,
    /// Observations `x_0 .. x_T` (`[T + 1, V, V, 3]`); `x_T` is only bootstrapped from.
    pub obs: Vec<u8>,
    /// `s_{t+1}` of each step (`[T, V, V, 3]`): `x_{t+1}`, except on a step that ends an
    /// episode, where it is the episode's last observation (`x_{t+1}` is then the next
    /// episode's first).
    pub next_obs: Vec<u8>,
    /// Actions `a_t`.
    pub actions: Vec<u32>,
    /// Extrinsic rewards `r_t`.
    pub rewards: Vec<f32>,
    /// The episode ended with step `t` (terminated or truncated; both stop the return, as in
    /// TorchBeast).
    pub done: Vec<bool>,
    /// `x_t` starts an episode (`[T + 1]`): the recurrent state is zeroed before it.
    pub reset: Vec<bool>,
    /// The environment's `effective` feedback of each step.
    pub effective: Vec<bool>,
    /// Full-state key of `s_{t+1}`.
    pub next_state_key: Vec<u64>,
    /// Episodic count `N^tau(s_{t+1})`, this visit included.
    pub episodic_count: Vec<u32>,
    /// The step reached the goal the environment had set ([`FullState::goal_reached`]).
    pub goal_reached: Vec<bool>,
    /// `log mu(a_t | x_t)` under the behaviour policy.
    pub behaviour_log_prob: Vec<f32>,
    /// Which actions were available at each step (`[T, A]`, row-major) when the environment
    /// gives a mask ([`agir_core::Env::action_mask`]); empty otherwise. Unavailable actions
    /// are never sampled and get no probability in the learner either.
    pub masks: Vec<bool>,
    /// LSTM `h` before `x_0` (empty without an LSTM).
    pub initial_h: Vec<f32>,
    /// LSTM `c` before `x_0`.
    pub initial_c: Vec<f32>,
    /// The version of the policy that acted (learner steps taken when the unroll began).
    pub policy_version: u64,
}

/// Visits of agent cells `(x, y)`, with counts.
pub type Visits = Vec<((u32, u32), u64)>;

/// What an actor saw since it was last asked ([`Actor::take_tally`]): the agent cells it
/// visited and, per action, how often it was taken (`U(a)`) and how often it changed the state
/// (`I(a)`), whatever the intrinsic reward (thesis Fig. 3.9 compares them across methods).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Tally {
    /// Agent cells `s_{t+1}` with their visits, sorted.
    pub visits: Visits,
    /// Uses of each action.
    pub uses: Vec<u64>,
    /// Effective uses of each action.
    pub effective: Vec<u64>,
    /// Seconds spent stepping environments, sampling actions and filling the unrolls.
    pub env_seconds: f64,
    /// Seconds spent in the policy's batched inference (and sampling).
    pub inference_seconds: f64,
}

/// A finished episode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EpisodeStats {
    /// Undiscounted extrinsic return.
    pub episode_return: f64,
    /// Steps.
    pub length: u64,
    /// Ended by reaching the goal (terminated with a positive reward).
    pub success: bool,
    /// The task's success condition held at some step ([`FullState::task_solved`]): in a
    /// rewardless run, the episode would have collected the extrinsic reward.
    pub task_solved: bool,
}

/// An [`Actor`]'s state in a checkpoint ([`Actor::snapshot`], [`Actor::restore`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ActorState {
    /// Each environment's next episode index.
    pub episodes: Vec<u64>,
    /// Each environment's actions since its last reset.
    pub since_reset: Vec<Vec<u32>>,
    /// Whether each environment's next step begins an episode.
    pub reset: Vec<bool>,
    /// The recurrent hidden states, `[n, H]` row-major (empty without a core).
    pub h: Vec<f32>,
    /// The recurrent cell states, as `h`.
    pub c: Vec<f32>,
    /// Each environment's episodic counts.
    pub counts: Vec<EpisodicCounts>,
    /// Each environment's running episode.
    pub running: Vec<EpisodeStats>,
    /// The action-sampling stream.
    pub rng: Xoshiro256PlusPlus,
    /// Cell visits not yet taken by [`Actor::take_tally`].
    pub visits: Visits,
    /// Action uses not yet taken.
    pub uses: Vec<u64>,
    /// Effective action uses not yet taken.
    pub effective_uses: Vec<u64>,
}

/// A vector of environments ([`agir_core::VecEnv`], which steps, seeds and auto-resets them)
/// with their recurrent states, episodic counts and random stream.
pub struct Actor<E: Env<Obs = u8, Action = u32> + FullState + Send> {
    envs: VecEnv<E>,
    reset: Vec<bool>,
    /// The actions of each environment's current episode, to rebuild it on resume.
    since_reset: Vec<Vec<u32>>,
    state: CoreState,
    counts: Vec<EpisodicCounts>,
    running: Vec<EpisodeStats>,
    rng: Xoshiro256PlusPlus,
    device: Device,
    visits: std::collections::HashMap<(u32, u32), u64>,
    uses: Vec<u64>,
    effective_uses: Vec<u64>,
    /// This step's actions and what each environment's full state said after it.
    actions: Vec<u32>,
    seen: Vec<Seen>,
    env_seconds: f64,
    inference_seconds: f64,
}

/// What the actor reads of an environment's full state right after a step, before an
/// auto-reset replaces the state that ended the episode.
#[derive(Clone, Copy, Debug, Default)]
struct Seen {
    key: u64,
    goal_reached: bool,
    task_solved: bool,
    cell: Option<(u32, u32)>,
}

impl<E: Env<Obs = u8, Action = u32> + FullState + Send> Actor<E> {
    /// An actor over `envs`, whose global indices start at `first_id`; every environment's
    /// episodes are numbered from `first_episode` (0 for a new run; a resumed run passes its
    /// frame count, above any episode index used before). `stream` picks the action-sampling
    /// stream (the actor's index and the run's resume count). Refuses an empty vector or
    /// environments of different observation sizes.
    pub fn new(
        envs: Vec<E>,
        first_id: u64,
        first_episode: u64,
        seed: u64,
        stream: u64,
    ) -> Result<Actor<E>, TrainError> {
        let n = envs.len();
        let mut envs = VecEnv::new(envs)?;
        envs.reset_numbered(seed, first_id, first_episode);
        let mut a = Actor {
            envs,
            reset: vec![true; n],
            since_reset: vec![Vec::new(); n],
            state: None,
            counts: vec![EpisodicCounts::default(); n],
            running: vec![EpisodeStats::default(); n],
            rng: Xoshiro256PlusPlus::seed_from_u64(splitmix64(seed ^ 0xAC70_5EED) ^ stream),
            device: cpu(false),
            visits: std::collections::HashMap::new(),
            uses: Vec::new(),
            effective_uses: Vec::new(),
            actions: vec![0; n],
            seen: vec![Seen::default(); n],
            env_seconds: 0.0,
            inference_seconds: 0.0,
        };
        for i in 0..n {
            a.episode_started(i);
        }
        Ok(a)
    }

    /// Environments stepped.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Whether the actor has no environment (never: construction requires one).
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// The agent cells `s_{t+1}` visited and the actions used since the last call, for
    /// state-visitation heatmaps and per-action usage charts.
    pub fn take_tally(&mut self) -> Tally {
        let mut visits: Visits = self.visits.drain().collect();
        visits.sort_unstable();
        Tally {
            visits,
            uses: std::mem::take(&mut self.uses),
            effective: std::mem::take(&mut self.effective_uses),
            env_seconds: std::mem::take(&mut self.env_seconds),
            inference_seconds: std::mem::take(&mut self.inference_seconds),
        }
    }

    /// The bookkeeping of environment `i`'s new episode (the vector has reset it).
    fn episode_started(&mut self, i: usize) {
        self.counts[i].reset(self.envs.envs()[i].state_key());
        self.running[i] = EpisodeStats::default();
        self.reset[i] = true;
        self.since_reset[i].clear();
    }

    /// What the actor needs to continue exactly where it is: each environment's episode (its
    /// index and the actions taken since its reset, which replay it, as every environment is
    /// deterministic given its seed and actions), the recurrent states, the episodic counts,
    /// the running episode statistics, the sampling stream and the tallies not yet taken.
    pub fn snapshot(&self) -> ActorState {
        let (h, c) = match &self.state {
            Some(s) => (to_vec(s.h.clone()), to_vec(s.c.clone())),
            None => (Vec::new(), Vec::new()),
        };
        let mut visits: Visits = self.visits.iter().map(|(&k, &v)| (k, v)).collect();
        visits.sort_unstable();
        ActorState {
            // The checkpoint keeps each environment's next episode index.
            episodes: self.envs.episodes().iter().map(|e| e + 1).collect(),
            since_reset: self.since_reset.clone(),
            reset: self.reset.clone(),
            h,
            c,
            counts: self.counts.clone(),
            running: self.running.clone(),
            rng: self.rng.clone(),
            visits,
            uses: self.uses.clone(),
            effective_uses: self.effective_uses.clone(),
        }
    }

    /// Continues from a [`Actor::snapshot`] taken of an actor built the same way (same
    /// environments, ids and seed): each environment is reset to its episode and its actions
    /// replayed. An environment whose replay fails or differs in number is an error.
    pub fn restore(&mut self, snapshot: &ActorState) -> Result<(), CheckpointError> {
        let n = self.envs.len();
        let lens = [
            snapshot.episodes.len(),
            snapshot.since_reset.len(),
            snapshot.reset.len(),
            snapshot.counts.len(),
            snapshot.running.len(),
        ];
        if lens.iter().any(|&l| l != n) {
            return Err(CheckpointError::Mismatch(format!(
                "the checkpoint's actor holds {lens:?} environments, this run has {n}: resume \
                 with the same config"
            )));
        }
        if snapshot.h.len() != snapshot.c.len() || !snapshot.h.len().is_multiple_of(n.max(1)) {
            return Err(CheckpointError::Mismatch(
                "the checkpoint's recurrent states are damaged".into(),
            ));
        }
        for i in 0..n {
            let episode = snapshot.episodes[i].checked_sub(1).ok_or_else(|| {
                CheckpointError::Mismatch(
                    "the checkpoint's actor has an environment that never started".into(),
                )
            })?;
            self.envs
                .restore_copy(i, episode, &snapshot.since_reset[i])
                .map_err(|e| CheckpointError::Mismatch(e.to_string()))?;
        }
        self.since_reset = snapshot.since_reset.clone();
        self.reset = snapshot.reset.clone();
        self.counts = snapshot.counts.clone();
        self.running = snapshot.running.clone();
        self.rng = snapshot.rng.clone();
        self.visits = snapshot.visits.iter().copied().collect();
        self.uses = snapshot.uses.clone();
        self.effective_uses = snapshot.effective_uses.clone();
        self.state = if snapshot.h.is_empty() {
            None
        } else {
            let hs = snapshot.h.len() / n;
            let t = |v: &[f32]| {
                Tensor::<2>::from_data(TensorData::new(v.to_vec(), [n, hs]), &self.device)
            };
            Some(LstmState {
                h: t(&snapshot.h),
                c: t(&snapshot.c),
            })
        };
        Ok(())
    }

    /// Plays `t` steps in every environment with `net` (a copy without autodiff) and returns
    /// one unroll per environment and the episodes that ended.
    pub fn unroll(
        &mut self,
        net: &PolicyNet,
        version: u64,
        t: usize,
    ) -> Result<(Vec<Unroll>, Vec<EpisodeStats>), TrainError> {
        let n = self.envs.len();
        let len = self.envs.observation_len();
        let actions_n = net.actions();
        if self.state.is_none() && net.is_recurrent() {
            self.state = net.zero_state(n, &self.device);
        }
        let (h0, c0) = match &self.state {
            Some(s) => (to_vec(s.h.clone()), to_vec(s.c.clone())),
            None => (Vec::new(), Vec::new()),
        };
        let hs = net.state_size();
        let mut out: Vec<Unroll> = (0..n)
            .map(|i| Unroll {
                len: t,
                obs: Vec::with_capacity((t + 1) * len),
                next_obs: Vec::with_capacity(t * len),
                initial_h: h0.get(i * hs..(i + 1) * hs).unwrap_or(&[]).to_vec(),
                initial_c: c0.get(i * hs..(i + 1) * hs).unwrap_or(&[]).to_vec(),
                policy_version: version,
                ..Unroll::default()
            })
            .collect();
        let mut finished = Vec::new();
        let mut mask = vec![true; actions_n];
        self.uses.resize(actions_n, 0);
        self.effective_uses.resize(actions_n, 0);
        for _ in 0..t {
            let clock = std::time::Instant::now();
            let (o, next) = net.step(
                self.envs.observations(),
                n,
                self.state.take(),
                &self.reset,
                &self.device,
            );
            self.state = next;
            let logits = to_vec(o.logits);
            self.inference_seconds += clock.elapsed().as_secs_f64();
            let clock = std::time::Instant::now();
            // Every environment's action, in order (one sampling stream), then one vector step.
            for i in 0..n {
                let u = &mut out[i];
                u.obs
                    .extend_from_slice(&self.envs.observations()[i * len..][..len]);
                u.reset.push(self.reset[i]);
                self.reset[i] = false;
                let row = &logits[i * actions_n..][..actions_n];
                let masked = self.envs.envs()[i].action_mask(&mut mask) && mask.iter().any(|&m| m);
                let (a, logp) = if masked {
                    if u.masks.is_empty() {
                        // The first mask of this unroll: earlier steps had every action.
                        u.masks.resize(u.actions.len() * actions_n, true);
                    }
                    u.masks.extend_from_slice(&mask);
                    let row: Vec<f32> = row
                        .iter()
                        .zip(&mask)
                        .map(|(&l, &m)| if m { l } else { f32::NEG_INFINITY })
                        .collect();
                    sample(&row, &mut self.rng)
                } else {
                    // Once an unroll has masks, every step has a row (all available here).
                    if !u.masks.is_empty() {
                        u.masks.extend(std::iter::repeat_n(true, actions_n));
                    }
                    sample(row, &mut self.rng)
                };
                self.actions[i] = a;
                u.behaviour_log_prob.push(logp);
            }
            self.envs
                .step_inspect(&self.actions, &mut self.seen, |e| Seen {
                    key: e.state_key(),
                    goal_reached: e.goal_reached(),
                    task_solved: e.task_solved(),
                    cell: e.agent_cell(),
                })?;
            for i in 0..n {
                let u = &mut out[i];
                let (a, seen) = (self.actions[i], self.seen[i]);
                let (reward, terminated) = (self.envs.rewards()[i], self.envs.terminated()[i]);
                let done = terminated || self.envs.truncated()[i];
                let effective = self.envs.effective()[i];
                // On a step that ends an episode the vector has reset the environment: the
                // episode's last observation is the final one.
                let next = if done {
                    self.envs.final_observations()
                } else {
                    self.envs.observations()
                };
                u.next_obs.extend_from_slice(&next[i * len..][..len]);
                u.actions.push(a);
                self.since_reset[i].push(a);
                u.rewards.push(reward as f32);
                u.done.push(done);
                u.effective.push(effective);
                self.uses[a as usize] += 1;
                self.effective_uses[a as usize] += u64::from(effective);
                u.next_state_key.push(seen.key);
                u.episodic_count.push(self.counts[i].visit(seen.key));
                u.goal_reached.push(seen.goal_reached);
                if let Some(c) = seen.cell {
                    *self.visits.entry(c).or_insert(0) += 1;
                }
                let r = &mut self.running[i];
                r.task_solved |= seen.task_solved;
                r.episode_return += reward;
                r.length += 1;
                if done {
                    r.success = terminated && reward > 0.0;
                    finished.push(*r);
                    self.episode_started(i);
                }
            }
            self.env_seconds += clock.elapsed().as_secs_f64();
        }
        for (i, u) in out.iter_mut().enumerate() {
            u.obs
                .extend_from_slice(&self.envs.observations()[i * len..][..len]);
            u.reset.push(self.reset[i]);
        }
        Ok((out, finished))
    }
}

/// Samples an action from softmax(`logits`) and returns it with its log-probability.
pub fn sample(logits: &[f32], rng: &mut impl Rng) -> (u32, f32) {
    let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let exps: Vec<f64> = logits.iter().map(|&l| f64::from(l - max).exp()).collect();
    let total: f64 = exps.iter().sum();
    let mut u = rng.random::<f64>() * total;
    let mut pick = exps.len() - 1;
    for (i, e) in exps.iter().enumerate() {
        if u < *e {
            pick = i;
            break;
        }
        u -= e;
    }
    ((pick as u32), (exps[pick] / total).ln() as f32)
}

/// The additive logit bias of the unrolls' action masks, `[B, T, A]` (0 where available, a
/// large negative number where not), or `None` when no unroll carries a mask.
pub fn mask_bias(unrolls: &[Unroll], actions: usize, device: &Device) -> Option<Tensor<3>> {
    if unrolls.iter().all(|u| u.masks.is_empty()) {
        return None;
    }
    let (b, t) = (unrolls.len(), unrolls.first().map_or(0, |u| u.len));
    let mut bias = vec![0.0f32; b * t * actions];
    for (i, u) in unrolls.iter().enumerate() {
        for (j, &m) in u.masks.iter().take(t * actions).enumerate() {
            if !m {
                bias[i * t * actions + j] = -1e9;
            }
        }
    }
    Some(Tensor::from_data(
        TensorData::new(bias, [b, t, actions]),
        device,
    ))
}

/// Scores the `B x T` transitions of `unrolls` (env-major) with an intrinsic reward, then lets
/// it learn from them (RIDE's order): one unscaled bonus per step, and the method's losses.
pub fn score_intrinsic(
    method: &mut dyn IntrinsicReward,
    unrolls: &[Unroll],
    grid: GridView,
) -> Result<(Vec<f32>, IntrinsicLosses), TrainError> {
    let t = unrolls.first().map_or(0, |u| u.len);
    let obs_len = grid.len();
    let obs: Vec<u8> = unrolls
        .iter()
        .flat_map(|u| u.obs[..t * obs_len].iter().copied())
        .collect();
    let next_obs: Vec<u8> = unrolls.iter().flat_map(|u| u.next_obs.clone()).collect();
    let actions: Vec<u32> = unrolls.iter().flat_map(|u| u.actions.clone()).collect();
    let effective: Vec<bool> = unrolls.iter().flat_map(|u| u.effective.clone()).collect();
    let keys: Vec<u64> = unrolls
        .iter()
        .flat_map(|u| u.next_state_key.clone())
        .collect();
    let counts: Vec<u32> = unrolls
        .iter()
        .flat_map(|u| u.episodic_count.clone())
        .collect();
    let done: Vec<bool> = unrolls.iter().flat_map(|u| u.done.clone()).collect();
    let goal_reached: Vec<bool> = unrolls
        .iter()
        .flat_map(|u| u.goal_reached.clone())
        .collect();
    let batch = TransitionBatch {
        grid,
        obs: &obs,
        actions: &actions,
        next_obs: &next_obs,
        effective: &effective,
        next_state_key: &keys,
        episodic_count: &counts,
        done: &done,
        goal_reached: &goal_reached,
        unrolls: unrolls.len(),
    };
    let bonus = method.rewards(&batch)?;
    let losses = method.update(&batch)?;
    Ok((bonus, losses))
}

/// Stacks per-unroll LSTM states into one `[B, H]` state (none without an LSTM).
pub fn stack_states(unrolls: &[&Unroll], hidden: usize, device: &Device) -> CoreState {
    if hidden == 0 {
        return None;
    }
    let b = unrolls.len();
    let h: Vec<f32> = unrolls
        .iter()
        .flat_map(|u| u.initial_h.iter().copied())
        .collect();
    let c: Vec<f32> = unrolls
        .iter()
        .flat_map(|u| u.initial_c.iter().copied())
        .collect();
    Some(LstmState {
        h: Tensor::from_data(TensorData::new(h, [b, hidden]), device),
        c: Tensor::from_data(TensorData::new(c, [b, hidden]), device),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sampling_follows_the_softmax() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let logits = [0.0, (3f32).ln(), f32::NEG_INFINITY];
        let mut hits = [0u32; 3];
        for _ in 0..4000 {
            let (a, lp) = sample(&logits, &mut rng);
            hits[a as usize] += 1;
            let want = [0.25f32, 0.75, 0.0][a as usize].ln();
            assert!((lp - want).abs() < 1e-5);
        }
        assert_eq!(hits[2], 0);
        assert!(
            (f64::from(hits[1]) / 4000.0 - 0.75).abs() < 0.03,
            "{hits:?}"
        );
    }

    #[test]
    fn a_restored_actor_plays_on_exactly_as_the_original() {
        use crate::nn::{seeded, NetworkConfig};
        use burn::module::Module;
        let make = |n: usize| {
            (0..n)
                .map(|_| agir_grid::envs::make("MiniGrid-DoorKey-5x5-v0").unwrap())
                .collect::<Vec<_>>()
        };
        let cfg = NetworkConfig {
            width: 16,
            ..NetworkConfig::default()
        };
        let net = seeded(4, |d| cfg.init(GridView::MINIGRID, 7, d)).valid();
        let mut original = Actor::new(make(3), 0, 0, 11, 0).unwrap();
        // Long enough that some episodes end (DoorKey-5x5 times out at 250 steps).
        let (_, before) = original.unroll(&net, 0, 300).unwrap();
        assert!(!before.is_empty());
        let snapshot = original.snapshot();
        let json = serde_json::to_string(&snapshot).unwrap();
        let snapshot: ActorState = serde_json::from_str(&json).unwrap();
        assert_eq!(snapshot, original.snapshot());
        let mut restored = Actor::new(make(3), 0, 0, 11, 0).unwrap();
        restored.restore(&snapshot).unwrap();
        let (a, ea) = original.unroll(&net, 1, 40).unwrap();
        let (b, eb) = restored.unroll(&net, 1, 40).unwrap();
        assert_eq!(a, b);
        assert_eq!(ea, eb);
        assert_eq!(original.take_tally().visits, restored.take_tally().visits);
        // Another number of environments is refused, not silently mixed.
        let mut other = Actor::new(make(2), 0, 0, 11, 0).unwrap();
        assert!(other
            .restore(&snapshot)
            .unwrap_err()
            .to_string()
            .contains("same config"));
    }

    /// FNV-1a of a value's debug text: a stable digest of a trajectory.
    fn digest(value: &impl std::fmt::Debug) -> u64 {
        format!("{value:?}")
            .bytes()
            .fold(0xcbf2_9ce4_8422_2325, |h, b| {
                (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
            })
    }

    #[test]
    fn an_actors_trajectory_is_the_recorded_one() {
        // Recorded with the actor as it stood at 31108e8: a change of the stepping, seeding,
        // auto-reset or sampling order shows here before it moves a learning curve.
        use crate::nn::{seeded, NetworkConfig};
        use burn::module::Module;
        let envs = (0..3)
            .map(|_| agir_grid::envs::make("MiniGrid-DoorKey-5x5-v0").unwrap())
            .collect::<Vec<_>>();
        let cfg = NetworkConfig {
            width: 16,
            ..NetworkConfig::default()
        };
        let net = seeded(4, |d| cfg.init(GridView::MINIGRID, 7, d)).valid();
        let mut actor = Actor::new(envs, 5, 2, 11, 3).unwrap();
        let mut played = Vec::new();
        for version in 0..3 {
            played.push(actor.unroll(&net, version, 120).unwrap());
        }
        let tally = actor.take_tally();
        assert!(played.iter().any(|(_, done)| !done.is_empty()));
        assert_eq!(
            (
                digest(&played),
                digest(&(tally.visits, tally.uses, tally.effective))
            ),
            (13_069_354_579_309_710_616, 7_675_100_721_293_739_910)
        );
    }
}
