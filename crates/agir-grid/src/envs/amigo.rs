//! The student's side of AMIGo (Campero et al. 2021, sec. 3): [`AmigoEnv`] wraps a grid
//! environment, asks a [`GoalTeacher`] for a goal cell at every reset and whenever the agent
//! reaches the current one (the episode goes on), reports each goal's outcome back to it, says
//! when a step reached the goal ([`FullState::goal_reached`]) and marks the goal in the agent's
//! view. The teacher itself (a network and its REINFORCE update) belongs to the learning code.
//!
//! How the student sees its goal (a decision: AMIGo's students get a fully observed grid with
//! the goal as an input; agir's IMPALA network reads the egocentric 7 x 7 view): the state
//! channel of the goal's cell in the view is set to [`GOAL_IN_VIEW`]; when the goal is out of
//! sight, the view cell nearest to it in the agent's frame (its projection clamped onto the
//! view) gets [`GOAL_COMPASS`], a compass the recurrent student can follow. Object and colour
//! channels are untouched, so the goal's content stays visible.

use std::sync::Arc;

use agir_core::seed::splitmix64;
use agir_core::{
    ActionSpace, Env, FullState, GoalOutcome, GoalTeacher, LevelView, ObservationSpace, SpaceError,
    Step,
};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::grid::Pos;
use crate::inspect::{level_view, GridAccess};
use crate::world::GridWorld;

/// The state-channel value of the goal's cell in the student's view.
pub const GOAL_IN_VIEW: u8 = 8;
/// The state-channel value of the view cell pointing towards an out-of-sight goal.
pub const GOAL_COMPASS: u8 = 9;

/// The goal test: the agent stands on `goal`, or (with `modify`) the goal cell's content
/// changed between `before` and `after`.
pub fn goal_reached(before: &GridWorld, after: &GridWorld, goal: Pos, modify: bool) -> bool {
    if after.agent_pos == goal {
        return true;
    }
    modify && before.grid.get(goal).map(|o| o.encode()) != after.grid.get(goal).map(|o| o.encode())
}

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

/// A grid environment with a teacher's goals (see the module docs). Rewards, episode ends and
/// feedback are the wrapped environment's; observations carry the goal mark.
pub struct AmigoEnv<E> {
    env: E,
    teacher: Arc<dyn GoalTeacher>,
    modify: bool,
    rng: Xoshiro256PlusPlus,
    goal: Pos,
    /// The level when the current goal was proposed.
    proposed_in: Option<LevelView>,
    /// Steps since the current goal was proposed.
    steps: u32,
    /// The last step reached the goal.
    reached: bool,
}

impl<E: Env<Obs = u8, Action = u32> + GridAccess> AmigoEnv<E> {
    /// `env` asking `teacher` for its goals.
    pub fn new(env: E, teacher: Arc<dyn GoalTeacher>) -> AmigoEnv<E> {
        AmigoEnv {
            modify: teacher.counts_modification(),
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
        let level = level_view(self.env.world());
        let (x, y) = self.teacher.propose(&level, &mut self.rng);
        self.goal = Pos::new(x, y);
        self.proposed_in = Some(level);
        self.steps = 0;
    }

    fn report(&mut self, reached: bool) -> Result<(), SpaceError> {
        if let Some(level) = self.proposed_in.take() {
            self.teacher
                .record(GoalOutcome {
                    level,
                    goal: (self.goal.x, self.goal.y),
                    reached,
                    steps: self.steps,
                })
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

impl<E: GridAccess> GridAccess for AmigoEnv<E> {
    fn world(&self) -> &GridWorld {
        self.env.world()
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
    use std::sync::Mutex;

    use agir_core::inspect::TeacherError;
    use rand::{Rng, RngCore};

    use super::*;

    #[test]
    fn goal_test_on_position_and_on_modification() {
        let mut env = crate::envs::make("MiniGrid-Empty-5x5-v0").unwrap();
        let mut obs = vec![0; 147];
        env.reset(1, &mut obs);
        let before = env.world().clone();
        let here = before.agent_pos;
        assert!(goal_reached(&before, &before, here, false));
        // A floor cell next to the agent (Empty-5x5 starts at (1, 1)), walled up.
        let elsewhere = Pos::new(2, 2);
        assert!(!goal_reached(&before, &before, elsewhere, true));
        let mut after = before.clone();
        after.grid.set(elsewhere, crate::object::Object::WALL);
        assert!(!goal_reached(&before, &after, elsewhere, false));
        assert!(goal_reached(&before, &after, elsewhere, true));
    }

    #[test]
    fn the_goal_is_marked_in_view_or_as_a_compass_at_the_view_edge() {
        let mut env = crate::envs::make("MiniGrid-Empty-5x5-v0").unwrap();
        let mut obs = vec![0; 147];
        env.reset(0, &mut obs);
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

    /// A teacher proposing uniformly random cells and keeping every outcome.
    #[derive(Default)]
    struct Recorder(Mutex<Vec<GoalOutcome>>);

    impl GoalTeacher for Recorder {
        fn propose(&self, level: &LevelView, rng: &mut dyn RngCore) -> (i32, i32) {
            let x = rng.random_range(1..level.width as i32 - 1);
            let y = rng.random_range(1..level.height as i32 - 1);
            (x, y)
        }

        fn record(&self, outcome: GoalOutcome) -> Result<(), TeacherError> {
            self.0.lock().unwrap().push(outcome);
            Ok(())
        }
    }

    #[test]
    fn the_wrapped_environment_says_when_goals_are_reached_and_reports_them() {
        let teacher = Arc::new(Recorder::default());
        let env = crate::envs::make("MiniGrid-Empty-5x5-v0").unwrap();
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
            reached += usize::from(on_goal);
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
        let outcomes = teacher.0.lock().unwrap();
        // Every reached goal is reported as reached; failed ones at the episode's end.
        assert_eq!(outcomes.iter().filter(|o| o.reached).count(), reached);
        assert!(outcomes.iter().any(|o| !o.reached));
        assert!(outcomes.iter().all(|o| o.level.width == 5));
        assert!(outcomes.iter().filter(|o| o.reached).all(|o| o.steps >= 1));
    }
}
