//! ForbiddenRooms: the floor colour names the valid copy of {left, right, forward}; wrong copies
//! are rejected and change nothing.

use agir_core::{Env, EnvExt};
use agir_grid::envs::forbidden_rooms::{ForbiddenRooms, ZONE_COLORS};
use agir_grid::Kind;

#[test]
fn the_thesis_maze_has_15_actions_and_3_stacked_frames() {
    let env = ForbiddenRooms::thesis();
    assert_eq!(
        env.action_space(),
        agir_core::ActionSpace::Discrete { n: 15 }
    );
    assert_eq!(env.observation_space().shape, vec![3, 7, 7, 3]);
    assert!(
        ForbiddenRooms::new(7, 6, 3, 200).is_err(),
        "at most 5 room types"
    );
    assert!(ForbiddenRooms::new(3, 5, 3, 200).is_err());
}

#[test]
fn wrong_copies_are_rejected_and_the_floor_names_the_valid_one() {
    let mut env = ForbiddenRooms::thesis();
    let mut zones_seen = [false; 5];
    for seed in 0..50 {
        let obs = env.reset_owned(seed);
        let valid = env.valid_copy();
        zones_seen[valid as usize] = true;
        let w = env.grid().world();
        let under = w.grid.get(w.agent_pos).unwrap();
        assert_eq!(
            (under.kind, under.color),
            (Kind::Floor, ZONE_COLORS[valid as usize])
        );
        // The colour is visible: the cell in front of the agent or beside it shows the floor.
        assert!(
            obs.chunks(3)
                .any(|c| c == [3, ZONE_COLORS[valid as usize] as u8, 0]),
            "seed {seed}"
        );
        let mut mask = [false; 15];
        assert!(env.action_mask(&mut mask));
        for a in 0..15u32 {
            assert_eq!(mask[a as usize], a / 3 == valid);
        }
        let wrong = ((valid + 1) % 5) * 3 + 2;
        let world_before = env.grid().world().clone();
        let (after, st) = env.step_owned(&wrong).unwrap();
        assert!(st.feedback.rejected && !st.feedback.effective && st.reward == 0.0);
        assert_eq!(env.grid().world().grid, world_before.grid);
        assert_eq!(env.grid().world().agent_dir, world_before.agent_dir);
        assert_eq!(
            &after[2 * 147..],
            &obs[2 * 147..],
            "the newest frame is unchanged"
        );
        let (_, st) = env.step_owned(&(valid * 3)).unwrap();
        assert!(
            !st.feedback.rejected && st.feedback.effective,
            "turning left is valid"
        );
    }
    assert!(zones_seen.iter().all(|&z| z), "every room type occurs");
}

#[test]
fn episodes_end_at_the_goal_or_after_200_steps() {
    let mut env = ForbiddenRooms::thesis();
    env.reset_owned(1);
    let mut steps = 0;
    loop {
        let (_, st) = env.step_owned(&0).unwrap();
        steps += 1;
        if st.done() {
            assert!(st.truncated && !st.terminated);
            break;
        }
    }
    assert_eq!(steps, 200, "rejected steps count towards the limit");
    // Walk to the goal with valid copies: turn until facing it, greedily.
    env.reset_owned(2);
    let mut reached = false;
    for _ in 0..200 {
        let w = env.grid().world();
        let goal = agir_grid::Pos::new(5, 5);
        let (dx, dy) = (goal.x - w.agent_pos.x, goal.y - w.agent_pos.y);
        let want = if dx > 0 {
            0
        } else if dy > 0 {
            1
        } else if dx < 0 {
            2
        } else {
            3
        };
        let base = if w.agent_dir == want { 2 } else { 1 };
        let (_, st) = env.step_owned(&(env.valid_copy() * 3 + base)).unwrap();
        if st.terminated {
            assert!(st.reward > 0.9, "{}", st.reward);
            reached = true;
            break;
        }
    }
    assert!(reached);
}
