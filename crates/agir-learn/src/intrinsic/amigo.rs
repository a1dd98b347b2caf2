//! AMIGo's teacher (Campero et al. 2021, "Learning with AMIGo: Adversarially Motivated Intrinsic
//! Goals", sec. 3): a goal generator that looks at the full grid and proposes a cell for the
//! student to reach, rewarded when the student reaches it, but not too fast.
//!
//! What is here: the rewards of both sides and the teacher's threshold schedule as pure
//! functions ([`student_reward`], [`teacher_reward`], [`ThresholdSchedule`]), the [`Teacher`]
//! network with its REINFORCE update, and the learner's side of an IMPALA run: the
//! [`SharedTeacher`] is the [`GoalTeacher`] every goal-setting environment asks for goals (the
//! grid's `agir_grid::envs::AmigoEnv`: a goal at every reset and whenever the student reaches
//! the current one, each outcome reported back; the teacher learns every `teacher_batch`
//! outcomes), and [`Amigo`] is the [`IntrinsicReward`] that pays the student `beta` on the
//! steps that reached the goal ([`agir_core::FullState::goal_reached`]) and saves the teacher
//! in the run's checkpoints.
//!
//! Settings from the AMIGo code (prior-art table B1): student bonus `beta = 1` on reaching the
//! goal; teacher reward `generator_reward_negative + 1[reached and steps >= t*]` (negative term
//! -0.1 by default, -0.3 in the README's commands), clipped to [-1, 1]; `t*` starts at 7 and
//! rises by 1 after 10 consecutive teacher batches whose mean reward is at least -0.5, up to
//! 100; teacher learning rate 2e-3.

use std::path::Path;
use std::sync::{Arc, Mutex, MutexGuard};

use agir_core::inspect::TeacherError;
use agir_core::{GoalOutcome, GoalTeacher, LevelView};
use burn::module::Module;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::PaddingConfig2d;
use burn::optim::ModuleOptimizer;
use burn::tensor::activation::{elu, log_softmax, softmax};
use burn::tensor::{Device, Int, Tensor, TensorData};
use rand::RngCore;
use serde::{Deserialize, Serialize};

use super::nets;
use super::{IntrinsicError, IntrinsicReward, TransitionBatch};
use crate::checkpoint::{Checkpoint, CheckpointError};
use crate::nn::{cpu, seeded, to_vec, GRID_SCALE};
use crate::rollout::sample;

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
pub fn teacher_input(level: &LevelView) -> Vec<f32> {
    let (w, h) = (level.width, level.height);
    let mut out = vec![0.0f32; 4 * w * h];
    for i in 0..w * h {
        for c in 0..3 {
            out[c * w * h + i] = f32::from(level.cells[i * 3 + c]) * GRID_SCALE;
        }
    }
    let (x, y) = level.agent;
    if x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h {
        out[3 * w * h + x as usize * h + y as usize] = 1.0;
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
        let net = seeded(seed, |d| crate::nn::materialised(TeacherNet::new(d)));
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

    /// The teacher's distribution over the cells of `level` (row `x * H + y`).
    pub fn goal_probabilities(&self, level: &LevelView) -> Vec<f32> {
        let (w, h) = (level.width, level.height);
        let x = Tensor::<4>::from_data(
            TensorData::new(teacher_input(level), [1, 4, w, h]),
            &self.infer,
        );
        to_vec(softmax(self.net.valid().forward(x), 1))
    }

    /// Samples a goal cell `(x, y)` for `level`.
    pub fn propose(&self, level: &LevelView, mut rng: &mut dyn RngCore) -> (i32, i32) {
        let h = level.height;
        let logits: Vec<f32> = self
            .goal_probabilities(level)
            .iter()
            .map(|p| p.max(1e-30).ln())
            .collect();
        let (cell, _) = sample(&logits, &mut rng);
        ((cell as usize / h) as i32, (cell as usize % h) as i32)
    }

    /// One REINFORCE step on goal outcomes, all of one grid size: the teacher's rewards, `-(r - b) log p(g) - c H`, the
    /// baseline `b` a running mean of the rewards, and the threshold schedule advanced by the
    /// batch's mean reward. Returns the mean teacher reward.
    pub fn update(&mut self, proposals: &[GoalOutcome]) -> Result<f32, IntrinsicError> {
        let Some(first) = proposals.first() else {
            return Ok(0.0);
        };
        let (w, h) = (first.level.width, first.level.height);
        if proposals
            .iter()
            .any(|o| o.level.width != w || o.level.height != h)
        {
            return Err(IntrinsicError::Config(
                "a teacher batch must hold levels of one grid size".into(),
            ));
        }
        let n = proposals.len();
        let t_star = self.schedule.t_star;
        let rewards: Vec<f32> = proposals
            .iter()
            .map(|o| {
                teacher_reward(
                    o.reached,
                    o.steps,
                    t_star,
                    self.cfg.generator_reward_negative,
                )
            })
            .collect();
        let mean = rewards.iter().sum::<f32>() / n as f32;
        let input: Vec<f32> = proposals
            .iter()
            .flat_map(|o| teacher_input(&o.level))
            .collect();
        let x = Tensor::<4>::from_data(TensorData::new(input, [n, 4, w, h]), &self.train);
        let goals = Tensor::<2, Int>::from_data(
            TensorData::new(
                proposals
                    .iter()
                    .map(|o| i64::from(o.goal.0) * h as i64 + i64::from(o.goal.1))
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

/// The teacher's network, optimiser, baseline and threshold.
impl Checkpoint for Teacher {
    fn save_checkpoint(&self, dir: &Path) -> Result<(), CheckpointError> {
        nets::save_trained(&self.net, &self.optim, dir, "amigo_teacher")?;
        let st = TeacherState {
            baseline: self.baseline,
            schedule: self.schedule,
        };
        crate::checkpoint::write_json(&dir.join("amigo_teacher.json"), &st)
    }

    fn load_checkpoint(&mut self, dir: &Path) -> Result<(), CheckpointError> {
        nets::load_trained(&mut self.net, &mut self.optim, dir, "amigo_teacher")?;
        let st: TeacherState = crate::checkpoint::read_json(&dir.join("amigo_teacher.json"))?;
        self.baseline = st.baseline;
        self.schedule = st.schedule;
        Ok(())
    }
}

/// What the environments and the learner share: the teacher and the outcomes waiting for its
/// next update.
struct Shared {
    teacher: Teacher,
    pending: Vec<GoalOutcome>,
    updates: u64,
    last_reward: f32,
}

/// The teacher, shared by the environments that ask it for goals (on actor threads, through
/// [`GoalTeacher`]) and the [`Amigo`] reward that saves it with the learner's checkpoints.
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

    /// Samples a goal for `level`.
    pub fn propose(&self, level: &LevelView, rng: &mut dyn RngCore) -> (i32, i32) {
        self.lock().teacher.propose(level, rng)
    }

    /// Reports a goal's outcome; every `teacher_batch` outcomes the teacher takes a step.
    pub fn record(&self, outcome: GoalOutcome) -> Result<(), IntrinsicError> {
        let mut s = self.lock();
        s.pending.push(outcome);
        // One grid size per update: levels of another size wait for the next batch.
        if s.pending.len() >= s.teacher.cfg.teacher_batch {
            let (w, h) = (s.pending[0].level.width, s.pending[0].level.height);
            let (batch, rest): (Vec<GoalOutcome>, Vec<GoalOutcome>) =
                std::mem::take(&mut s.pending)
                    .into_iter()
                    .partition(|o| o.level.width == w && o.level.height == h);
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
    pub fn modify(&self) -> bool {
        self.lock().teacher.cfg.modify
    }
}

impl GoalTeacher for SharedTeacher {
    fn propose(&self, level: &LevelView, rng: &mut dyn RngCore) -> (i32, i32) {
        SharedTeacher::propose(self, level, rng)
    }

    fn record(&self, outcome: GoalOutcome) -> Result<(), TeacherError> {
        SharedTeacher::record(self, outcome).map_err(Into::into)
    }

    fn counts_modification(&self) -> bool {
        self.modify()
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
}

impl Checkpoint for Amigo {
    fn save_checkpoint(&self, dir: &Path) -> Result<(), CheckpointError> {
        self.teacher.lock().teacher.save_checkpoint(dir)
    }

    fn load_checkpoint(&mut self, dir: &Path) -> Result<(), CheckpointError> {
        self.teacher.lock().teacher.load_checkpoint(dir)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use agir_core::{Env, FullState};
    use agir_grid::envs::amigo::{GOAL_COMPASS, GOAL_IN_VIEW};
    use agir_grid::envs::AmigoEnv;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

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
    fn the_wrapped_environment_pays_reached_goals_and_feeds_the_teacher() {
        let cfg = AmigoConfig {
            teacher_batch: 4,
            ..AmigoConfig::default()
        };
        let teacher = SharedTeacher::new(cfg, 3).unwrap();
        let env = agir_grid::envs::make("MiniGrid-Empty-5x5-v0").unwrap();
        let mut env = AmigoEnv::new(env, std::sync::Arc::new(teacher.clone()));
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
        let world = agir_grid::inspect::level_view(env.world());
        let target = (3, 3);
        let cell = |p: (i32, i32)| p.0 as usize * 5 + p.1 as usize;
        let before = teacher.goal_probabilities(&world)[cell(target)];
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
        for _ in 0..60 {
            // Only goals on the target cell are "reached, slowly enough".
            let batch: Vec<_> = (0..16)
                .map(|_| {
                    let goal = teacher.propose(&world, &mut rng);
                    GoalOutcome {
                        level: world.clone(),
                        goal,
                        reached: goal == target,
                        steps: 10,
                    }
                })
                .collect();
            teacher.update(&batch).unwrap();
        }
        let after = teacher.goal_probabilities(&world)[cell(target)];
        assert!(after > 2.0 * before, "p(target) {before} -> {after}");
    }
}
