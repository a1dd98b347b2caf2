//! HIGhER's goal-conditioned dueling double DQN: acting on stacked views under an
//! instruction, storing episodes (and their relabelled copies) in replay, and the learner step.
//!
//! A stored frame is the whole observation, image then instruction tokens; the network reads
//! the images of the stacked frames and the instruction of the newest one. A relabelled copy
//! of an episode is its frames with the instruction part rewritten, stored as an episode of
//! its own.

use burn::module::Module;
use burn::optim::grad_clipping::GradientClippingConfig;
use burn::optim::{GradientsParams, ModuleOptimizer, RmsPropConfig};
use burn::tensor::{Device, Int, Tensor, TensorData};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::config::HigherConfig;
use super::network::{GoalNet, GoalNetConfig};
use crate::checkpoint::{Checkpoint, CheckpointError};
use crate::dqn::agent::{load_q_learner, save_q_learner};
use crate::dqn::{argmax, LearnStats, Memory};
use crate::losses::huber;
use crate::nn::{cpu, to_vec};
use crate::replay::{Batch, NStep, PrioritizedReplay, ReplayBuffer, ReplayConfig};
use crate::TrainError;

/// Where an observation's image and instruction lie (from the space's `image [V, V, C]` and
/// `mission [L]` parts).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GoalLayout {
    /// Stacked frames.
    pub frames: usize,
    /// Side of the view.
    pub view: usize,
    /// Channels per view cell.
    pub channels: usize,
    /// Offset of the image in a frame.
    pub image_offset: usize,
    /// Offset of the instruction tokens in a frame.
    pub mission_offset: usize,
    /// Tokens of the instruction.
    pub mission_len: usize,
    /// Bytes of one frame (the whole observation).
    pub frame_len: usize,
    /// The padding token.
    pub pad: u8,
}

impl GoalLayout {
    /// The layout of `space` (parts `image [V, V, C]` and `mission [L]`) stacked `frames` times.
    pub fn of(
        space: &agir_core::ObservationSpace,
        frames: usize,
        pad: u8,
    ) -> Result<GoalLayout, TrainError> {
        let image = space
            .part("image")
            .filter(|p| p.shape.len() == 3 && p.shape[0] == p.shape[1])
            .ok_or_else(|| {
                TrainError::env("HIGhER needs an observation part `image` of shape [V, V, C]")
            })?;
        let mission = space
            .part("mission")
            .filter(|p| p.shape.len() == 1 && p.shape[0] > 0)
            .ok_or_else(|| {
                TrainError::env(
                    "HIGhER needs an observation part `mission` of shape [L] (token ids)",
                )
            })?;
        Ok(GoalLayout {
            frames,
            view: image.shape[0],
            channels: image.shape[2],
            image_offset: image.offset,
            mission_offset: mission.offset,
            mission_len: mission.shape[0],
            frame_len: space.len(),
            pad,
        })
    }

    /// Bytes of a stacked observation.
    pub fn obs_len(&self) -> usize {
        self.frames * self.frame_len
    }

    /// The instruction tokens of a frame.
    pub fn mission<'a>(&self, frame: &'a [u8]) -> &'a [u8] {
        &frame[self.mission_offset..self.mission_offset + self.mission_len]
    }

    /// The image of a frame.
    pub fn image<'a>(&self, frame: &'a [u8]) -> &'a [u8] {
        let n = self.view * self.view * self.channels;
        &frame[self.image_offset..self.image_offset + n]
    }

    /// The network's inputs for `batch` stacked observations: views `[B, frames * C, V, V]`
    /// (raw codes, channel `f * C + c`), the newest frame's instruction `[B, L]` and its
    /// length in non-padding tokens.
    pub fn inputs(
        &self,
        obs: &[u8],
        batch: usize,
        device: &Device,
    ) -> (Tensor<4>, Tensor<2, Int>, Vec<usize>) {
        let (v, c, k) = (self.view, self.channels, self.frames);
        let cell = v * v;
        let mut views = vec![0.0f32; batch * k * c * cell];
        let mut tokens = Vec::with_capacity(batch * self.mission_len);
        let mut lengths = Vec::with_capacity(batch);
        for b in 0..batch {
            let stack = &obs[b * self.obs_len()..(b + 1) * self.obs_len()];
            for f in 0..k {
                let frame = &stack[f * self.frame_len..(f + 1) * self.frame_len];
                for (i, px) in self.image(frame).chunks_exact(c).enumerate() {
                    for (ch, &x) in px.iter().enumerate() {
                        views[((b * k + f) * c + ch) * cell + i] = f32::from(x);
                    }
                }
            }
            let newest = &stack[(k - 1) * self.frame_len..];
            let m = self.mission(newest);
            tokens.extend(m.iter().map(|&t| i64::from(t)));
            lengths.push(m.iter().filter(|&&t| t != self.pad).count().max(1));
        }
        (
            Tensor::from_data(TensorData::new(views, [batch, k * c, v, v]), device),
            Tensor::from_data(TensorData::new(tokens, [batch, self.mission_len]), device),
            lengths,
        )
    }
}

/// The goal-conditioned DQN: networks, optimiser, replay and its random stream.
pub struct GoalDqn {
    cfg: HigherConfig,
    layout: GoalLayout,
    actions: usize,
    train_device: Device,
    act_device: Device,
    q: GoalNet,
    target: GoalNet,
    optim: ModuleOptimizer,
    /// The replay buffer (frames stored once, stacks rebuilt at sampling).
    pub buffer: Memory,
    batch: Batch,
    rng: Xoshiro256PlusPlus,
    grad_steps: u64,
}

fn optimizer(cfg: &HigherConfig) -> ModuleOptimizer {
    RmsPropConfig::new()
        .with_alpha(cfg.rms_alpha)
        .with_momentum(0.0)
        .with_epsilon(cfg.rms_eps)
        .with_grad_clipping(
            (cfg.grad_clamp > 0.0).then_some(GradientClippingConfig::Value(cfg.grad_clamp)),
        )
        .init()
}

impl GoalDqn {
    /// An agent for `actions` actions on observations laid out as `layout`.
    pub fn new(
        cfg: &HigherConfig,
        actions: usize,
        vocab: usize,
        layout: GoalLayout,
    ) -> Result<GoalDqn, TrainError> {
        cfg.validate()?;
        let net = GoalNetConfig {
            channels: layout.frames * layout.channels,
            view: layout.view,
            vocab,
            embed: 32,
            gru: 128,
            instruction: 32,
            fusion: cfg.fusion()?,
            head_hidden: cfg.head_hidden,
            actions,
        };
        if layout.view < 7 {
            return Err(TrainError::Env(format!(
                "HIGhER's encoder needs views of at least 7 x 7, got {}",
                layout.view
            )));
        }
        let q = crate::nn::seeded(cfg.seed, |d| crate::nn::materialised(net.init(d)));
        let target = q.valid();
        let replay = ReplayConfig {
            capacity: cfg.buffer_size,
            frame_len: layout.frame_len,
            frame_stack: layout.frames,
            n_step: NStep {
                n: cfg.n_step,
                gamma: cfg.gamma as f32,
            },
        };
        let buffer = match cfg.prioritized {
            Some(p) => Memory::Prioritized(PrioritizedReplay::new(replay, p)?),
            None => Memory::Uniform(ReplayBuffer::new(replay)?),
        };
        Ok(GoalDqn {
            cfg: cfg.clone(),
            layout,
            actions,
            train_device: cpu(true),
            act_device: cpu(false),
            q,
            target,
            optim: optimizer(cfg),
            buffer,
            batch: Batch::new(),
            rng: Xoshiro256PlusPlus::seed_from_u64(cfg.seed ^ 0x4816_4E52),
            grad_steps: 0,
        })
    }

    /// The observation layout.
    pub fn layout(&self) -> GoalLayout {
        self.layout
    }

    /// Gradient steps taken.
    pub fn grad_steps(&self) -> u64 {
        self.grad_steps
    }

    /// Copies the online network into the target network.
    pub fn update_target(&mut self) {
        self.target = self.q.valid();
    }

    /// Q-values of one stacked observation.
    pub fn q_values(&self, obs: &[u8]) -> Vec<f32> {
        let (v, t, l) = self.layout.inputs(obs, 1, &self.act_device);
        to_vec(self.q.valid().forward(v, t, &l))
    }

    /// Epsilon-greedy action for `obs`.
    pub fn act(&mut self, obs: &[u8], eps: f64) -> u32 {
        if self.rng.random_bool(eps.clamp(0.0, 1.0)) {
            return self.rng.random_range(0..self.actions as u32);
        }
        argmax(&self.q_values(obs)) as u32
    }

    /// The agent's random stream (relabelling draws from it too, so a run is one stream).
    pub fn rng(&mut self) -> &mut Xoshiro256PlusPlus {
        &mut self.rng
    }

    /// One learner step on a sampled batch; `None` until the buffer holds a batch.
    pub fn learn(&mut self) -> Result<Option<LearnStats>, TrainError> {
        let b = self.cfg.batch_size;
        if self.buffer.transitions() < b {
            return Ok(None);
        }
        self.buffer
            .replay()
            .sample_batch(b, self.grad_steps, &mut self.rng, &mut self.batch)?;
        let layout = self.layout;
        let d = &self.train_device;
        let (v, t, l) = layout.inputs(&self.batch.obs, b, d);
        let instruction = self.q.encode_instructions(t, &l);
        // Targets without gradient: r + discount * Q_target(s', argmax_a Q(s', a)). A next state
        // is of the same episode as its state, so it has the same instruction: the online
        // network's code of it is reused.
        let (nv, nt, nl) = layout.inputs(&self.batch.next_obs, b, &self.act_device);
        let next_target = self.target.forward(nv.clone(), nt, &nl);
        let next_value = if self.cfg.double {
            let code =
                Tensor::<2>::from_data(instruction.clone().detach().into_data(), &self.act_device);
            let best = self.q.valid().forward_encoded(nv, code).argmax(1);
            next_target.gather(1, best)
        } else {
            next_target.max_dim(1)
        };
        let next_value = to_vec(next_value);
        let targets: Vec<f32> = (0..b)
            .map(|i| self.batch.rewards[i] + self.batch.discounts[i] * next_value[i])
            .collect();
        let targets = Tensor::<1>::from_data(TensorData::new(targets, [b]), d);
        let weights = Tensor::<1>::from_data(TensorData::new(self.batch.weights.clone(), [b]), d);
        let actions = Tensor::<2, Int>::from_data(
            TensorData::new(
                self.batch.actions.iter().map(|&a| i64::from(a)).collect(),
                [b, 1],
            ),
            d,
        );
        let q_taken = self
            .q
            .forward_encoded(v, instruction)
            .gather(1, actions)
            .reshape([b]);
        let delta = q_taken.clone() - targets;
        if matches!(self.buffer, Memory::Prioritized(_)) {
            let errors = to_vec(delta.clone().detach());
            self.buffer
                .replay_mut()
                .update_priorities(&self.batch.indices, &errors)?;
        }
        let loss = (huber(delta, self.cfg.huber_delta) * weights).mean();
        let stats = LearnStats {
            td: to_vec(loss.clone()).first().copied().unwrap_or(f32::NAN),
            q_mean: to_vec(q_taken.mean()).first().copied().unwrap_or(f32::NAN),
            ..LearnStats::default()
        };
        let grads = GradientsParams::from_grads(loss.backward(), &self.q);
        self.q = self.optim.step(self.cfg.lr, self.q.clone(), grads);
        self.grad_steps += 1;
        Ok(Some(stats))
    }

    /// Saves the Q-network as `q.safetensors` in `dir` (the exported model).
    pub fn save(&self, dir: &std::path::Path) -> Result<(), CheckpointError> {
        crate::checkpoint::save_module(&self.q.valid(), &dir.join("q.safetensors"))
    }

    /// Loads a network saved by [`GoalDqn::save`] (online and target).
    pub fn load(&mut self, dir: &std::path::Path) -> Result<(), CheckpointError> {
        let mut q = self.q.valid();
        crate::checkpoint::load_module(&mut q, &dir.join("q.safetensors"))?;
        self.q = q.to_device(&self.train_device);
        self.target = self.q.valid();
        Ok(())
    }
}

/// Everything training needs to continue exactly: the exported model, the training networks
/// and optimiser state, the replay and the random stream (the files of [`crate::dqn::DqnAgent`]'s
/// checkpoint without a classifier).
impl Checkpoint for GoalDqn {
    fn save_checkpoint(&self, dir: &std::path::Path) -> Result<(), CheckpointError> {
        std::fs::create_dir_all(dir).map_err(|e| CheckpointError::io("create", dir, e))?;
        self.save(dir)?;
        let nets = (&self.q, &self.optim, &self.target);
        save_q_learner(dir, nets, &self.buffer, self.grad_steps, &self.rng)
    }

    fn load_checkpoint(&mut self, dir: &std::path::Path) -> Result<(), CheckpointError> {
        let nets = (&mut self.q, &mut self.optim, &mut self.target);
        load_q_learner(
            dir,
            nets,
            &mut self.buffer,
            &mut self.grad_steps,
            &mut self.rng,
        )
    }
}
