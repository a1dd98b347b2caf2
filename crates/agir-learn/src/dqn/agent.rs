//! Double DQN and DQN-F (thesis Algorithm 1): acting, storing transitions with their feedback,
//! and the learner step.

use agir_core::Env;
use burn::module::Module;
use burn::optim::{GradientsParams, ModuleOptimizer};
use burn::tensor::activation::sigmoid;
use burn::tensor::{Device, Int, Tensor, TensorData};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::config::{DqnConfig, FrontierVariant};
use super::network::{Input, QNetwork};
use crate::checkpoint::{Checkpoint, CheckpointError};
use crate::losses::{bce_with_logits, frontier, frontier_batch, huber};
use crate::nn::{cpu, to_vec};
use crate::optim::{clip_global_norm, ClipMode, OptimizerConfig};
use crate::replay::{
    Batch, NStep, PrioritizedReplay, Replay, ReplayBuffer, ReplayConfig, ReplayError,
};

/// The losses of one learner step.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LearnStats {
    /// Mean TD loss.
    pub td: f32,
    /// Mean frontier loss (DQN-F only).
    pub frontier: f32,
    /// Mean classifier BCE (DQN-F only).
    pub classifier: f32,
    /// Mean Q of the actions taken.
    pub q_mean: f32,
}

/// The agent's replay: uniform, or prioritised when the config asks for it.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub enum Memory {
    /// Uniform sampling.
    Uniform(ReplayBuffer),
    /// Prioritised sampling (sum-tree, importance weights).
    Prioritized(PrioritizedReplay),
}

impl Memory {
    /// The buffer, through the interface both kinds share.
    pub fn replay(&self) -> &dyn Replay {
        match self {
            Memory::Uniform(b) => b,
            Memory::Prioritized(b) => b,
        }
    }

    /// The buffer, mutably.
    pub fn replay_mut(&mut self) -> &mut dyn Replay {
        match self {
            Memory::Uniform(b) => b,
            Memory::Prioritized(b) => b,
        }
    }

    /// See [`Replay::start_episode`].
    pub fn start_episode(&mut self, first_frame: &[u8]) -> Result<(), ReplayError> {
        self.replay_mut().start_episode(first_frame)
    }

    /// See [`Replay::push`].
    pub fn push(
        &mut self,
        action: u32,
        reward: f32,
        terminated: bool,
        truncated: bool,
        rejected: bool,
        next_frame: &[u8],
    ) -> Result<(), ReplayError> {
        self.replay_mut()
            .push(action, reward, terminated, truncated, rejected, next_frame)
    }

    /// See [`Replay::transitions`].
    pub fn transitions(&self) -> usize {
        self.replay().transitions()
    }
}

/// A DQN or DQN-F agent: networks, optimisers, replay and its random stream.
pub struct DqnAgent {
    cfg: DqnConfig,
    actions: usize,
    input: Input,
    frame_len: usize,
    train_device: Device,
    act_device: Device,
    q: QNetwork,
    target: QNetwork,
    q_optim: ModuleOptimizer,
    classifier: Option<(QNetwork, ModuleOptimizer)>,
    /// The replay buffer (frames stored once, stacks rebuilt at sampling).
    pub buffer: Memory,
    batch: Batch,
    rng: Xoshiro256PlusPlus,
    grad_steps: u64,
}

fn q_optimizer(cfg: &DqnConfig) -> ModuleOptimizer {
    cfg.optimizer.build(cfg.grad_clip, cfg.grad_clip_mode)
}

fn classifier_optimizer(cfg: &DqnConfig) -> ModuleOptimizer {
    let wd = cfg
        .frontier
        .as_ref()
        .map_or(0.0, |f| f.classifier_weight_decay);
    OptimizerConfig {
        weight_decay: wd,
        ..cfg.optimizer.clone()
    }
    .build(cfg.grad_clip, cfg.grad_clip_mode)
}

/// Clips by global norm when the config asks for it (per-tensor clipping is the optimiser's).
fn clip<M: Module>(cfg: &DqnConfig, module: &M, grads: &mut GradientsParams) {
    if cfg.grad_clip_mode == ClipMode::Global && cfg.grad_clip > 0.0 {
        clip_global_norm(module, grads, cfg.grad_clip);
    }
}

impl DqnAgent {
    /// An agent for `actions` discrete actions and observations of `frames` stacked
    /// `view x view x 3` MiniGrid frames.
    pub fn new(
        cfg: &DqnConfig,
        actions: usize,
        frames: usize,
        view: usize,
    ) -> Result<DqnAgent, ReplayError> {
        let input = Input::Grid {
            frames,
            view,
            channels: 3,
        };
        DqnAgent::with_input(cfg, actions, input)
    }

    /// An agent for `actions` discrete actions and observations of `space` (see
    /// [`Input::of_space`] for what it reads).
    pub fn for_space(
        cfg: &DqnConfig,
        actions: usize,
        space: &agir_core::ObservationSpace,
    ) -> Result<DqnAgent, crate::TrainError> {
        Ok(DqnAgent::with_input(cfg, actions, Input::of_space(space)?)?)
    }

    /// An agent for `actions` discrete actions and observations read as `input`.
    pub fn with_input(
        cfg: &DqnConfig,
        actions: usize,
        input: Input,
    ) -> Result<DqnAgent, ReplayError> {
        let train_device = cpu(true);
        // Both networks drawn now, under the seed lock: burn would draw them at their first
        // use, interleaved with any other run training in the process (`--jobs`).
        let (q, classifier) = crate::nn::seeded(cfg.seed, |d| {
            let net = |dueling| {
                crate::nn::materialised(QNetwork::new(
                    input,
                    cfg.text_net,
                    cfg.hidden,
                    actions,
                    dueling,
                    d,
                ))
            };
            let q = net(cfg.dueling);
            let classifier = cfg
                .frontier
                .as_ref()
                .filter(|f| f.variant == FrontierVariant::Classifier)
                .map(|_| net(false));
            (q, classifier)
        });
        let target = q.valid();
        let classifier = classifier.map(|c| (c, classifier_optimizer(cfg)));
        let frame_len = input.frame_len();
        let replay = ReplayConfig {
            capacity: cfg.buffer_size,
            frame_len,
            frame_stack: input.frames(),
            n_step: NStep {
                n: cfg.n_step,
                gamma: cfg.gamma,
            },
        };
        let buffer = match cfg.prioritized {
            Some(p) => Memory::Prioritized(PrioritizedReplay::new(replay, p)?),
            None => Memory::Uniform(ReplayBuffer::new(replay)?),
        };
        Ok(DqnAgent {
            cfg: cfg.clone(),
            actions,
            input,
            frame_len,
            act_device: cpu(false),
            train_device,
            q,
            target,
            q_optim: q_optimizer(cfg),
            classifier,
            buffer,
            batch: Batch::new(),
            rng: Xoshiro256PlusPlus::seed_from_u64(cfg.seed ^ 0x5EED_D09F),
            grad_steps: 0,
        })
    }

    /// Copies the online network into the target network.
    pub fn update_target(&mut self) {
        self.target = self.q.valid();
    }

    /// Saves the Q-network (and the classifier, beside it as `classifier.safetensors`).
    pub fn save(&self, dir: &std::path::Path) -> Result<(), CheckpointError> {
        crate::checkpoint::save_module(&self.q.valid(), &dir.join("q.safetensors"))?;
        if let Some((c, _)) = &self.classifier {
            crate::checkpoint::save_module(&c.valid(), &dir.join("classifier.safetensors"))?;
        }
        Ok(())
    }

    /// Loads networks saved by [`DqnAgent::save`].
    pub fn load(&mut self, dir: &std::path::Path) -> Result<(), CheckpointError> {
        let mut q = self.q.valid();
        crate::checkpoint::load_module(&mut q, &dir.join("q.safetensors"))?;
        self.q = q.to_device(&self.train_device);
        self.target = self.q.valid();
        if let Some((c, _)) = self.classifier.as_mut() {
            let mut inner = c.valid();
            crate::checkpoint::load_module(&mut inner, &dir.join("classifier.safetensors"))?;
            *c = inner.to_device(&self.train_device);
        }
        Ok(())
    }

    /// Gradient steps taken.
    pub fn grad_steps(&self) -> u64 {
        self.grad_steps
    }

    /// Q-values of one stacked observation.
    pub fn q_values(&mut self, obs: &[u8]) -> Vec<f32> {
        to_vec(
            self.q
                .valid()
                .forward_bytes(obs, 1, self.input, &self.act_device),
        )
    }

    /// The classifier's validity probabilities for one observation (DQN-F only).
    pub fn validity(&mut self, obs: &[u8]) -> Option<Vec<f32>> {
        let (c, _) = self.classifier.as_ref()?;
        Some(to_vec(sigmoid(c.valid().forward_bytes(
            obs,
            1,
            self.input,
            &self.act_device,
        ))))
    }

    /// Epsilon-greedy action for `obs` with exploration `eps`.
    pub fn act(&mut self, obs: &[u8], eps: f64) -> u32 {
        if self.rng.random_bool(eps.clamp(0.0, 1.0)) {
            return self.rng.random_range(0..self.actions as u32);
        }
        argmax(&self.q_values(obs)) as u32
    }

    /// The newest frame of a stacked observation.
    pub fn newest_frame<'a>(&self, obs: &'a [u8]) -> &'a [u8] {
        &obs[(self.input.frames() - 1) * self.frame_len..]
    }

    /// One learner step on a sampled batch; `None` until the buffer holds a batch.
    pub fn learn(&mut self) -> Option<LearnStats> {
        let b = self.cfg.batch_size;
        if self.buffer.transitions() < b {
            return None;
        }
        self.buffer
            .replay()
            .sample_batch(b, self.grad_steps, &mut self.rng, &mut self.batch)
            .ok()?;
        let input = self.input;
        let (obs, next_obs) = (&self.batch.obs, &self.batch.next_obs);
        let actions = Tensor::<2, Int>::from_data(
            TensorData::new(
                self.batch.actions.iter().map(|&a| a as i64).collect(),
                [b, 1],
            ),
            &self.train_device,
        );
        // Targets, without gradient: r + discount * Q_target(s', argmax_a Q(s', a)).
        let next_target = self
            .target
            .forward_bytes(next_obs, b, input, &self.act_device);
        let next_value = if self.cfg.double {
            let best = self
                .q
                .valid()
                .forward_bytes(next_obs, b, input, &self.act_device)
                .argmax(1);
            next_target.gather(1, best)
        } else {
            next_target.max_dim(1)
        };
        let next_value = to_vec(next_value);
        let targets: Vec<f32> = (0..b)
            .map(|i| self.batch.rewards[i] + self.batch.discounts[i] * next_value[i])
            .collect();
        let targets = Tensor::<1>::from_data(TensorData::new(targets, [b]), &self.train_device);
        let weights = Tensor::<1>::from_data(
            TensorData::new(self.batch.weights.clone(), [b]),
            &self.train_device,
        );

        let q_all = self.q.forward_bytes(obs, b, input, &self.train_device);
        let q_taken = q_all.clone().gather(1, actions.clone()).reshape([b]);
        let delta = q_taken.clone() - targets;
        if matches!(self.buffer, Memory::Prioritized(_)) {
            let errors = to_vec(delta.clone().detach());
            let _ = self
                .buffer
                .replay_mut()
                .update_priorities(&self.batch.indices, &errors);
        }
        let td = (huber(delta, self.cfg.huber_delta) * weights).mean();
        let mut stats = LearnStats {
            td: scalar(&td),
            q_mean: scalar(&q_taken.clone().mean()),
            ..LearnStats::default()
        };
        let mut loss = td * self.cfg.td_weight;

        if let Some(f) = &self.cfg.frontier {
            // DQN-F: only here is the feedback read.
            let rejected: Vec<f32> = self
                .batch
                .rejected
                .iter()
                .map(|&r| f32::from(u8::from(r)))
                .collect();
            let rejected =
                Tensor::<1>::from_data(TensorData::new(rejected, [b]), &self.train_device);
            match self.classifier.as_mut() {
                None => {
                    let fr = frontier_batch(q_taken, rejected, f.margin).mean();
                    stats.frontier = scalar(&fr);
                    loss = loss + fr * f.weight;
                }
                Some((classifier, c_optim)) => {
                    let logits_all = classifier.forward_bytes(obs, b, input, &self.train_device);
                    let p_valid = sigmoid(logits_all.clone().detach());
                    let valid = p_valid.greater_elem(f.threshold);
                    let fr = frontier(
                        q_all,
                        q_taken,
                        valid,
                        rejected.clone(),
                        f.margin,
                        f.raise_valid,
                    )
                    .mean();
                    stats.frontier = scalar(&fr);
                    loss = loss + fr * f.weight;

                    // The classifier learns validity from the taken action only (masked
                    // gradient).
                    let logits = logits_all.gather(1, actions).reshape([b]);
                    let labels = rejected.clone().neg() + 1.0;
                    // Class-balanced: valid and rejected transitions each weigh half of the
                    // loss, as the authors' classifier batches held 50 % feedback transitions.
                    let n_rejected = self.batch.rejected.iter().filter(|&&r| r).count() as f32;
                    let n_valid = b as f32 - n_rejected;
                    let w_rejected = if n_rejected > 0.0 {
                        0.5 * b as f32 / n_rejected
                    } else {
                        0.0
                    };
                    let w_valid = if n_valid > 0.0 {
                        0.5 * b as f32 / n_valid
                    } else {
                        0.0
                    };
                    let class_w = rejected * (w_rejected - w_valid) + w_valid;
                    let bce = (bce_with_logits(logits, labels) * class_w).mean();
                    stats.classifier = scalar(&bce);
                    let mut grads = GradientsParams::from_grads(bce.backward(), classifier);
                    clip(&self.cfg, classifier, &mut grads);
                    *classifier = c_optim.step(f.classifier_lr, classifier.clone(), grads);
                }
            }
        }

        let mut grads = GradientsParams::from_grads(loss.backward(), &self.q);
        clip(&self.cfg, &self.q, &mut grads);
        let lr = self.cfg.lr_at(self.grad_steps);
        self.q = self.q_optim.step(lr, self.q.clone(), grads);
        self.grad_steps += 1;
        if self.cfg.target_update_episodes == 0
            && self.grad_steps.is_multiple_of(self.cfg.target_update)
        {
            self.update_target();
        }
        Some(stats)
    }
}

fn scalar(t: &Tensor<1>) -> f32 {
    to_vec(t.clone()).first().copied().unwrap_or(f32::NAN)
}

/// Index of the largest value (the first on ties).
pub fn argmax(values: &[f32]) -> usize {
    let mut best = 0;
    for (i, &v) in values.iter().enumerate() {
        if v > values[best] {
            best = i;
        }
    }
    best
}

/// What one episode did.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EpisodeStats {
    /// Undiscounted return.
    pub episode_return: f64,
    /// Steps.
    pub length: u64,
    /// Whether it ended on success (terminated with a positive reward).
    pub success: bool,
    /// Rejected actions taken.
    pub forbidden: u64,
}

/// Plays one greedy (or epsilon-greedy) episode without learning.
pub fn play_episode<E: Env<Obs = u8, Action = u32>>(
    agent: &mut DqnAgent,
    env: &mut E,
    seed: u64,
    eps: f64,
    obs: &mut [u8],
) -> Result<EpisodeStats, agir_core::SpaceError> {
    env.reset(seed, obs);
    let mut stats = EpisodeStats::default();
    loop {
        let a = agent.act(obs, eps);
        let st = env.step(&a, obs)?;
        stats.episode_return += st.reward;
        stats.length += 1;
        stats.forbidden += u64::from(st.feedback.rejected);
        if st.done() {
            stats.success = st.terminated && st.reward > 0.0;
            return Ok(stats);
        }
    }
}

/// The counters and random stream of a DQN agent (`agent.json` of its checkpoint).
#[derive(serde::Serialize, serde::Deserialize)]
struct AgentState {
    grad_steps: u64,
    rng: Xoshiro256PlusPlus,
}

/// Writes the training state a Q-learning agent (DQN's, HIGhER's) keeps: the online network
/// and its optimiser (`q`), the target network, the replay and `agent.json`.
pub(crate) fn save_q_learner<M: Module>(
    dir: &std::path::Path,
    (q, optim, target): (&M, &ModuleOptimizer, &M),
    buffer: &Memory,
    grad_steps: u64,
    rng: &Xoshiro256PlusPlus,
) -> Result<(), CheckpointError> {
    use crate::checkpoint::{save_record, save_trained, write_json, write_json_gz};
    save_trained(q, optim, dir, "q")?;
    save_record(target, dir, "target")?;
    write_json_gz(&dir.join("replay.json.gz"), buffer)?;
    let state = AgentState {
        grad_steps,
        rng: rng.clone(),
    };
    write_json(&dir.join("agent.json"), &state)
}

/// Restores what [`save_q_learner`] wrote.
pub(crate) fn load_q_learner<M: Module>(
    dir: &std::path::Path,
    (q, optim, target): (&mut M, &mut ModuleOptimizer, &mut M),
    buffer: &mut Memory,
    grad_steps: &mut u64,
    rng: &mut Xoshiro256PlusPlus,
) -> Result<(), CheckpointError> {
    use crate::checkpoint::{load_record, load_trained, read_json, read_json_gz};
    load_trained(q, optim, dir, "q")?;
    *target = load_record(target.clone(), dir, "target")?;
    *buffer = read_json_gz(&dir.join("replay.json.gz"))?;
    let state: AgentState = read_json(&dir.join("agent.json"))?;
    *grad_steps = state.grad_steps;
    *rng = state.rng;
    Ok(())
}

/// Everything training needs to continue exactly: the exported model (safetensors), the
/// training networks and optimiser states, the replay buffer and the random stream.
impl Checkpoint for DqnAgent {
    fn save_checkpoint(&self, dir: &std::path::Path) -> Result<(), CheckpointError> {
        std::fs::create_dir_all(dir).map_err(|e| CheckpointError::io("create", dir, e))?;
        self.save(dir)?;
        let nets = (&self.q, &self.q_optim, &self.target);
        save_q_learner(dir, nets, &self.buffer, self.grad_steps, &self.rng)?;
        if let Some((c, o)) = &self.classifier {
            crate::checkpoint::save_trained(c, o, dir, "classifier")?;
        }
        Ok(())
    }

    fn load_checkpoint(&mut self, dir: &std::path::Path) -> Result<(), CheckpointError> {
        let nets = (&mut self.q, &mut self.q_optim, &mut self.target);
        load_q_learner(
            dir,
            nets,
            &mut self.buffer,
            &mut self.grad_steps,
            &mut self.rng,
        )?;
        if let Some((c, o)) = self.classifier.as_mut() {
            crate::checkpoint::load_trained(c, o, dir, "classifier")?;
        }
        Ok(())
    }
}
