//! Dynamics beyond the traces: the `effective` feedback against a full-state comparison, edge
//! cases the traces do not cover, loading hand-designed states, and seeded reproducibility.

use agir_core::{Env, EnvExt};
use agir_grid::envs::{registry::ENVS, GridEnv};
use agir_grid::state::InitialState;
use agir_grid::world::{GridAction, GridWorld, Success};
use agir_grid::{Color, DoorState, Kind, Object, Pos};
use rand::{Rng, SeedableRng};

fn snapshot(w: &GridWorld) -> (Vec<Object>, Pos, u8, Option<Object>) {
    (
        w.grid.cells().to_vec(),
        w.agent_pos,
        w.agent_dir,
        w.carrying,
    )
}

#[test]
fn effective_is_exactly_a_change_of_the_full_state() {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
    for info in ENVS {
        let mut env = GridEnv::new((info.level)().unwrap()).unwrap();
        let mut obs = vec![0u8; 147];
        let (mut effective, mut idle) = (0, 0);
        for episode in 0..4u64 {
            env.reset(episode, &mut obs);
            for _ in 0..300 {
                // Bias towards object interactions, as the trace policies do.
                let a: u32 = if rng.random_bool(0.5) {
                    rng.random_range(0..7)
                } else {
                    rng.random_range(2..6)
                };
                let before = snapshot(env.world());
                let st = env.step(&a, &mut obs).unwrap();
                let changed = snapshot(env.world()) != before;
                assert_eq!(st.feedback.effective, changed, "{} action {a}", info.id);
                assert!(!st.feedback.rejected, "MiniGrid never rejects actions");
                if changed {
                    effective += 1
                } else {
                    idle += 1
                }
                if st.done() {
                    break;
                }
            }
        }
        assert!(
            effective > 0 && idle > 0,
            "{}: both outcomes exercised",
            info.id
        );
    }
}

/// A 5x5 walled room, agent at (1,1) facing right (towards (2,1)).
fn room() -> GridWorld {
    let mut w = GridWorld::new(5, 5);
    w.grid.wall_rect(0, 0, 5, 5);
    w.agent_pos = Pos::new(1, 1);
    w.agent_dir = 0;
    w.max_steps = 10;
    w
}

#[test]
fn toggling_doors_and_boxes() {
    let mut w = room();
    let front = Pos::new(2, 1);
    w.grid
        .set(front, Object::door(Color::Red, DoorState::Locked));
    w.carrying = Some(Object::new(Kind::Key, Color::Blue));
    assert!(!w.step(GridAction::Toggle).feedback.effective, "wrong key");
    assert_eq!(w.grid.get(front).unwrap().state, DoorState::Locked);
    w.carrying = Some(Object::new(Kind::Key, Color::Red));
    assert!(w.step(GridAction::Toggle).feedback.effective);
    assert_eq!(
        w.grid.get(front).unwrap().state,
        DoorState::Open,
        "unlock opens at once"
    );
    assert_eq!(w.carrying.unwrap().kind, Kind::Key, "the key is kept");
    w.step(GridAction::Toggle);
    assert_eq!(
        w.grid.get(front).unwrap().state,
        DoorState::Closed,
        "never locks again"
    );
    // A box with nothing inside leaves an empty cell (not covered by the traces).
    w.grid.set(front, Object::boxed(Color::Grey, None));
    assert!(w.step(GridAction::Toggle).feedback.effective);
    assert!(w.grid.get(front).unwrap().is_empty());
}

#[test]
fn pickup_and_drop_rules() {
    let mut w = room();
    let front = Pos::new(2, 1);
    w.grid.set(front, Object::new(Kind::Ball, Color::Green));
    w.carrying = Some(Object::new(Kind::Key, Color::Red));
    assert!(
        !w.step(GridAction::Pickup).feedback.effective,
        "no swap while carrying"
    );
    w.grid.set(front, Object::door(Color::Red, DoorState::Open));
    assert!(
        !w.step(GridAction::Drop).feedback.effective,
        "cannot drop onto an open door"
    );
    w.grid.set(front, Object::EMPTY);
    assert!(w.step(GridAction::Drop).feedback.effective);
    assert_eq!(w.grid.get(front).unwrap().kind, Kind::Key);
    assert!(w.step(GridAction::Pickup).feedback.effective);
    assert!(w.carrying.is_some());
}

#[test]
fn terminated_and_truncated_on_the_same_step() {
    let mut w = room();
    w.max_steps = 1;
    w.grid.set(Pos::new(2, 1), Object::GOAL);
    let st = w.step(GridAction::Forward);
    assert!(
        st.terminated && st.truncated,
        "both flags (not covered by the traces)"
    );
    assert_eq!(st.reward, 1.0 - 0.9 * (1.0 / 1.0));
    let mut w = room();
    w.grid.set(Pos::new(2, 1), Object::LAVA);
    let st = w.step(GridAction::Forward);
    assert!(st.terminated && st.reward == 0.0 && w.agent_pos == Pos::new(2, 1));
}

#[test]
fn pickup_success_is_the_target_object_itself() {
    let mut w = room();
    w.success = Success::PickupTarget;
    w.grid
        .set(Pos::new(2, 1), Object::new(Kind::Ball, Color::Blue));
    let st = w.step(GridAction::Pickup);
    assert!(
        !st.terminated,
        "a ball of the same colour that is not the target"
    );
    let mut w = room();
    w.success = Success::PickupTarget;
    w.grid.set(
        Pos::new(2, 1),
        Object {
            target: true,
            ..Object::new(Kind::Ball, Color::Blue)
        },
    );
    let st = w.step(GridAction::Pickup);
    assert!(st.terminated && (st.reward - 0.91).abs() < 1e-12);
}

#[test]
fn hand_designed_states_load_and_bad_ones_are_explained() {
    let env = agir_grid::make("MiniGrid-ObstructedMaze-1Dlh-v0").unwrap();
    let state = InitialState::from_world(env.world());
    let world = state.to_world().unwrap();
    assert_eq!(
        world.grid,
        env.world().grid,
        "hidden box contents and target survive the round trip"
    );
    let mut bad = state.clone();
    bad.agent_pos = [0, 0];
    assert!(bad.to_world().unwrap_err().to_string().contains("wall"));
    let mut bad = state.clone();
    bad.grid[0][0] = [11, 0, 0];
    assert!(bad
        .to_world()
        .unwrap_err()
        .to_string()
        .contains("unknown object index 11"));
    let mut bad = state.clone();
    bad.boxes.push(agir_grid::state::BoxInfo {
        pos: [0, 0],
        color: "grey".into(),
        contains: None,
    });
    assert!(bad
        .to_world()
        .unwrap_err()
        .to_string()
        .contains("no box there"));
    let mut bad = state.clone();
    bad.grid.pop();
    assert!(bad.to_world().is_err());
    // A view of a billion cells is refused, not allocated (this panicked on the overflowing
    // size of the observation).
    let mut bad = state.clone();
    bad.agent_view_size = 2_147_483_647;
    let err = bad.to_world().unwrap_err().to_string();
    assert!(
        err.contains("agent_view_size") && err.contains("255"),
        "{err}"
    );
    // Any step count loads, and stepping past u32::MAX saturates instead of overflowing.
    let mut late = state;
    late.step_count = u32::MAX;
    late.max_steps = u32::MAX;
    let mut w = late.to_world().unwrap();
    let st = w.step(GridAction::Left);
    assert!(st.truncated && w.step_count == u32::MAX);
}

#[test]
fn the_same_seed_gives_the_same_trajectory() {
    let roll = |seed: u64| {
        let mut env = agir_grid::make("MiniGrid-KeyCorridorS4R3-v0").unwrap();
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
        let mut trace = env.reset_owned(seed);
        for _ in 0..200 {
            let (obs, st) = env.step_owned(&rng.random_range(0..7)).unwrap();
            trace.extend(obs);
            trace.push(st.reward.to_bits() as u8);
        }
        trace
    };
    assert_eq!(roll(3), roll(3));
    assert_ne!(roll(3), roll(4));
}

#[test]
fn bad_actions_and_ids_get_clear_errors() {
    let mut env = agir_grid::make("DoorKey-8x8-v0").expect("the MiniGrid- prefix is optional");
    env.reset_owned(0);
    let err = env.step_owned(&7).unwrap_err().to_string();
    assert!(err.contains("out of range"), "{err}");
    let err = agir_grid::make("MiniGrid-DoorKey-9x9-v0")
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("MiniGrid-DoorKey-8x8-v0"),
        "closest ids suggested: {err}"
    );
}

#[test]
fn view_size_is_configurable() {
    let mut env = agir_grid::make("MiniGrid-Empty-8x8-v0")
        .unwrap()
        .with_view_size(5)
        .unwrap();
    assert_eq!(env.observation_space().shape, vec![5, 5, 3]);
    let obs = env.reset_owned(0);
    // Facing right from (1,1) in an empty room with see-through walls: the agent cell shows empty.
    assert_eq!(&obs[(2 * 5 + 4) * 3..(2 * 5 + 4) * 3 + 3], &[1, 0, 0]);
    assert!(agir_grid::make("MiniGrid-Empty-8x8-v0")
        .unwrap()
        .with_view_size(4)
        .is_err());
    assert!(agir_grid::make("MiniGrid-Empty-8x8-v0")
        .unwrap()
        .with_view_size(257)
        .is_err());
}
