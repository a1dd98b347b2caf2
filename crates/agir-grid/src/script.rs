//! The scripted trajectory of thesis Fig. 3.10's forced-path scenario ([`scripted_path`]): the
//! learning code replays it and asks each trained intrinsic reward what it pays at every step.
//!
//! The script makes up to four interactions, walking between them: when
//! the agent's hands are free and an object it can pick up is reachable, it walks to it, picks
//! it up, drops it and picks it up again; otherwise it walks to the nearest closed door, opens
//! it (toggling; a locked door opens when the agent carries its key) and steps through. The
//! steps where DoWhaM should pay (rare actions that change the state) are the interactions,
//! while novelty-based bonuses also pay for walking.

use std::collections::{HashMap, VecDeque};

use agir_core::Env;

use crate::grid::{Pos, DIR_TO_VEC};
use crate::object::{DoorState, Kind};
use crate::world::{GridAction, GridWorld};

/// MiniGrid's action indices used by the script.
const LEFT: u32 = GridAction::Left as u32;
const RIGHT: u32 = GridAction::Right as u32;
const FORWARD: u32 = GridAction::Forward as u32;
const PICKUP: u32 = GridAction::Pickup as u32;
const DROP: u32 = GridAction::Drop as u32;
const TOGGLE: u32 = GridAction::Toggle as u32;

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_script_picks_drops_and_opens_a_door() {
        let mut env = crate::envs::make("MiniGrid-DoorKey-5x5-v0").unwrap();
        let mut obs = vec![0; 147];
        env.reset(3, &mut obs);
        let steps = scripted_path(&mut env, |e| e.world(), &mut obs);
        let actions: Vec<u32> = steps.iter().map(|s| s.action).collect();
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
}
