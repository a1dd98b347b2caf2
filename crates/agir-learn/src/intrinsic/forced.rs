//! The forced-path scenario of thesis Fig. 3.10: the bonus a (trained) intrinsic reward pays at
//! each step of a scripted trajectory (the script of a grid level is
//! `agir_grid::script::scripted_path`; any action sequence works here).

use agir_core::{Env, FullState};

use crate::nn::GridView;

use super::{EpisodicCounts, IntrinsicError, IntrinsicReward, TransitionBatch};

/// The unscaled bonus `method` pays at each step of a forced path, fed one transition at a
/// time as a run would (episodic counts of this path, the first state counted once).
pub fn bonus_along<E>(
    method: &mut dyn IntrinsicReward,
    env: &mut E,
    grid: GridView,
    path: &[u32],
    seed: u64,
) -> Result<Vec<f32>, IntrinsicError>
where
    E: Env<Obs = u8, Action = u32> + FullState,
{
    let mut obs = vec![0u8; env.observation_space().len()];
    env.reset(seed, &mut obs);
    let mut counts = EpisodicCounts::default();
    counts.reset(env.state_key());
    let mut out = Vec::with_capacity(path.len());
    for &a in path {
        let before = obs.clone();
        let Ok(st) = env.step(&a, &mut obs) else {
            break;
        };
        let key = env.state_key();
        let n = counts.visit(key);
        let batch = TransitionBatch {
            grid,
            obs: &before,
            actions: &[a],
            next_obs: &obs,
            effective: &[st.feedback.effective],
            next_state_key: &[key],
            episodic_count: &[n],
            done: &[st.done()],
            goal_reached: &[],
            unrolls: 1,
        };
        out.push(method.rewards(&batch)?[0]);
        if st.done() {
            break;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::intrinsic::{Dowham, DowhamConfig};
    use agir_grid::script::scripted_path;

    const LEFT: u32 = 0;
    const RIGHT: u32 = 1;
    const TOGGLE: u32 = 5;

    #[test]
    fn dowham_pays_the_rarely_effective_interactions_not_the_turns_it_knows() {
        // The script on DoorKey-5x5 level 3.
        let mut env = agir_grid::envs::make("MiniGrid-DoorKey-5x5-v0").unwrap();
        let mut obs = vec![0; 147];
        env.reset(3, &mut obs);
        let steps = scripted_path(&mut env, |e| e.world(), &mut obs);
        let actions: Vec<u32> = steps.iter().map(|s| s.action).collect();
        // A DoWhaM that has seen turns always work and toggles rarely work.
        let mut d = Dowham::new(DowhamConfig::default(), 7).unwrap();
        let seen: Vec<u32> = [LEFT, RIGHT, TOGGLE].repeat(20);
        let worked: Vec<bool> = seen.iter().map(|&a| a != TOGGLE).collect();
        let keys: Vec<u64> = (0..seen.len() as u64).collect();
        let history = crate::intrinsic::tests::Owned::new(&seen, &worked, &keys, &vec![1; 60]);
        d.rewards(&history.batch()).unwrap();
        let mut fresh = agir_grid::envs::make("MiniGrid-DoorKey-5x5-v0").unwrap();
        let bonus = bonus_along(&mut d, &mut fresh, GridView::MINIGRID, &actions, 3).unwrap();
        assert_eq!(bonus.len(), actions.len());
        for (b, s) in bonus.iter().zip(&steps) {
            if !s.effective {
                assert_eq!(*b, 0.0, "ineffective steps pay nothing");
            }
        }
        let toggle = actions.iter().position(|&a| a == TOGGLE).unwrap();
        assert!(bonus[toggle] > 0.5, "{bonus:?}");
        for (b, &a) in bonus.iter().zip(&actions) {
            if a == LEFT || a == RIGHT {
                assert!(*b < 0.05, "a known turn pays {b}");
            }
        }
    }
}
