//! The contract's wrappers and vector environment, on a small line world.

use agir_core::env::{check_discrete, EnvExt};
use agir_core::vector::VecError;
use agir_core::wrappers::{ActionDuplication, FrameStack, TimeLimit};
use agir_core::{ActionSpace, DType, Env, Feedback, ObservationSpace, SpaceError, Step, VecEnv};

/// A walk on cells 0..len: action 0 goes left, 1 right; reaching the last cell ends the episode
/// with reward 1. The observation is [position, steps taken]. The start cell comes from the seed.
#[derive(Clone)]
struct Line {
    len: u8,
    pos: u8,
    steps: u8,
}

impl Line {
    fn new(len: u8) -> Line {
        Line {
            len,
            pos: 0,
            steps: 0,
        }
    }
}

impl Env for Line {
    type Obs = u8;
    type Action = u32;

    fn action_space(&self) -> ActionSpace {
        ActionSpace::Discrete { n: 2 }
    }

    fn observation_space(&self) -> ObservationSpace {
        ObservationSpace::new(vec![2], DType::U8)
    }

    fn reset(&mut self, seed: u64, obs: &mut [u8]) {
        self.pos = (seed % u64::from(self.len - 1)) as u8;
        self.steps = 0;
        obs.copy_from_slice(&[self.pos, self.steps]);
    }

    fn check_action(&self, a: &u32) -> Result<(), SpaceError> {
        check_discrete(*a, 2)
    }

    fn step(&mut self, a: &u32, obs: &mut [u8]) -> Result<Step, SpaceError> {
        self.check_action(a)?;
        let before = self.pos;
        self.pos = match a {
            0 => self.pos.saturating_sub(1),
            _ => (self.pos + 1).min(self.len - 1),
        };
        self.steps += 1;
        obs.copy_from_slice(&[self.pos, self.steps]);
        let terminated = self.pos == self.len - 1;
        Ok(Step {
            reward: if terminated { 1.0 } else { 0.0 },
            terminated,
            truncated: false,
            feedback: Feedback::accepted(self.pos != before),
        })
    }
}

#[test]
fn time_limit_truncates_after_max_steps() {
    let mut env = TimeLimit::new(Line::new(100), 3).unwrap();
    env.reset_owned(0);
    let flags: Vec<bool> = (0..3)
        .map(|_| env.step_owned(&0).unwrap().1.truncated)
        .collect();
    assert_eq!(flags, [false, false, true]);
    env.reset_owned(0);
    assert_eq!(env.elapsed(), 0);
    assert!(TimeLimit::new(Line::new(5), 0).is_err());
}

#[test]
fn frame_stack_keeps_the_last_k_frames_oldest_first() {
    let mut env = FrameStack::new(Line::new(10), 3).unwrap();
    assert_eq!(env.observation_space().shape, vec![3, 2]);
    assert_eq!(
        env.reset_owned(2),
        vec![2, 0, 2, 0, 2, 0],
        "reset fills every slot"
    );
    let (obs, _) = env.step_owned(&1).unwrap();
    assert_eq!(obs, vec![2, 0, 2, 0, 3, 1]);
    let (obs, _) = env.step_owned(&1).unwrap();
    assert_eq!(obs, vec![2, 0, 3, 1, 4, 2]);
    let (obs, _) = env.step_owned(&0).unwrap();
    assert_eq!(obs, vec![3, 1, 4, 2, 3, 3]);
    assert!(env.step_owned(&5).is_err());
}

#[test]
fn duplicated_actions_reject_wrong_copies_without_touching_the_state() {
    // Copy 0 valid on even cells, copy 1 on odd cells; 2 base actions x 3 copies.
    let mut env = ActionDuplication::new(Line::new(10), vec![0, 1], 3, |e: &Line| {
        u32::from(e.pos % 2)
    })
    .unwrap();
    assert_eq!(env.action_space(), ActionSpace::Discrete { n: 6 });
    let start = env.reset_owned(4);
    let mut mask = [false; 6];
    assert!(env.action_mask(&mut mask));
    assert_eq!(mask, [true, true, false, false, false, false]);
    // Copy 1 of "right" (action 3) is wrong on an even cell.
    let (obs, st) = env.step_owned(&3).unwrap();
    assert_eq!(st.feedback, Feedback::REJECTED);
    assert_eq!(st.reward, 0.0);
    assert_eq!(
        obs, start,
        "a rejected action returns the previous observation"
    );
    assert_eq!(
        env.inner().steps,
        0,
        "the inner environment was not stepped"
    );
    // Copy 0 of "right" is the valid one.
    let (obs, st) = env.step_owned(&1).unwrap();
    assert!(!st.feedback.rejected && st.feedback.effective);
    assert_eq!(obs, vec![5, 1]);
    assert_eq!(env.valid_copy(), 1);
    assert_eq!(
        env.step_owned(&6).unwrap_err(),
        SpaceError::OutOfRange { index: 6, n: 6 }
    );
}

fn run_vec(threads: usize, seed: u64) -> Vec<(Vec<u8>, Vec<f64>, Vec<bool>)> {
    let envs: Vec<Line> = (0..5).map(|_| Line::new(6)).collect();
    let mut v = VecEnv::new(envs).unwrap().with_threads(threads).unwrap();
    v.reset(seed);
    let mut out = vec![];
    for t in 0..40u32 {
        let actions: Vec<u32> = (0..5).map(|i| u32::from((i + t) % 3 != 0)).collect();
        v.step(&actions).unwrap();
        out.push((
            v.observations().to_vec(),
            v.rewards().to_vec(),
            v.terminated().to_vec(),
        ));
    }
    out
}

#[test]
fn vector_auto_resets_and_records_the_finished_episode() {
    let envs: Vec<Line> = (0..2).map(|_| Line::new(3)).collect();
    let mut v = VecEnv::new(envs).unwrap();
    v.reset(0);
    assert_eq!(v.observations().len(), 4);
    assert_eq!(
        v.observations()[0],
        0,
        "copy 0 episode 0 is seeded with the run seed"
    );
    let mut finished = 0;
    for _ in 0..10 {
        v.step(&[1, 1]).unwrap();
        for i in 0..2 {
            if v.terminated()[i] {
                finished += 1;
                assert_eq!(
                    v.final_observations()[i * 2],
                    2,
                    "final obs is the goal cell"
                );
                assert_eq!(v.episode_returns()[i], 1.0);
                assert!(v.episode_lengths()[i] >= 1);
                assert_eq!(v.observations()[i * 2 + 1], 0, "the copy was reset at once");
            }
        }
    }
    assert!(finished >= 4, "episodes finished: {finished}");
}

#[test]
fn vector_runs_are_reproducible_and_thread_independent() {
    assert_eq!(run_vec(1, 7), run_vec(1, 7));
    assert_eq!(
        run_vec(1, 7),
        run_vec(2, 7),
        "threads must not change the trajectory"
    );
    assert_ne!(run_vec(1, 7), run_vec(1, 8));
}

#[test]
fn vector_refuses_bad_actions_before_stepping_anything() {
    let envs: Vec<Line> = (0..3).map(|_| Line::new(6)).collect();
    let mut v = VecEnv::new(envs).unwrap();
    v.reset(0);
    let before = v.observations().to_vec();
    assert_eq!(
        v.step(&[1, 1]).unwrap_err(),
        VecError::WrongActionCount {
            expected: 3,
            got: 2
        }
    );
    let err = v.step(&[1, 9, 1]).unwrap_err();
    assert!(matches!(err, VecError::BadAction { index: 1, .. }), "{err}");
    assert_eq!(v.observations(), &before[..], "no copy was stepped");
    assert!(VecEnv::<Line>::new(vec![]).is_err());
}

#[test]
fn next_step_autoreset_returns_the_last_observation_then_resets_on_the_following_step() {
    use agir_core::AutoReset;
    // Seed 0: copy 0 starts at cell 0 of a 3-cell line and reaches the goal in 2 steps.
    let mut v = VecEnv::new(vec![Line::new(3)])
        .unwrap()
        .with_autoreset(AutoReset::NextStep);
    let mut same = VecEnv::new(vec![Line::new(3)]).unwrap();
    v.reset(0);
    same.reset(0);
    v.step(&[1]).unwrap();
    v.step(&[1]).unwrap();
    same.step(&[1]).unwrap();
    same.step(&[1]).unwrap();
    assert!(v.terminated()[0] && same.terminated()[0]);
    assert_eq!(
        v.observations(),
        &[2, 2],
        "the ending step shows the goal cell"
    );
    assert_eq!(v.episode_returns()[0], 1.0);
    assert_eq!(same.final_observations(), v.observations());
    // The next step ignores the action (0 would move left) and starts episode 1.
    v.step(&[0]).unwrap();
    assert_eq!(
        v.observations(),
        same.observations(),
        "the same episode seed"
    );
    assert_eq!(v.observations()[1], 0, "a fresh episode");
    assert_eq!(
        (v.rewards()[0], v.terminated()[0], v.truncated()[0]),
        (0.0, false, false)
    );
    // Taking the batch out leaves the stepping intact.
    let taken = v.take_observations();
    assert_eq!(taken, same.observations());
    v.step(&[1]).unwrap();
    assert_eq!(v.observations()[1], 1);
}

#[test]
fn inspection_sees_the_state_that_ended_the_episode_and_numbered_copies_take_their_seeds() {
    use agir_core::seed::episode_seed;
    // Copies 0..3 of a vector numbered from 10, episodes from 4: copy i starts as environment
    // 10 + i's episode 4 would, stand-alone.
    let mut v = VecEnv::new((0..3).map(|_| Line::new(6)).collect())
        .unwrap()
        .with_threads(2)
        .unwrap();
    v.reset_numbered(9, 10, 4);
    for i in 0..3u64 {
        let mut alone = Line::new(6);
        let mut obs = [0u8; 2];
        alone.reset(episode_seed(9, 10 + i, 4), &mut obs);
        assert_eq!(&v.observations()[i as usize * 2..][..2], &obs);
    }
    assert_eq!(v.episodes(), &[4, 4, 4]);
    // Walk right until every copy has finished an episode: the inspection of the finishing
    // step sees the goal cell, though the copy has already been reset when the step returns.
    let mut seen = vec![0u8; 3];
    let mut ended = [0u64; 3];
    for _ in 0..6 {
        v.step_inspect(&[1, 1, 1], &mut seen, |e| e.pos).unwrap();
        for i in 0..3 {
            if v.terminated()[i] {
                ended[i] += 1;
                assert_eq!(seen[i], 5, "inspected before the reset");
                assert_eq!(v.envs()[i].steps, 0, "reset when the step returns");
            }
            assert_eq!(v.episodes()[i], 4 + ended[i]);
        }
    }
    assert!(ended.iter().all(|&n| n > 0), "{ended:?}");
    // A copy put back into its episode after its actions is where it was.
    let mut w = VecEnv::new((0..3).map(|_| Line::new(6)).collect()).unwrap();
    w.reset_numbered(9, 10, 4);
    let played = [1, 0, 1];
    for &a in &played {
        w.step(&[a, a, a]).unwrap();
    }
    let mut back = VecEnv::new((0..3).map(|_| Line::new(6)).collect()).unwrap();
    back.reset_numbered(9, 10, 0);
    for i in 0..3 {
        back.restore_copy(i, 4, &played).unwrap();
    }
    assert_eq!(back.observations(), w.observations());
    assert_eq!(back.episodes(), w.episodes());
    w.step(&[1, 1, 1]).unwrap();
    back.step(&[1, 1, 1]).unwrap();
    assert_eq!(back.observations(), w.observations());
    assert_eq!(back.rewards(), w.rewards());
    // Replays that end the episode early, and copies that do not exist, are refused.
    assert!(back.restore_copy(0, 4, &[1; 8]).is_err());
    assert!(back.restore_copy(3, 4, &[]).is_err());
    // One inspection slot per copy.
    assert!(back
        .step_inspect(&[1, 1, 1], &mut [0u8; 2], |e| e.pos)
        .is_err());
}
