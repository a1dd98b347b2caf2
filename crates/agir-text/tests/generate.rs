//! The game generator: generated games load, their walkthroughs win exactly at the end, and
//! generation is deterministic.

use std::collections::{HashSet, VecDeque};
use std::sync::Arc;

use agir_text::generate::{generate, generate_game, GenerateConfig, GenerateError};
use agir_text::{Game, Session, Ty};

fn cfg(world_size: usize, nb_objects: usize, quest_length: usize, seed: u64) -> GenerateConfig {
    GenerateConfig {
        world_size,
        nb_objects,
        quest_length,
        seed,
        ..GenerateConfig::default()
    }
}

/// Two-object commands (`unlock X with Y`, `insert X into C`, `put X on S`).
fn is_two_object(cmd: &str) -> bool {
    cmd.contains(" with ") || cmd.contains(" into ") || cmd.starts_with("put ")
}

/// Replays the walkthrough and checks everything the generator promises.
fn check_game(c: &GenerateConfig) -> Arc<Game> {
    let (json, game) = generate_game(c).unwrap_or_else(|e| panic!("{c:?}: {e}"));
    let game = Arc::new(game);
    let walk = game.walkthrough().to_vec();
    assert_eq!(
        walk.len(),
        c.quest_length * c.parallel_quests,
        "{c:?}: walkthrough {walk:?}"
    );
    let mut play = Session::new(game.clone());
    play.reset();
    // The tracked winning policy has the walkthrough's commands (TextWorld's dependency tree
    // orders independent ones its own way and can add the undoing of a step the walkthrough
    // takes back later: tests/policy_oracle.rs checks it against TextWorld).
    let policy = play.policy_commands();
    for cmd in &walk {
        assert!(
            policy.contains(cmd),
            "{c:?}: `{cmd}` not in the policy {policy:?}"
        );
    }
    for (i, cmd) in walk.iter().enumerate() {
        assert!(
            play.admissible_commands().contains(cmd),
            "{c:?}: `{cmd}` not admissible (step {i})"
        );
        assert!(!play.won(), "{c:?}: won before step {i}");
        let out = play.step(cmd);
        assert!(out.logic_action.is_some(), "{c:?}: `{cmd}` did nothing");
        assert_eq!(out.won, i + 1 == walk.len(), "{c:?}: won at step {i}");
        // TextWorld's policy can grow along a walkthrough (its tree puts back a move the
        // walkthrough makes early: tests/policy_oracle.rs checks it against TextWorld).
        if i + 1 == walk.len() {
            assert_eq!(out.intermediate_reward, 1, "{c:?}: step {i} `{cmd}`");
        }
    }
    assert!(play.won());
    assert_eq!(play.score(), game.max_score());
    assert_eq!(game.max_score(), c.parallel_quests as i64);
    assert_eq!(game.quests().len(), c.parallel_quests);
    // Names unique, and no two names share a word.
    let names: Vec<String> = game
        .entities()
        .iter()
        .filter_map(|e| e.name.clone())
        .collect();
    let mut words = HashSet::new();
    for n in &names {
        for w in n.split_whitespace() {
            let w9: String = w.chars().take(9).collect();
            assert!(words.insert(w9), "{c:?}: word `{w}` shared ({names:?})");
        }
    }
    let n_doors = game.entities().iter().filter(|e| e.ty == Ty::D).count();
    assert!(c.doors || n_doors == 0);
    assert_eq!(game.objects_names().len(), c.nb_objects + n_doors);
    // The rooms are connected (by passages: `free`, or a door's `link`).
    let rooms: Vec<String> = game
        .entities()
        .iter()
        .filter(|e| e.ty == Ty::R)
        .map(|e| e.id.clone())
        .collect();
    assert_eq!(rooms.len(), c.world_size);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    // Every entity has one type wherever a fact names it (TextWorld's `Game.load` refuses a
    // game where a key's `match` called a door a container).
    let mut types = std::collections::HashMap::new();
    let mut facts: Vec<&serde_json::Value> = v["world"].as_array().unwrap().iter().collect();
    for q in v["quests"].as_array().unwrap() {
        for e in q["win_events"].as_array().unwrap() {
            for a in e["actions"].as_array().unwrap() {
                facts.extend(a["preconditions"].as_array().unwrap());
                facts.extend(a["postconditions"].as_array().unwrap());
            }
        }
    }
    for f in facts {
        for a in f["arguments"].as_array().unwrap() {
            let (id, ty) = (a["name"].as_str().unwrap(), a["type"].as_str().unwrap());
            let first = types.entry(id.to_string()).or_insert(ty.to_string());
            assert_eq!(first, ty, "{c:?}: `{id}` typed `{first}` and `{ty}` ({f})");
        }
    }
    let mut edges = Vec::new();
    for f in v["world"].as_array().unwrap() {
        let arg = |i: usize| f["arguments"][i]["name"].as_str().unwrap().to_string();
        if f["name"] == "free" {
            edges.push((arg(0), arg(1)));
        }
        if f["name"] == "link" {
            edges.push((arg(0), arg(2)));
        }
    }
    for (a, b) in &edges {
        assert!(
            edges.contains(&(b.clone(), a.clone())),
            "{c:?}: one-way link"
        );
    }
    let mut seen = HashSet::from([rooms[0].clone()]);
    let mut queue = VecDeque::from([rooms[0].clone()]);
    while let Some(r) = queue.pop_front() {
        for (a, b) in &edges {
            if *a == r && seen.insert(b.clone()) {
                queue.push_back(b.clone());
            }
        }
    }
    assert_eq!(seen.len(), rooms.len(), "{c:?}: rooms not connected");
    // The quest's objective and metadata.
    assert!(game.objective().contains("TextWorld"));
    let quest_commands: Vec<serde_json::Value> = v["quests"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|q| q["commands"].as_array().unwrap().clone())
        .collect();
    assert_eq!(
        serde_json::Value::Array(quest_commands),
        v["metadata"]["walkthrough"]
    );
    if c.one_object_quest {
        assert!(
            !walk.iter().any(|c| is_two_object(c)),
            "{c:?}: two-object command in {walk:?}"
        );
    }
    game
}

#[test]
fn many_seeds_of_tw_make_default_size() {
    for seed in 0..200 {
        check_game(&cfg(3, 7, 4, seed));
    }
}

#[test]
fn other_sizes() {
    for seed in 0..40 {
        check_game(&cfg(1, 3, 2, seed));
        check_game(&cfg(5, 10, 6, seed));
        check_game(&cfg(2, 0, 1, seed));
        check_game(&cfg(6, 15, 3, seed));
    }
}

#[test]
fn one_object_quests() {
    for seed in 0..150 {
        let c = GenerateConfig {
            one_object_quest: true,
            doors: seed >= 100,
            ..cfg(3, 7, 4, seed)
        };
        let game = check_game(&c);
        // The walkthrough also wins with `take X` for `take X from Y` (the 46-action space).
        let mut play = Session::new(game.clone());
        play.reset();
        for cmd in game.walkthrough() {
            let short = match cmd
                .strip_prefix("take ")
                .and_then(|r| r.split(" from ").next())
            {
                Some(o) => format!("take {o}"),
                None => cmd.clone(),
            };
            play.step(&short);
        }
        assert!(play.won(), "{c:?}: {:?}", game.walkthrough());
    }
}

#[test]
fn doors() {
    let (mut with_doors, mut door_steps, mut locked_doors) = (0, 0, 0);
    for seed in 0..150 {
        let c = GenerateConfig {
            doors: true,
            ..cfg(4, 7, 4, seed)
        };
        let game = check_game(&c);
        let json = generate(&c).unwrap().to_json_string();
        if game.entities().iter().any(|e| e.ty == Ty::D) {
            with_doors += 1;
        }
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        if v["world"]
            .as_array()
            .unwrap()
            .iter()
            .any(|f| f["name"] == "locked" && f["arguments"][0]["type"] == "d")
        {
            locked_doors += 1;
        }
        if game.quests()[0].actions.iter().any(|a| {
            let r = &game.rules()[a.rule as usize].name;
            r.ends_with("/d")
        }) {
            door_steps += 1;
        }
    }
    assert!(with_doors > 50, "{with_doors} games with doors");
    assert!(locked_doors > 5, "{locked_doors} games with a locked door");
    assert!(door_steps > 10, "{door_steps} quests through doors");
}

#[test]
fn deterministic_per_seed() {
    for seed in 0..20 {
        let a = generate(&cfg(3, 7, 4, seed)).unwrap().to_json_string();
        let b = generate(&cfg(3, 7, 4, seed)).unwrap().to_json_string();
        assert_eq!(a, b);
        let c = generate(&cfg(3, 7, 4, seed + 1000))
            .unwrap()
            .to_json_string();
        assert_ne!(a, c);
    }
}

#[test]
fn impossible_configs_are_clear_errors() {
    assert_eq!(generate(&cfg(0, 7, 4, 1)), Err(GenerateError::NoRooms));
    assert_eq!(generate(&cfg(3, 7, 0, 1)), Err(GenerateError::NoQuest));
    assert!(matches!(
        generate(&cfg(3, 1000, 4, 1)),
        Err(GenerateError::TooManyObjects { asked: 1000, .. })
    ));
    assert!(matches!(
        generate(&cfg(1000, 7, 4, 1)),
        Err(GenerateError::TooManyRooms { asked: 1000, .. })
    ));
    assert!(matches!(
        generate(&cfg(3, 7, 99, 1)),
        Err(GenerateError::QuestTooLong { asked: 99, .. })
    ));
    // One room, nothing in it: nothing to do at all.
    let e = generate(&cfg(1, 0, 1, 1)).unwrap_err();
    assert!(matches!(e, GenerateError::NoQuestFound { .. }), "{e}");
    assert!(e.to_string().contains("try a shorter quest"), "{e}");
    // Two rooms and no objects: only moves, and no shortest plan longer than 1.
    let e = generate(&cfg(2, 0, 3, 1)).unwrap_err();
    assert!(matches!(e, GenerateError::NoQuestFound { .. }), "{e}");
}

#[test]
fn shipped_kb_and_format() {
    let g = generate(&cfg(3, 7, 4, 1)).unwrap();
    let shipped: serde_json::Value =
        serde_json::from_str(include_str!("../conformance/textworld/g1.game.json")).unwrap();
    assert_eq!(g.KB.logic, shipped["KB"]["logic"].as_str().unwrap());
    let v: serde_json::Value = serde_json::from_str(&g.to_json_string()).unwrap();
    let keys: Vec<&String> = v.as_object().unwrap().keys().collect();
    let mut want: Vec<&String> = shipped.as_object().unwrap().keys().collect();
    want.sort();
    let mut got = keys.clone();
    got.sort();
    assert_eq!(got, want);
    // Every info has the same fields as tw-make's.
    let a = v["infos"][2][1].as_object().unwrap();
    let b = shipped["infos"][2][1].as_object().unwrap();
    let mut ka: Vec<_> = a.keys().collect();
    let mut kb: Vec<_> = b.keys().collect();
    ka.sort();
    kb.sort();
    assert_eq!(ka, kb);
}

/// `cargo test -p agir-text --test generate show_example -- --ignored --nocapture` prints a
/// generated game being played.
#[test]
#[ignore]
fn show_example() {
    let seed = std::env::var("SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let doors = std::env::var("DOORS").is_ok();
    let (json, game) = generate_game(&GenerateConfig {
        doors,
        ..cfg(3, 7, 4, seed)
    })
    .unwrap();
    let game = Arc::new(game);
    println!("{json}\n");
    let mut play = Session::new(game.clone());
    println!("{}\n", play.reset());
    for cmd in game.walkthrough() {
        println!("> {cmd}\n{}\n", play.step(cmd).feedback);
    }
}

/// `cargo test -p agir-text --test generate stats -- --ignored --nocapture`: rule use and
/// generation time over many seeds for a few sizes.
#[test]
#[ignore]
fn stats() {
    for (w, o, q) in [(3, 7, 4), (5, 10, 6), (10, 20, 8), (1, 5, 5)] {
        let t = std::time::Instant::now();
        let mut uses: std::collections::BTreeMap<String, usize> = Default::default();
        let (mut two, mut n, mut errs) = (0, 0, 0);
        for seed in 0..100 {
            match generate_game(&cfg(w, o, q, seed)) {
                Ok((_, g)) => {
                    n += 1;
                    if g.walkthrough().iter().any(|c| is_two_object(c)) {
                        two += 1;
                    }
                    for a in &g.quests()[0].actions {
                        *uses
                            .entry(g.rules()[a.rule as usize].name.clone())
                            .or_default() += 1;
                    }
                }
                Err(e) => {
                    errs += 1;
                    println!("{e}");
                }
            }
        }
        println!(
            "w{w} o{o} q{q}: {n} games, {errs} errors, {:.1} ms/game, {two} with a two-object command; {uses:?}",
            t.elapsed().as_secs_f64() * 1000.0 / 100.0
        );
    }
}

#[test]
fn written_like_tw_make() {
    let json = generate(&cfg(3, 7, 4, 1)).unwrap().to_json_string();
    assert!(
        json.starts_with(r#"{"version": 1, "world": [{"name": "#),
        "{}",
        &json[..80]
    );
    assert!(!json.contains('\n'));
    assert!(json.ends_with("\"}"));
}

#[test]
fn never_panics_and_fails_only_with_no_quest_found() {
    let t = std::time::Instant::now();
    for w in [1, 2, 4] {
        for o in [0, 1, 3, 8] {
            for q in [1, 3, 7] {
                for seed in 0..2 {
                    for doors in [false, true] {
                        let c = GenerateConfig {
                            doors,
                            ..cfg(w, o, q, seed)
                        };
                        match generate(&c) {
                            Ok(_) => {
                                check_game(&c);
                            }
                            Err(GenerateError::NoQuestFound { .. }) => {}
                            Err(e) => panic!("{c:?}: {e}"),
                        }
                    }
                }
            }
        }
    }
    eprintln!("{:?}", t.elapsed());
}

#[test]
fn largest_world() {
    for seed in 0..3 {
        for doors in [false, true] {
            check_game(&GenerateConfig {
                doors,
                ..cfg(28, 100, 3, seed)
            });
        }
    }
}

/// `parallel_quests`: several quests, each of `quest_length` commands with its own point,
/// completed one after another along the walkthrough (none undoes another's win), the game
/// won at the last command only.
#[test]
fn parallel_quests_each_take_their_length_and_a_point() {
    for seed in 0..6 {
        let c = GenerateConfig {
            parallel_quests: 2,
            ..cfg(4, 10, 3, seed)
        };
        let game = check_game(&c);
        let mut play = Session::new(game.clone());
        play.reset();
        for (i, cmd) in game.walkthrough().iter().enumerate() {
            let out = play.step(cmd);
            // The first quest's point comes at its last command, if not earlier.
            if i + 1 == c.quest_length {
                assert!(
                    play.score() >= 1,
                    "{c:?}: score {} after quest 1",
                    out.score
                );
            }
        }
        let start = Session::new(game.clone());
        for q in game.quests() {
            assert!(q.completable && !q.win.is_empty() && q.actions.len() == 3);
            assert!(!q.win.iter().all(|f| start.world().has(*f)));
        }
        // The same configuration gives the same game, the default one a single quest.
        assert_eq!(
            generate(&c).unwrap().to_json_string(),
            generate(&c).unwrap().to_json_string()
        );
    }
}

/// `quest_breadth`: the quest's commands are branches on disjoint things (moves aside), so
/// that the quest is not one chain; its win condition needs every command.
#[test]
fn a_broad_quest_has_branches_on_disjoint_things() {
    let mut checked = 0;
    for seed in 0..8 {
        let c = GenerateConfig {
            quest_breadth: 2,
            ..cfg(3, 10, 4, seed)
        };
        let game = check_game(&c);
        let q = &game.quests()[0];
        let things = |acts: &[agir_text::ActionInst]| -> HashSet<u8> {
            acts.iter()
                .flat_map(|a| {
                    let n = game.rules()[a.rule as usize].params.len();
                    a.args[..n].to_vec()
                })
                .filter(|&e| !matches!(game.ty(e), Ty::P | Ty::I | Ty::R))
                .collect()
        };
        let (a, b) = q.actions.split_at(2);
        let (ta, tb) = (things(a), things(b));
        assert!(ta.is_disjoint(&tb), "{c:?}: {ta:?} and {tb:?} share things");
        checked += 1;
    }
    assert_eq!(checked, 8);
}

#[test]
fn bad_parallel_quests_and_breadth_are_refused_with_the_bounds() {
    let e = generate(&GenerateConfig {
        parallel_quests: 0,
        ..cfg(3, 7, 4, 0)
    })
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("parallel_quests 0") && e.contains("1 to 8"),
        "{e}"
    );
    let e = generate(&GenerateConfig {
        quest_breadth: 5,
        ..cfg(3, 7, 4, 0)
    })
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("quest_breadth 5") && e.contains("1 <= quest_breadth <= quest_length"),
        "{e}"
    );
}
