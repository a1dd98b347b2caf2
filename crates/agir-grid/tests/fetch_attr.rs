//! FetchAttr's rules (HIGhER, thesis 4.6.1): the split, the instruction templates and
//! adjective orders, the see-through 4-channel view and mission tokens, pickups that end the
//! episode (duplicates of the target count), the hindsight signal, feedback and time-outs.

use std::collections::{HashMap, HashSet, VecDeque};

use agir_core::{Env, EnvExt};
use agir_grid::envs::fetch_attr::{
    action, AttributeOrder, FetchKind, Split, CLAUSES, COLOURS, MISSION_TOKENS, SHADES, SIZES,
};
use agir_grid::envs::{FetchAttr, FetchAttrConfig, FetchAttrError, FetchObject};
use agir_grid::grid::{Pos, DIR_TO_VEC};

fn env(cfg: FetchAttrConfig) -> FetchAttr {
    FetchAttr::new(cfg).unwrap()
}

/// The actions that bring the agent in front of `goal` facing it (BFS over poses), if any.
fn path_to_face(e: &FetchAttr, goal: Pos) -> Option<Vec<u32>> {
    let occupied: HashSet<Pos> = e.objects().map(|(p, _)| p).collect();
    let size = e.config().size as i32;
    let free =
        |p: Pos| p.x >= 1 && p.y >= 1 && p.x < size - 1 && p.y < size - 1 && !occupied.contains(&p);
    let start = e.agent();
    let mut seen = HashMap::new();
    seen.insert(start, Vec::new());
    let mut queue = VecDeque::from([start]);
    while let Some((p, d)) = queue.pop_front() {
        let path = seen[&(p, d)].clone();
        let (dx, dy) = DIR_TO_VEC[d as usize];
        if Pos::new(p.x + dx, p.y + dy) == goal {
            return Some(path);
        }
        let ahead = Pos::new(p.x + dx, p.y + dy);
        let mut next = vec![
            ((p, (d + 3) % 4), action::LEFT),
            ((p, (d + 1) % 4), action::RIGHT),
        ];
        if free(ahead) {
            next.push(((ahead, d), action::FORWARD));
        }
        for (pose, a) in next {
            if let std::collections::hash_map::Entry::Vacant(slot) = seen.entry(pose) {
                let mut np = path.clone();
                np.push(a);
                slot.insert(np);
                queue.push_back(pose);
            }
        }
    }
    None
}

/// Walks to the object at `goal` and picks it up; returns the last observation and step.
fn fetch(e: &mut FetchAttr, goal: Pos) -> Option<(Vec<u8>, agir_core::Step)> {
    let path = path_to_face(e, goal)?;
    // The environment's own planner finds a path as short.
    assert_eq!(e.plan_to_face(goal).map(|p| p.len()), Some(path.len()));
    let path = e.plan_to_face(goal)?;
    if path.len() + 1 > e.config().max_steps as usize {
        return None;
    }
    for a in path {
        let (_, st) = e.step_owned(&a).unwrap();
        assert!(!st.done());
    }
    Some(e.step_owned(&action::PICKUP).unwrap())
}

#[test]
fn training_episodes_never_hold_a_held_out_object_and_test_episodes_only_those() {
    let mut train = env(FetchAttrConfig::default());
    let mut test = env(FetchAttrConfig {
        split: Split::Test,
        ..FetchAttrConfig::default()
    });
    let mut all = env(FetchAttrConfig {
        split: Split::All,
        ..FetchAttrConfig::default()
    });
    let mut seen_all_held_out = false;
    for seed in 0..2000 {
        train.reset_owned(seed);
        assert_eq!(train.objects().count(), 10);
        assert!(train.objects().all(|(_, o)| !o.held_out()), "seed {seed}");
        assert!(!train.target().held_out());
        test.reset_owned(seed);
        assert!(test.objects().all(|(_, o)| o.held_out()), "seed {seed}");
        all.reset_owned(seed);
        seen_all_held_out |= all.objects().any(|(_, o)| o.held_out());
    }
    assert!(seen_all_held_out, "split = all draws held-out objects too");
}

#[test]
fn the_target_is_placed_and_the_mission_describes_it() {
    let mut e = env(FetchAttrConfig::default());
    for seed in 0..500 {
        e.reset_owned(seed);
        let t = e.target();
        assert!(
            e.objects().any(|(_, o)| o == t),
            "seed {seed}: target not on the floor"
        );
        let words: Vec<&str> = e.mission().text.split(' ').collect();
        assert_eq!(
            *words.last().unwrap(),
            t.kind.word(),
            "{}",
            e.mission().text
        );
        for w in [
            COLOURS[t.colour as usize],
            SHADES[t.shade as usize],
            SIZES[t.size as usize],
        ] {
            assert!(words.contains(&w), "{} lacks {w}", e.mission().text);
        }
        let (agent, _) = e.agent();
        assert!(e.objects().all(|(p, _)| p != agent));
    }
}

#[test]
fn templates_and_adjective_orders_are_uniform_and_redrawn_every_episode() {
    let mut e = env(FetchAttrConfig::default());
    let mut clauses = HashMap::new();
    let mut orders = HashMap::new();
    let n = 6000;
    for seed in 0..n {
        e.reset_owned(seed);
        let text = e.mission().text.clone();
        let (clause, rest) = text.split_once(" a ").unwrap();
        *clauses.entry(clause.to_string()).or_insert(0) += 1;
        let t = e.target();
        let kinds: Vec<u8> = rest
            .split(' ')
            .take(3)
            .map(|w| {
                if COLOURS.contains(&w) {
                    0
                } else if SIZES.contains(&w) {
                    1
                } else {
                    assert!(SHADES.contains(&w), "{text}");
                    2
                }
            })
            .collect();
        assert_eq!(rest.split(' ').nth(3), Some(t.kind.word()));
        *orders.entry(kinds).or_insert(0) += 1;
    }
    assert_eq!(clauses.len(), 5);
    for c in CLAUSES {
        let share = f64::from(clauses[c]) / n as f64;
        assert!((share - 0.2).abs() < 0.03, "{c}: {share}");
    }
    assert_eq!(orders.len(), 6, "all six orders of the adjectives");
    for (o, k) in &orders {
        let share = f64::from(*k) / n as f64;
        assert!((share - 1.0 / 6.0).abs() < 0.03, "{o:?}: {share}");
    }
    // The later code's fixed order: colour, noun, shade, size.
    let mut fixed = env(FetchAttrConfig {
        order: AttributeOrder::Fixed,
        ..FetchAttrConfig::default()
    });
    for seed in 0..50 {
        fixed.reset_owned(seed);
        let t = fixed.target();
        let text = fixed.mission().text.clone();
        let (_, rest) = text.split_once(" a ").unwrap();
        let want = format!(
            "{} {} {} {}",
            COLOURS[t.colour as usize],
            t.kind.word(),
            SHADES[t.shade as usize],
            SIZES[t.size as usize]
        );
        assert_eq!(rest, want);
    }
}

#[test]
fn the_view_is_see_through_with_four_channels_and_the_mission_follows() {
    let mut e = env(FetchAttrConfig::default());
    let space = e.observation_space();
    assert_eq!(space.len(), 7 * 7 * 4 + MISSION_TOKENS);
    let image = space.part("image").unwrap().clone();
    let mission = space.part("mission").unwrap().clone();
    assert_eq!(image.shape, vec![7, 7, 4]);
    for seed in 0..300 {
        let obs = e.reset_owned(seed);
        assert_eq!(mission.of(&obs), &e.mission().tokens[..]);
        let img = image.of(&obs);
        let (agent, dir) = e.agent();
        let (dx, dy) = DIR_TO_VEC[dir as usize];
        let (rx, ry) = (-dy, dx);
        let objects: HashMap<Pos, FetchObject> = e.objects().collect();
        for i in 0..7 {
            for j in 0..7 {
                let ahead = 6 - j as i32;
                let side = i as i32 - 3;
                let p = Pos::new(
                    agent.x + dx * ahead + rx * side,
                    agent.y + dy * ahead + ry * side,
                );
                let cell = &img[(i * 7 + j) * 4..][..4];
                let inside = p.x >= 1 && p.y >= 1 && p.x < 11 && p.y < 11;
                let want = if i == 3 && j == 6 {
                    [1, 0, 0, 0]
                } else if !inside {
                    [2, 5, 0, 0]
                } else {
                    objects.get(&p).map_or([1, 0, 0, 0], |o| o.encode())
                };
                assert_eq!(cell, want, "seed {seed} view ({i}, {j})");
            }
        }
        // Nothing is ever unseen: every cell of the window is visible.
        assert!(img.chunks(4).all(|c| c[0] != 0));
    }
}

#[test]
fn picking_the_target_or_a_duplicate_pays_1_and_a_wrong_pickup_says_what_was_achieved() {
    let mut e = env(FetchAttrConfig::default());
    let (mut right, mut wrong, mut duplicate) = (0, 0, 0);
    for seed in 0..400 {
        e.reset_owned(seed);
        let target = e.target();
        let objects: Vec<(Pos, FetchObject)> = e.objects().collect();
        // Alternate between the target's cells and other objects.
        let pick = if seed % 2 == 0 {
            objects
                .iter()
                .filter(|(_, o)| *o == target)
                .nth((seed / 2 % 2) as usize)
        } else {
            objects.iter().find(|(_, o)| *o != target)
        };
        let Some(&(cell, object)) = pick.or(objects.first()) else {
            continue;
        };
        let copies = objects.iter().filter(|(_, o)| *o == target).count();
        let Some((last, st)) = fetch(&mut e, cell) else {
            continue;
        };
        assert!(st.terminated, "any pickup ends the episode");
        // The agent's own view cell (column 3, row 6) shows what it now carries.
        assert_eq!(&last[(3 * 7 + 6) * 4..][..4], &object.encode());
        assert!(st.feedback.effective);
        assert_eq!(e.picked(), Some(object));
        if object == target {
            assert_eq!(st.reward, 1.0);
            assert!(e.hindsight_mission().is_none());
            right += 1;
            if copies > 1 {
                duplicate += 1;
            }
        } else {
            assert_eq!(st.reward, 0.0);
            let h = e
                .hindsight_mission()
                .expect("a wrong pickup gives its sentence");
            let words: Vec<&str> = h.text.split(' ').collect();
            assert_eq!(*words.last().unwrap(), object.kind.word());
            assert!(words.contains(&COLOURS[object.colour as usize]));
            assert!(words.contains(&SHADES[object.shade as usize]));
            assert!(words.contains(&SIZES[object.size as usize]));
            wrong += 1;
        }
    }
    assert!(right > 50 && wrong > 50, "right {right}, wrong {wrong}");
    assert!(
        duplicate > 0,
        "some episodes held a duplicate of the target"
    );
}

#[test]
fn duplicates_of_the_target_count_as_success() {
    let mut e = env(FetchAttrConfig {
        split: Split::Test,
        ..FetchAttrConfig::default()
    });
    // With 60 objects and 10 draws, duplicates are common; pick a copy that is not the first.
    let mut found = false;
    for seed in 0..2000 {
        e.reset_owned(seed);
        let target = e.target();
        let copies: Vec<Pos> = e
            .objects()
            .filter(|(_, o)| *o == target)
            .map(|(p, _)| p)
            .collect();
        if copies.len() < 2 {
            continue;
        }
        for &cell in &copies {
            e.reset_owned(seed);
            if let Some((_, st)) = fetch(&mut e, cell) {
                assert_eq!(
                    st.reward, 1.0,
                    "seed {seed}: any copy of the target succeeds"
                );
                found = true;
            }
        }
        if found {
            break;
        }
    }
    assert!(found);
}

#[test]
fn pickup_facing_nothing_and_blocked_moves_change_nothing() {
    let mut e = env(FetchAttrConfig::default());
    let mut checked = 0;
    for seed in 0..200 {
        e.reset_owned(seed);
        let (p, d) = e.agent();
        let (dx, dy) = DIR_TO_VEC[d as usize];
        let ahead = Pos::new(p.x + dx, p.y + dy);
        if e.objects().any(|(q, _)| q == ahead) {
            continue;
        }
        let (_, st) = e.step_owned(&action::PICKUP).unwrap();
        assert!(!st.done() && !st.feedback.effective && !st.feedback.rejected);
        assert_eq!(st.reward, 0.0);
        assert_eq!(e.agent(), (p, d));
        checked += 1;
        let (_, st) = e.step_owned(&action::LEFT).unwrap();
        assert!(st.feedback.effective);
        assert_eq!(e.agent().1, (d + 3) % 4);
    }
    assert!(checked > 100);
    // Walking into the wall: forward stops changing anything.
    e.reset_owned(7);
    let mut last = e.agent();
    let mut blocked = false;
    for _ in 0..12 {
        let (_, st) = e.step_owned(&action::FORWARD).unwrap();
        if e.agent() == last {
            assert!(!st.feedback.effective);
            blocked = true;
            break;
        }
        assert!(st.feedback.effective);
        last = e.agent();
    }
    assert!(blocked);
}

#[test]
fn episodes_are_cut_at_40_steps_and_seeds_replay() {
    let mut e = env(FetchAttrConfig::default());
    e.reset_owned(3);
    for k in 1..=40 {
        let (_, st) = e.step_owned(&action::RIGHT).unwrap();
        assert_eq!(st.truncated, k == 40, "step {k}");
        assert!(!st.terminated);
    }
    assert!(
        e.hindsight_mission().is_none(),
        "a time-out gives no hindsight"
    );
    let mut a = env(FetchAttrConfig::default());
    let mut b = env(FetchAttrConfig::default());
    for seed in [0, 1, 99, u64::MAX] {
        assert_eq!(a.reset_owned(seed), b.reset_owned(seed));
        for act in [0, 2, 2, 1, 2, 3] {
            assert_eq!(a.step_owned(&act).unwrap(), b.step_owned(&act).unwrap());
        }
    }
    assert!(e.step_owned(&4).is_err(), "action 4 is outside the space");
}

#[test]
fn the_later_codes_variants_and_bad_settings() {
    let mut big = env(FetchAttrConfig {
        size: 13,
        ..FetchAttrConfig::default()
    });
    big.reset_owned(1);
    assert!(big.objects().all(|(p, _)| p.x <= 11 && p.y <= 11));
    let mut small = env(FetchAttrConfig {
        size: 8,
        objects: 6,
        ..FetchAttrConfig::default()
    });
    small.reset_owned(2);
    assert_eq!(small.objects().count(), 6);
    assert_eq!(
        FetchAttr::new(FetchAttrConfig {
            size: 4,
            ..FetchAttrConfig::default()
        })
        .unwrap_err(),
        FetchAttrError::Size(4)
    );
    let e = FetchAttr::new(FetchAttrConfig {
        size: 5,
        objects: 9,
        ..FetchAttrConfig::default()
    })
    .unwrap_err();
    assert!(e.to_string().contains("1 to 8 objects"), "{e}");
    assert!(FetchAttr::new(FetchAttrConfig {
        max_steps: 0,
        ..FetchAttrConfig::default()
    })
    .is_err());
    assert_eq!(FetchKind::Ball.index(), 6);
}
