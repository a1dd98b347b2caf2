//! AMIGo's teacher (Campero et al. 2021, "Learning with AMIGo: Adversarially Motivated Intrinsic
//! Goals", sec. 3): a goal generator that looks at the full grid and proposes a cell for the
//! student to reach, rewarded when the student reaches it, but not too fast.
//!
//! What is here: the rewards of both sides and the teacher's threshold schedule as pure
//! functions ([`student_reward`], [`teacher_reward`], [`ThresholdSchedule`]), the goal test
//! ([`goal_reached`]), the [`Teacher`] network with its REINFORCE update, and the student's
//! side inside an IMPALA run: [`AmigoEnv`] wraps each environment, asks the [`SharedTeacher`]
//! for a goal at every reset and whenever the student reaches the current one (the episode goes
//! on), reports each goal's outcome back to it (the teacher learns every `teacher_batch`
//! outcomes), says when a step reached the goal ([`FullState::goal_reached`]), and marks the
//! goal in the student's view; [`Amigo`] is the [`IntrinsicReward`] that pays the student
//! `beta` on those steps and saves the teacher in the run's checkpoints.
//!
//! How the student sees its goal (a decision: AMIGo's students get a fully observed grid with
//! the goal as an input; agir's IMPALA network reads the egocentric 7 x 7 view): the state
//! channel of the goal's cell in the view is set to [`GOAL_IN_VIEW`]; when the goal is out of
//! sight, the view cell nearest to it in the agent's frame (its projection clamped onto the
//! view) gets [`GOAL_COMPASS`], a compass the recurrent student can follow. Object and colour
//! channels are untouched, so the goal's content stays visible.
//!
//! Settings from the AMIGo code (prior-art table B1): student bonus `beta = 1` on reaching the
//! goal; teacher reward `generator_reward_negative + 1[reached and steps >= t*]` (negative term
//! -0.1 by default, -0.3 in the README's commands), clipped to [-1, 1]; `t*` starts at 7 and
//! rises by 1 after 10 consecutive teacher batches whose mean reward is at least -0.5, up to
//! 100; teacher learning rate 2e-3.

use std::path::Path;
use std::sync::{Arc, Mutex, MutexGuard};

use agir_core::seed::splitmix64;
use agir_core::{ActionSpace, Env, ObservationSpace, SpaceError, Step};
use agir_grid::envs::{GridEnv, Rewardless};
use agir_grid::grid::Pos;
use agir_grid::world::GridWorld;
use burn::module::Module;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::PaddingConfig2d;
use burn::optim::ModuleOptimizer;
use burn::tensor::activation::{elu, log_softmax, softmax};
use burn::tensor::{Device, Int, Tensor, TensorData};
use rand::Rng;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use super::nets;
use super::{FullState, IntrinsicError, IntrinsicReward, TransitionBatch};
use crate::impala::sample;
use crate::nn::{cpu, seeded, to_vec, GRID_SCALE};

/// AMIGo's settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AmigoConfig {
    /// The student's bonus for reaching a goal (beta = 1).
    pub student_coef: f32,
    /// The teacher's reward when the goal was not reached in time (-0.1; README: -0.3).
    pub generator_reward_negative: f32,
    /// The initial difficulty threshold t* (7).
    pub threshold_start: u32,
    /// The largest t* (100).
    pub threshold_max: u32,
    /// Mean teacher reward a batch needs to count towards raising t* (-0.5).
    pub threshold_reward: f32,
    /// Consecutive such batches before t* rises by one (10).
    pub threshold_patience: u32,
    /// A goal also counts as reached when its cell's content changes (AMIGo's `--modify`).
    pub modify: bool,
    /// The teacher's learning rate (2e-3).
    pub teacher_lr: f64,
    /// The teacher's entropy bonus.
    pub teacher_entropy: f32,
    /// Goal outcomes per teacher update.
    pub teacher_batch: usize,
}

impl Default for AmigoConfig {
    fn default() -> Self {
        AmigoConfig {
            student_coef: 1.0,
            generator_reward_negative: -0.1,
            threshold_start: 7,
            threshold_max: 100,
            threshold_reward: -0.5,
            threshold_patience: 10,
            modify: false,
            teacher_lr: 2e-3,
            teacher_entropy: 0.05,
            teacher_batch: 32,
        }
    }
}

impl AmigoConfig {
    /// Checks the values, saying which is wrong.
    pub fn validate(&self) -> Result<(), IntrinsicError> {
        if self.threshold_start == 0 || self.threshold_max < self.threshold_start {
            return Err(IntrinsicError::Config(format!(
                "amigo needs 0 < threshold_start <= threshold_max, got {} and {}",
                self.threshold_start, self.threshold_max
            )));
        }
        if self.teacher_batch == 0 {
            return Err(IntrinsicError::Config(
                "amigo teacher_batch must be at least 1 (32)".into(),
            ));
        }
        if !self.teacher_lr.is_finite() || self.teacher_lr <= 0.0 {
            return Err(IntrinsicError::Config(format!(
                "amigo teacher_lr must be > 0 (2e-3), got {}",
                self.teacher_lr
            )));
        }
        Ok(())
    }
}

/// The student's bonus for one step: `coef` when the step reached the current goal.
pub fn student_reward(reached: bool, coef: f32) -> f32 {
    if reached {
        coef
    } else {
        0.0
    }
}

/// The teacher's reward for one proposed goal: `negative + 1[reached and steps >= t*]`,
/// clipped to [-1, 1]. `steps` is how long the student took (or had, if it failed).
pub fn teacher_reward(reached: bool, steps: u32, t_star: u32, negative: f32) -> f32 {
    let bonus = if reached && steps >= t_star { 1.0 } else { 0.0 };
    (negative + bonus).clamp(-1.0, 1.0)
}

/// The goal test: the agent stands on `goal`, or (with `modify`) the goal cell's content
/// changed between `before` and `after`.
pub fn goal_reached(before: &GridWorld, after: &GridWorld, goal: Pos, modify: bool) -> bool {
    if after.agent_pos == goal {
        return true;
    }
    modify && before.grid.get(goal).map(|o| o.encode()) != after.grid.get(goal).map(|o| o.encode())
}

/// AMIGo's difficulty threshold `t*`: the teacher is only paid for goals that take the student
/// at least `t*` steps, and `t*` rises as the teacher keeps earning.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ThresholdSchedule {
    /// The current threshold.
    pub t_star: u32,
    /// Consecutive qualifying batches so far.
    pub streak: u32,
}

impl ThresholdSchedule {
    /// The schedule at the start of training.
    pub fn new(cfg: &AmigoConfig) -> ThresholdSchedule {
        ThresholdSchedule {
            t_star: cfg.threshold_start,
            streak: 0,
        }
    }

    /// Folds in one teacher batch's mean reward; returns the (possibly raised) threshold.
    pub fn update(&mut self, cfg: &AmigoConfig, mean_reward: f32) -> u32 {
        if mean_reward >= cfg.threshold_reward {
            self.streak += 1;
            if self.streak >= cfg.threshold_patience {
                self.t_star = (self.t_star + 1).min(cfg.threshold_max);
                self.streak = 0;
            }
        } else {
            self.streak = 0;
        }
        self.t_star
    }
}

/// The teacher's view of a level: `[4, W, H]` floats, MiniGrid's grid encoding scaled by
/// [`GRID_SCALE`] in channels 0-2 and the agent's cell in channel 3, indexed `[c][x][y]`.
pub fn teacher_input(world: &GridWorld) -> Vec<f32> {
    let (w, h) = (world.grid.width(), world.grid.height());
    let mut enc = vec![0u8; w * h * 3];
    world.grid.encode_into(&mut enc);
    let mut out = vec![0.0f32; 4 * w * h];
    for i in 0..w * h {
        for c in 0..3 {
            out[c * w * h + i] = f32::from(enc[i * 3 + c]) * GRID_SCALE;
        }
    }
    let p = world.agent_pos;
    if p.x >= 0 && p.y >= 0 && (p.x as usize) < w && (p.y as usize) < h {
        out[3 * w * h + p.x as usize * h + p.y as usize] = 1.0;
    }
    out
}

/// The goal generator: convolutions that keep the grid's size, then one logit per cell.
#[derive(Module, Debug)]
pub struct TeacherNet {
    convs: Vec<Conv2d>,
    head: Conv2d,
}

impl TeacherNet {
    fn new(device: &Device) -> TeacherNet {
        let conv = |from: usize, to: usize, k: usize| {
            Conv2dConfig::new([from, to], [k, k])
                .with_padding(PaddingConfig2d::Same)
                .init(device)
        };
        TeacherNet {
            convs: vec![conv(4, 16, 3), conv(16, 16, 3), conv(16, 16, 3)],
            head: conv(16, 1, 1),
        }
    }

    /// `[B, 4, W, H]` to logits `[B, W * H]` (cell `x * H + y`).
    pub fn forward(&self, mut x: Tensor<4>) -> Tensor<2> {
        for c in &self.convs {
            x = elu(c.forward(x), 1.0);
        }
        self.head.forward(x).flatten(1, 3)
    }
}

/// AMIGo's teacher: the generator, its optimiser, a reward baseline and the threshold.
pub struct Teacher {
    cfg: AmigoConfig,
    net: TeacherNet,
    optim: ModuleOptimizer,
    baseline: f32,
    schedule: ThresholdSchedule,
    train: Device,
    infer: Device,
}

impl Teacher {
    /// A teacher initialised from `seed`.
    pub fn new(cfg: AmigoConfig, seed: u64) -> Result<Teacher, IntrinsicError> {
        cfg.validate()?;
        let net = seeded(seed, TeacherNet::new);
        Ok(Teacher {
            schedule: ThresholdSchedule::new(&cfg),
            cfg,
            net,
            optim: nets::optimizer(),
            baseline: 0.0,
            train: cpu(true),
            infer: cpu(false),
        })
    }

    /// The current threshold.
    pub fn threshold(&self) -> ThresholdSchedule {
        self.schedule
    }

    /// The teacher's distribution over the cells of `world` (row `x * H + y`).
    pub fn goal_probabilities(&self, world: &GridWorld) -> Vec<f32> {
        let (w, h) = (world.grid.width(), world.grid.height());
        let x = Tensor::<4>::from_data(
            TensorData::new(teacher_input(world), [1, 4, w, h]),
            &self.infer,
        );
        to_vec(softmax(self.net.valid().forward(x), 1))
    }

    /// Samples a goal cell for `world`.
    pub fn propose(&self, world: &GridWorld, rng: &mut impl Rng) -> Pos {
        let h = world.grid.height();
        let logits: Vec<f32> = self
            .goal_probabilities(world)
            .iter()
            .map(|p| p.max(1e-30).ln())
            .collect();
        let (cell, _) = sample(&logits, rng);
        Pos::new((cell as usize / h) as i32, (cell as usize % h) as i32)
    }

    /// One REINFORCE step on proposals `(world the goal was proposed in, goal, reached,
    /// steps)`, all of one grid size: the teacher's rewards, `-(r - b) log p(g) - c H`, the
    /// baseline `b` a running mean of the rewards, and the threshold schedule advanced by the
    /// batch's mean reward. Returns the mean teacher reward.
    pub fn update(
        &mut self,
        proposals: &[(GridWorld, Pos, bool, u32)],
    ) -> Result<f32, IntrinsicError> {
        let Some((first, ..)) = proposals.first() else {
            return Ok(0.0);
        };
        let (w, h) = (first.grid.width(), first.grid.height());
        if proposals
            .iter()
            .any(|(g, ..)| g.grid.width() != w || g.grid.height() != h)
        {
            return Err(IntrinsicError::Config(
                "a teacher batch must hold levels of one grid size".into(),
            ));
        }
        let n = proposals.len();
        let t_star = self.schedule.t_star;
        let rewards: Vec<f32> = proposals
            .iter()
            .map(|&(_, _, reached, steps)| {
                teacher_reward(reached, steps, t_star, self.cfg.generator_reward_negative)
            })
            .collect();
        let mean = rewards.iter().sum::<f32>() / n as f32;
        let input: Vec<f32> = proposals
            .iter()
            .flat_map(|(g, ..)| teacher_input(g))
            .collect();
        let x = Tensor::<4>::from_data(TensorData::new(input, [n, 4, w, h]), &self.train);
        let goals = Tensor::<2, Int>::from_data(
            TensorData::new(
                proposals
                    .iter()
                    .map(|(_, g, ..)| i64::from(g.x) * h as i64 + i64::from(g.y))
                    .collect(),
                [n, 1],
            ),
            &self.train,
        );
        let log_p = log_softmax(self.net.forward(x), 1);
        let chosen = log_p.clone().gather(1, goals).reshape([n]);
        let adv: Vec<f32> = rewards.iter().map(|r| r - self.baseline).collect();
        let adv = Tensor::<1>::from_data(TensorData::new(adv, [n]), &self.train);
        let entropy = (log_p.clone().exp() * log_p).sum_dim(1).mean().neg();
        let loss = (chosen * adv).mean().neg() - entropy * self.cfg.teacher_entropy;
        let net = self.net.clone();
        self.net = nets::step(&mut self.optim, net, loss, self.cfg.teacher_lr, 40.0);
        self.baseline = 0.9 * self.baseline + 0.1 * mean;
        self.schedule.update(&self.cfg, mean);
        Ok(mean)
    }
}

/// The saved part of a teacher besides its network.
#[derive(Serialize, Deserialize)]
struct TeacherState {
    baseline: f32,
    schedule: ThresholdSchedule,
}

impl Teacher {
    /// Saves the network, optimiser, baseline and threshold into `dir`.
    pub fn save(&self, dir: &Path) -> Result<(), String> {
        nets::save_trained(&self.net, &self.optim, dir, "amigo_teacher")?;
        let st = TeacherState {
            baseline: self.baseline,
            schedule: self.schedule,
        };
        crate::checkpoint::write_json(&dir.join("amigo_teacher.json"), &st)
    }

    /// Restores what [`Teacher::save`] wrote.
    pub fn load(&mut self, dir: &Path) -> Result<(), String> {
        nets::load_trained(&mut self.net, &mut self.optim, dir, "amigo_teacher")?;
        let st: TeacherState = crate::checkpoint::read_json(&dir.join("amigo_teacher.json"))?;
        self.baseline = st.baseline;
        self.schedule = st.schedule;
        Ok(())
    }
}

/// A goal's outcome, as the teacher learns from it: the level when the goal was proposed, the
/// goal, whether it was reached and in how many steps.
pub type Outcome = (GridWorld, Pos, bool, u32);

/// What the environments and the learner share: the teacher and the outcomes waiting for its
/// next update.
struct Shared {
    teacher: Teacher,
    pending: Vec<Outcome>,
    updates: u64,
    last_reward: f32,
}

/// The teacher, shared by the [`AmigoEnv`]s that ask it for goals (on actor threads) and the
/// [`Amigo`] reward that saves it with the learner's checkpoints.
#[derive(Clone)]
pub struct SharedTeacher(Arc<Mutex<Shared>>);

impl SharedTeacher {
    /// A new teacher initialised from `seed`.
    pub fn new(cfg: AmigoConfig, seed: u64) -> Result<SharedTeacher, IntrinsicError> {
        Ok(SharedTeacher(Arc::new(Mutex::new(Shared {
            teacher: Teacher::new(cfg, seed)?,
            pending: Vec::new(),
            updates: 0,
            last_reward: 0.0,
        }))))
    }

    fn lock(&self) -> MutexGuard<'_, Shared> {
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Samples a goal for `world`.
    pub fn propose(&self, world: &GridWorld, rng: &mut impl Rng) -> Pos {
        self.lock().teacher.propose(world, rng)
    }

    /// Reports a goal's outcome; every `teacher_batch` outcomes the teacher takes a step.
    pub fn record(&self, outcome: Outcome) -> Result<(), IntrinsicError> {
        let mut s = self.lock();
        s.pending.push(outcome);
        // One grid size per update: levels of another size wait for the next batch.
        if s.pending.len() >= s.teacher.cfg.teacher_batch {
            let (w, h) = (s.pending[0].0.grid.width(), s.pending[0].0.grid.height());
            let (batch, rest): (Vec<Outcome>, Vec<Outcome>) = std::mem::take(&mut s.pending)
                .into_iter()
                .partition(|o| o.0.grid.width() == w && o.0.grid.height() == h);
            s.pending = rest;
            s.last_reward = s.teacher.update(&batch)?;
            s.updates += 1;
        }
        Ok(())
    }

    /// The current difficulty threshold `t*`.
    pub fn t_star(&self) -> u32 {
        self.lock().teacher.threshold().t_star
    }

    /// Teacher updates so far and the mean reward of the last one.
    pub fn progress(&self) -> (u64, f32) {
        let s = self.lock();
        (s.updates, s.last_reward)
    }

    /// Whether goals count as reached when their cell changes (`modify`).
    fn modify(&self) -> bool {
        self.lock().teacher.cfg.modify
    }
}

/// AMIGo's student bonus as an [`IntrinsicReward`]: 1 (scaled by `student_coef`, the run's
/// `beta`) on the steps that reached the teacher's goal, 0 elsewhere. Its state is the teacher.
pub struct Amigo {
    teacher: SharedTeacher,
}

impl Amigo {
    /// The bonus of the environments that share `teacher`.
    pub fn new(teacher: SharedTeacher) -> Amigo {
        Amigo { teacher }
    }

    /// The teacher.
    pub fn teacher(&self) -> &SharedTeacher {
        &self.teacher
    }
}

impl IntrinsicReward for Amigo {
    fn name(&self) -> &'static str {
        "amigo"
    }

    fn rewards(&mut self, batch: &TransitionBatch<'_>) -> Result<Vec<f32>, IntrinsicError> {
        batch.check()?;
        if batch.goal_reached.is_empty() {
            return Ok(vec![0.0; batch.len()]);
        }
        Ok(batch
            .goal_reached
            .iter()
            .map(|&r| student_reward(r, 1.0))
            .collect())
    }

    fn save(&self, dir: &Path) -> Result<(), String> {
        self.teacher.lock().teacher.save(dir)
    }

    fn load(&mut self, dir: &Path) -> Result<(), String> {
        self.teacher.lock().teacher.load(dir)
    }
}

/// The state-channel value of the goal's cell in the student's view.
pub const GOAL_IN_VIEW: u8 = 8;
/// The state-channel value of the view cell pointing towards an out-of-sight goal.
pub const GOAL_COMPASS: u8 = 9;

/// Marks `goal` in the `V x V x 3` egocentric view `obs` of `world` (see the module docs).
pub fn mark_goal(world: &GridWorld, goal: Pos, obs: &mut [u8]) {
    let v = world.view_size as i32;
    let dir = [(1, 0), (0, 1), (-1, 0), (0, -1)][world.agent_dir as usize & 3];
    let right = (-dir.1, dir.0);
    let (gx, gy) = (goal.x - world.agent_pos.x, goal.y - world.agent_pos.y);
    let ahead = gx * dir.0 + gy * dir.1;
    let side = gx * right.0 + gy * right.1;
    let (i, j) = (v / 2 + side, v - 1 - ahead);
    let inside = (0..v).contains(&i) && (0..v).contains(&j);
    let (i, j) = (i.clamp(0, v - 1), j.clamp(0, v - 1));
    let k = (i * v + j) as usize * 3 + 2;
    if let Some(cell) = obs.get_mut(k) {
        *cell = if inside { GOAL_IN_VIEW } else { GOAL_COMPASS };
    }
}

/// An environment whose grid world the teacher can look at.
pub trait GridAccess {
    /// The current level.
    fn world(&self) -> &GridWorld;
}

impl GridAccess for GridEnv {
    fn world(&self) -> &GridWorld {
        GridEnv::world(self)
    }
}

impl GridAccess for Rewardless {
    fn world(&self) -> &GridWorld {
        Rewardless::world(self)
    }
}

/// A grid environment with AMIGo's teacher goals (see the module docs). Rewards, episode ends
/// and feedback are the wrapped environment's; observations carry the goal mark.
pub struct AmigoEnv<E> {
    env: E,
    teacher: SharedTeacher,
    modify: bool,
    rng: Xoshiro256PlusPlus,
    goal: Pos,
    /// The level when the current goal was proposed.
    proposed_in: Option<GridWorld>,
    /// Steps since the current goal was proposed.
    steps: u32,
    /// The last step reached the goal.
    reached: bool,
}

impl<E: Env<Obs = u8, Action = u32> + GridAccess> AmigoEnv<E> {
    /// `env` asking `teacher` for its goals.
    pub fn new(env: E, teacher: SharedTeacher) -> AmigoEnv<E> {
        AmigoEnv {
            modify: teacher.modify(),
            env,
            teacher,
            rng: Xoshiro256PlusPlus::seed_from_u64(0),
            goal: Pos::new(0, 0),
            proposed_in: None,
            steps: 0,
            reached: false,
        }
    }

    /// The current goal.
    pub fn goal(&self) -> Pos {
        self.goal
    }

    /// The wrapped environment.
    pub fn inner(&self) -> &E {
        &self.env
    }

    fn propose(&mut self) {
        let world = self.env.world().clone();
        self.goal = self.teacher.propose(&world, &mut self.rng);
        self.proposed_in = Some(world);
        self.steps = 0;
    }

    fn report(&mut self, reached: bool) -> Result<(), SpaceError> {
        if let Some(world) = self.proposed_in.take() {
            self.teacher
                .record((world, self.goal, reached, self.steps))
                .map_err(|e| SpaceError::Invalid(format!("AMIGo teacher update failed: {e}")))?;
        }
        Ok(())
    }
}

impl<E: Env<Obs = u8, Action = u32> + GridAccess> Env for AmigoEnv<E> {
    type Obs = u8;
    type Action = u32;

    fn action_space(&self) -> ActionSpace {
        self.env.action_space()
    }

    fn observation_space(&self) -> ObservationSpace {
        self.env.observation_space()
    }

    fn reset(&mut self, seed: u64, obs: &mut [u8]) {
        // The previous goal was not reached within its episode. A failed teacher update here
        // resurfaces as the next step's error.
        let failed = self.report(false).is_err();
        self.env.reset(seed, obs);
        self.rng = Xoshiro256PlusPlus::seed_from_u64(splitmix64(seed ^ 0xA_1160));
        self.reached = false;
        self.propose();
        if failed {
            self.proposed_in = None;
        }
        mark_goal(self.env.world(), self.goal, obs);
    }

    fn check_action(&self, action: &u32) -> Result<(), SpaceError> {
        self.env.check_action(action)
    }

    fn step(&mut self, action: &u32, obs: &mut [u8]) -> Result<Step, SpaceError> {
        let before = self
            .modify
            .then(|| self.env.world().grid.get(self.goal).map(|o| o.encode()));
        let step = self.env.step(action, obs)?;
        self.steps += 1;
        let world = self.env.world();
        self.reached = world.agent_pos == self.goal
            || before.is_some_and(|b| b != world.grid.get(self.goal).map(|o| o.encode()));
        if self.reached {
            self.report(true)?;
            self.propose();
        }
        mark_goal(self.env.world(), self.goal, obs);
        Ok(step)
    }

    fn action_mask(&self, mask: &mut [bool]) -> bool {
        self.env.action_mask(mask)
    }
}

impl<E: FullState> FullState for AmigoEnv<E> {
    fn state_key(&self) -> u64 {
        self.env.state_key()
    }

    fn task_solved(&self) -> bool {
        self.env.task_solved()
    }

    fn agent_cell(&self) -> Option<(u32, u32)> {
        self.env.agent_cell()
    }

    fn grid_size(&self) -> Option<(u32, u32)> {
        self.env.grid_size()
    }

    fn goal_reached(&self) -> bool {
        self.reached
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn rewards_of_both_sides_by_hand() {
        assert_eq!(student_reward(true, 1.0), 1.0);
        assert_eq!(student_reward(false, 1.0), 0.0);
        // Reached in 9 >= t* = 7 steps: -0.1 + 1 = 0.9.
        assert!((teacher_reward(true, 9, 7, -0.1) - 0.9).abs() < 1e-6);
        // Reached too fast, or not at all: the negative term alone.
        assert!((teacher_reward(true, 3, 7, -0.1) + 0.1).abs() < 1e-6);
        assert!((teacher_reward(false, 50, 7, -0.3) + 0.3).abs() < 1e-6);
        // Clipped to [-1, 1].
        assert_eq!(teacher_reward(false, 0, 7, -2.0), -1.0);
    }

    #[test]
    fn the_threshold_rises_after_a_streak_and_a_bad_batch_resets_it() {
        let cfg = AmigoConfig {
            threshold_patience: 3,
            threshold_max: 8,
            ..AmigoConfig::default()
        };
        let mut s = ThresholdSchedule::new(&cfg);
        assert_eq!(s.t_star, 7);
        s.update(&cfg, 0.0);
        s.update(&cfg, 0.0);
        s.update(&cfg, -0.9); // breaks the streak
        assert_eq!((s.t_star, s.streak), (7, 0));
        for _ in 0..3 {
            s.update(&cfg, -0.5);
        }
        assert_eq!(s.t_star, 8);
        for _ in 0..6 {
            s.update(&cfg, 1.0);
        }
        assert_eq!(s.t_star, 8, "capped at threshold_max");
    }

    #[test]
    fn goal_test_on_position_and_on_modification() {
        let mut env = agir_grid::envs::make("MiniGrid-Empty-5x5-v0").unwrap();
        let mut obs = vec![0; 147];
        agir_core::Env::reset(&mut env, 1, &mut obs);
        let before = env.world().clone();
        let here = before.agent_pos;
        assert!(goal_reached(&before, &before, here, false));
        // A floor cell next to the agent (Empty-5x5 starts at (1, 1)), walled up.
        let elsewhere = Pos::new(2, 2);
        assert!(!goal_reached(&before, &before, elsewhere, true));
        let mut after = before.clone();
        after.grid.set(elsewhere, agir_grid::object::Object::WALL);
        assert!(!goal_reached(&before, &after, elsewhere, false));
        assert!(goal_reached(&before, &after, elsewhere, true));
    }

    #[test]
    fn the_goal_is_marked_in_view_or_as_a_compass_at_the_view_edge() {
        let mut env = agir_grid::envs::make("MiniGrid-Empty-5x5-v0").unwrap();
        let mut obs = vec![0; 147];
        agir_core::Env::reset(&mut env, 0, &mut obs);
        let world = env.world().clone();
        // Empty-5x5: the agent starts at (1, 1) facing right; the view's agent cell is (3, 6).
        assert_eq!((world.agent_pos, world.agent_dir), (Pos::new(1, 1), 0));
        let state = |o: &[u8], i: usize, j: usize| o[(i * 7 + j) * 3 + 2];
        // Two cells ahead: view (3, 4).
        let mut o = obs.clone();
        mark_goal(&world, Pos::new(3, 1), &mut o);
        assert_eq!(state(&o, 3, 4), GOAL_IN_VIEW);
        assert_eq!(
            o.chunks(3).filter(|c| c[2] == GOAL_IN_VIEW).count(),
            1,
            "one marked cell"
        );
        // Two cells down = two to the agent's right: view (5, 6).
        let mut o = obs.clone();
        mark_goal(&world, Pos::new(1, 3), &mut o);
        assert_eq!(state(&o, 5, 6), GOAL_IN_VIEW);
        // Far ahead, out of the view: the compass on the view's far edge, straight ahead.
        let mut o = obs.clone();
        mark_goal(&world, Pos::new(20, 1), &mut o);
        assert_eq!(state(&o, 3, 0), GOAL_COMPASS);
        // Behind and to the left: clamped to the agent's row, leftmost column.
        let mut o = obs.clone();
        mark_goal(&world, Pos::new(-9, -9), &mut o);
        assert_eq!(state(&o, 0, 6), GOAL_COMPASS);
    }

    #[test]
    fn the_wrapped_environment_pays_reached_goals_and_feeds_the_teacher() {
        let cfg = AmigoConfig {
            teacher_batch: 4,
            ..AmigoConfig::default()
        };
        let teacher = SharedTeacher::new(cfg, 3).unwrap();
        let env = agir_grid::envs::make("MiniGrid-Empty-5x5-v0").unwrap();
        let mut env = AmigoEnv::new(env, teacher.clone());
        let mut obs = vec![0; 147];
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
        let (mut reached, mut episode) = (0, 0);
        env.reset(0, &mut obs);
        for _ in 0..4000 {
            let goal = env.goal();
            let a = rng.random_range(0..3u32);
            let st = env.step(&a, &mut obs).unwrap();
            let on_goal = env.inner().world().agent_pos == goal;
            assert_eq!(env.goal_reached(), on_goal);
            if on_goal {
                reached += 1;
            }
            // The mark is in the observation the student gets.
            assert!(obs
                .chunks(3)
                .any(|c| c[2] == GOAL_IN_VIEW || c[2] == GOAL_COMPASS));
            if st.done() {
                episode += 1;
                env.reset(episode, &mut obs);
            }
        }
        assert!(reached > 10, "{reached} goals reached");
        let (updates, _) = teacher.progress();
        assert!(updates >= 2, "{updates} teacher updates");
        // The bonus pays exactly the reached steps.
        let batch = super::super::tests::Owned::new(&[0, 1], &[true, true], &[1, 2], &[1, 1]);
        let flags = [false, true];
        let mut b = batch.batch();
        b.goal_reached = &flags;
        let mut amigo = Amigo::new(teacher);
        assert_eq!(amigo.rewards(&b).unwrap(), vec![0.0, 1.0]);
    }

    #[test]
    fn the_teacher_learns_to_propose_a_rewarded_cell() {
        let cfg = AmigoConfig {
            threshold_start: 1,
            teacher_entropy: 0.0,
            teacher_lr: 1e-2,
            ..AmigoConfig::default()
        };
        let mut teacher = Teacher::new(cfg, 4).unwrap();
        let mut env = agir_grid::envs::make("MiniGrid-Empty-5x5-v0").unwrap();
        let mut obs = vec![0; 147];
        agir_core::Env::reset(&mut env, 0, &mut obs);
        let world = env.world().clone();
        let target = Pos::new(3, 3);
        let cell = |p: Pos| p.x as usize * 5 + p.y as usize;
        let before = teacher.goal_probabilities(&world)[cell(target)];
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
        for _ in 0..60 {
            // Only goals on the target cell are "reached, slowly enough".
            let batch: Vec<_> = (0..16)
                .map(|_| {
                    let g = teacher.propose(&world, &mut rng);
                    (world.clone(), g, g == target, 10)
                })
                .collect();
            teacher.update(&batch).unwrap();
        }
        let after = teacher.goal_probabilities(&world)[cell(target)];
        assert!(after > 2.0 * before, "p(target) {before} -> {after}");
    }
}
