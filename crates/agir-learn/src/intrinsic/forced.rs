//! The forced-path scenario of thesis Fig. 3.10: a scripted trajectory through a level, and the
//! bonus a (trained) intrinsic reward pays at each of its steps.
//!
//! The script ([`scripted_path`]) makes up to four interactions, walking between them: when
//! the agent's hands are free and an object it can pick up is reachable, it walks to it, picks
//! it up, drops it and picks it up again; otherwise it walks to the nearest closed door, opens
//! it (toggling; a locked door opens when the agent carries its key) and steps through. The
//! steps where DoWhaM should pay (rare actions that change the state) are the interactions,
//! while novelty-based bonuses also pay for walking.

use std::collections::{HashMap, VecDeque};

use agir_core::Env;
use agir_grid::grid::{Pos, DIR_TO_VEC};
use agir_grid::object::{DoorState, Kind};
use agir_grid::world::GridWorld;

use super::{EpisodicCounts, FullState, IntrinsicError, IntrinsicReward, TransitionBatch};

/// MiniGrid's action indices used by the script.
const LEFT: u32 = 0;
const RIGHT: u32 = 1;
const FORWARD: u32 = 2;
const PICKUP: u32 = 3;
const DROP: u32 = 4;
const TOGGLE: u32 = 5;

/// Interactions (pick-ups or doors) of a script at most.
const ROUNDS: usize = 4;

/// The shortest turn-and-walk actions from the agent's pose to a pose facing a cell that
/// satisfies `target` (never stepping on lava), or `None` when there is none.
pub fn path_to_face(world: &GridWorld, target: impl Fn(Pos) -> bool) -> Option<Vec<u32>> {
    type Pose = (i32, i32, u8);
    let start: Pose = (world.agent_pos.x, world.agent_pos.y, world.agent_dir & 3);
    let ahead = |p: Pose| {
        let (dx, dy) = DIR_TO_VEC[p.2 as usize];
        Pos::new(p.0 + dx, p.1 + dy)
    };
    let mut parent: HashMap<Pose, (Pose, u32)> = HashMap::new();
    let mut queue = VecDeque::from([start]);
    parent.insert(start, (start, u32::MAX));
    while let Some(p) = queue.pop_front() {
        if target(ahead(p)) {
            let mut actions = Vec::new();
            let mut cur = p;
            while cur != start {
                let (prev, a) = parent[&cur];
                actions.push(a);
                cur = prev;
            }
            actions.reverse();
            return Some(actions);
        }
        let front = ahead(p);
        let walkable = world
            .grid
            .get(front)
            .is_some_and(|o| o.can_overlap() && o.kind != Kind::Lava);
        let mut next = vec![
            ((p.0, p.1, (p.2 + 3) % 4), LEFT),
            ((p.0, p.1, (p.2 + 1) % 4), RIGHT),
        ];
        if walkable {
            next.push(((front.x, front.y, p.2), FORWARD));
        }
        for (q, a) in next {
            if let std::collections::hash_map::Entry::Vacant(e) = parent.entry(q) {
                e.insert((p, a));
                queue.push_back(q);
            }
        }
    }
    None
}

/// One labelled step of a forced path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForcedStep {
    /// The action taken.
    pub action: u32,
    /// The step changed the state.
    pub effective: bool,
}

/// Plays the script ([module docs](self)) in `env` from its current state (`obs` receives the
/// observations) and returns the steps taken. Parts of the script the level does not allow (no
/// object, no door) are skipped.
pub fn scripted_path<E, W>(env: &mut E, world: W, obs: &mut [u8]) -> Vec<ForcedStep>
where
    E: Env<Obs = u8, Action = u32>,
    W: Fn(&E) -> &GridWorld,
{
    let mut out = Vec::new();
    let mut play = |env: &mut E, actions: &[u32], out: &mut Vec<ForcedStep>| {
        for &a in actions {
            match env.step(&a, obs) {
                Ok(st) => {
                    out.push(ForcedStep {
                        action: a,
                        effective: st.feedback.effective,
                    });
                    if st.done() {
                        return false;
                    }
                }
                Err(_) => return false,
            }
        }
        true
    };
    let pickable = |w: &GridWorld, p: Pos| w.grid.get(p).is_some_and(|o| o.can_pickup());
    // A door the agent can open: closed, or locked with its key in hand.
    let closed_door = |w: &GridWorld, p: Pos| {
        w.grid.get(p).is_some_and(|o| {
            o.kind == Kind::Door
                && match o.state {
                    DoorState::Open => false,
                    DoorState::Closed => true,
                    DoorState::Locked => w
                        .carrying
                        .is_some_and(|c| c.kind == Kind::Key && c.color == o.color),
                }
        })
    };
    for _ in 0..ROUNDS {
        if world(env).carrying.is_none() {
            if let Some(path) = path_to_face(world(env), |p| pickable(world(env), p)) {
                if !play(env, &path, &mut out) || !play(env, &[PICKUP, DROP, PICKUP], &mut out) {
                    return out;
                }
                continue;
            }
        }
        let Some(path) = path_to_face(world(env), |p| closed_door(world(env), p)) else {
            break;
        };
        if !play(env, &path, &mut out) || !play(env, &[TOGGLE, FORWARD, FORWARD], &mut out) {
            return out;
        }
    }
    out
}

/// The unscaled bonus `method` pays at each step of a forced path, fed one transition at a
/// time as a run would (episodic counts of this path, the first state counted once).
pub fn bonus_along<E>(
    method: &mut dyn IntrinsicReward,
    env: &mut E,
    view: usize,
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
            view,
            obs: &before,
            actions: &[a],
            next_obs: &obs,
            effective: &[st.feedback.effective],
            next_state_key: &[key],
            episodic_count: &[n],
            done: &[st.done()],
            goal_reached: &[],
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

    /// The script on DoorKey-5x5 level 3: the environment after it, its steps and actions.
    fn doorkey_script() -> (agir_grid::envs::GridEnv, Vec<ForcedStep>, Vec<u32>) {
        let mut env = agir_grid::envs::make("MiniGrid-DoorKey-5x5-v0").unwrap();
        let mut obs = vec![0; 147];
        env.reset(3, &mut obs);
        let steps = scripted_path(&mut env, |e| e.world(), &mut obs);
        let actions = steps.iter().map(|s| s.action).collect();
        (env, steps, actions)
    }

    #[test]
    fn the_script_picks_drops_and_opens_a_door() {
        let (env, steps, actions) = doorkey_script();
        let at = |a: u32| actions.iter().position(|&x| x == a).unwrap();
        assert!(
            at(PICKUP) < at(DROP) && at(DROP) < at(TOGGLE),
            "{actions:?}"
        );
        // Picking the key up, dropping it, and opening the locked door with it all worked.
        for a in [PICKUP, DROP, TOGGLE] {
            assert!(steps[at(a)].effective, "action {a} in {actions:?}");
        }
        assert!(env.world().carrying.is_some(), "the key is carried again");
    }

    #[test]
    fn dowham_pays_the_rarely_effective_interactions_not_the_turns_it_knows() {
        let (_, steps, actions) = doorkey_script();
        // A DoWhaM that has seen turns always work and toggles rarely work.
        let mut d = Dowham::new(DowhamConfig::default(), 7).unwrap();
        let seen: Vec<u32> = [LEFT, RIGHT, TOGGLE].repeat(20);
        let worked: Vec<bool> = seen.iter().map(|&a| a != TOGGLE).collect();
        let keys: Vec<u64> = (0..seen.len() as u64).collect();
        let history = crate::intrinsic::tests::Owned::new(&seen, &worked, &keys, &vec![1; 60]);
        d.rewards(&history.batch()).unwrap();
        let mut fresh = agir_grid::envs::make("MiniGrid-DoorKey-5x5-v0").unwrap();
        let bonus = bonus_along(&mut d, &mut fresh, 7, &actions, 3).unwrap();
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
