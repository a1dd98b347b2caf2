//! The engine's public API: loading (and refusing) games, the game's command spaces, parsing,
//! stepping, cloning.

use std::sync::Arc;

use agir_text::{Game, GameError, Session};

const G1: &str = include_str!("../conformance/textworld/g1.game.json");
const G3: &str = include_str!("../conformance/textworld/g3.game.json");

fn meta(name: &str) -> serde_json::Value {
    let path = format!(
        "{}/conformance/textworld/{name}.meta.json",
        env!("CARGO_MANIFEST_DIR")
    );
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn strings(v: &serde_json::Value) -> Vec<String> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap().to_string())
        .collect()
}

#[test]
fn command_spaces_are_textworlds() {
    for name in ["g1", "g2", "g3"] {
        let path = format!(
            "{}/conformance/textworld/{name}.game.json",
            env!("CARGO_MANIFEST_DIR")
        );
        let game = Game::load(&path).unwrap();
        let m = meta(name);
        assert_eq!(
            game.possible_admissible_commands(),
            strings(&m["possible_admissible_commands"]),
            "{name}"
        );
        assert_eq!(
            game.command_templates(),
            strings(&m["command_templates"]),
            "{name}"
        );
        assert_eq!(game.verbs(), strings(&m["verbs"]), "{name}");
        assert_eq!(
            game.walkthrough(),
            strings(&m["walkthrough"]).as_slice(),
            "{name}"
        );
        assert_eq!(game.objective(), m["objective"].as_str().unwrap(), "{name}");
        let mut entities: Vec<String> =
            game.objects_names().iter().map(|s| s.to_string()).collect();
        entities.extend(["north", "south", "east", "west"].map(String::from));
        assert_eq!(entities, strings(&m["entities"]), "{name}");
    }
}

#[test]
fn bad_games_are_refused_with_the_reason() {
    let e = Game::from_json_str("{\"hello\": 1}").unwrap_err();
    assert!(
        matches!(e, GameError::Json(_)) && e.to_string().contains("tw-make"),
        "{e}"
    );

    let unknown = G1.replacen("\"name\": \"o_1\"", "\"name\": \"o_9\"", 1);
    let e = Game::from_json_str(&unknown).unwrap_err().to_string();
    assert!(e.contains("`o_9`") && e.contains("infos"), "{e}");

    let rule = G1.replacen(
        "eat :: in(f, I) -> eaten(f);",
        "eat :: in(f, I) -> eaten(f) & edible(f);",
        1,
    );
    assert_ne!(rule, G1);
    let e = Game::from_json_str(&rule).unwrap_err().to_string();
    assert!(
        e.contains("does not implement") && e.contains("eat :: in(f, I) -> eaten(f) & edible(f)"),
        "{e}"
    );

    let text = G1.replacen("[if open]", "[if lit]", 1);
    let e = Game::from_json_str(&text).unwrap_err().to_string();
    assert!(
        e.contains("unsupported text substitution `[if lit]`"),
        "{e}"
    );

    let e = Game::load("/nonexistent/game.json")
        .unwrap_err()
        .to_string();
    assert!(e.contains("cannot read /nonexistent/game.json"), "{e}");
}

/// G1 with its JSON edited by `f`.
fn g1_with(f: impl FnOnce(&mut serde_json::Value)) -> String {
    let mut v: serde_json::Value = serde_json::from_str(G1).unwrap();
    f(&mut v);
    v.to_string()
}

#[test]
fn a_game_must_put_the_player_in_one_room() {
    // No facts at all: the session would have no room to describe (this used to panic in reset).
    let e = Game::from_json_str(&g1_with(|v| v["world"] = serde_json::json!([]))).unwrap_err();
    assert!(matches!(e, GameError::NoPlayerRoom { .. }), "{e}");
    let e = e.to_string();
    assert!(
        e.contains("no `at(P, r)` fact") && e.contains("exactly one"),
        "{e}"
    );

    // The player's fact removed, the others kept.
    let no_player = g1_with(|v| {
        let world = v["world"].as_array_mut().unwrap();
        world.retain(|f| !(f["name"] == "at" && f["arguments"][0]["name"] == "P"));
    });
    let e = Game::from_json_str(&no_player).unwrap_err();
    assert!(matches!(e, GameError::NoPlayerRoom { .. }), "{e}");

    // The player in a container, and in two rooms.
    let moved = |to: &'static str| {
        move |v: &mut serde_json::Value| {
            for f in v["world"].as_array_mut().unwrap() {
                if f["name"] == "at" && f["arguments"][0]["name"] == "P" {
                    f["arguments"][1]["name"] = to.into();
                }
            }
        }
    };
    let e = Game::from_json_str(&g1_with(moved("c_0")))
        .unwrap_err()
        .to_string();
    assert!(e.contains("it has only at(P, c_0), not in a room"), "{e}");
    let two = g1_with(|v| {
        let world = v["world"].as_array_mut().unwrap();
        let mut f = world
            .iter()
            .find(|f| f["name"] == "at" && f["arguments"][0]["name"] == "P")
            .unwrap()
            .clone();
        f["arguments"][1]["name"] = if f["arguments"][1]["name"] == "r_0" {
            "r_2".into()
        } else {
            "r_0".into()
        };
        world.push(f);
    });
    let e = Game::from_json_str(&two).unwrap_err();
    assert!(
        matches!(e, GameError::PlayerInSeveralPlaces { ref facts } if facts.len() == 2),
        "{e}"
    );
}

#[test]
fn rewards_that_would_overflow_the_score_are_refused() {
    // Two quests worth i64::MAX each: the score would overflow when both are done.
    let huge = g1_with(|v| {
        v["quests"][0]["reward"] = i64::MAX.into();
        let q = v["quests"][0].clone();
        v["quests"].as_array_mut().unwrap().push(q);
    });
    let e = Game::from_json_str(&huge).unwrap_err().to_string();
    assert!(e.contains("rewards") && e.contains("small `reward`"), "{e}");
    let fine = g1_with(|v| v["quests"][0]["reward"] = (-5).into());
    assert_eq!(Game::from_json_str(&fine).unwrap().max_score(), -5);
}

#[test]
fn deeply_nested_texts_are_refused_not_a_stack_overflow() {
    let n = 100_000;
    let deep = "[if c_0 is open]".repeat(n) + &"[end if]".repeat(n);
    let text = g1_with(|v| {
        for info in v["infos"].as_array_mut().unwrap() {
            if info[0] == "r_0" {
                info[1]["desc"] = deep.clone().into();
            }
        }
    });
    let e = Game::from_json_str(&text).unwrap_err();
    assert!(matches!(e, GameError::TextTooDeep { .. }), "{e}");
    assert!(e.to_string().contains("entity `r_0`"), "{e}");
}

#[test]
fn the_walkthrough_wins_and_the_game_then_waits_for_an_answer() {
    let game = Arc::new(Game::from_json_str(G3).unwrap());
    let mut s = Session::new(game.clone());
    s.reset();
    let n = game.walkthrough().len();
    for (i, cmd) in game.walkthrough().iter().enumerate() {
        let o = s.step(cmd);
        assert!(
            o.turn_taken && o.logic_action.is_some(),
            "{cmd}: {}",
            o.feedback
        );
        assert_eq!(o.intermediate_reward, 1, "{cmd}");
        assert_eq!(o.won, i + 1 == n);
        assert_eq!(s.policy_commands().len(), n - i - 1);
    }
    assert_eq!((s.score(), s.moves(), s.turns()), (1, 4, 5));
    let o = s.step("look");
    assert!(
        o.done
            && !o.turn_taken
            && o.feedback
                .starts_with("Please give one of the answers above.")
    );
}

#[test]
fn parser_errors_take_no_turn_and_failed_actions_do() {
    let game = Arc::new(Game::from_json_str(G1).unwrap());
    let mut s = Session::new(game);
    s.reset();
    let o = s.step("dance");
    assert_eq!(
        (o.feedback.as_str(), o.turn_taken),
        ("That's not a verb I recognise.", false)
    );
    let o = s.step("");
    assert_eq!(o.feedback, "I beg your pardon?");
    let o = s.step("open locker"); // in another room
    assert_eq!(
        (o.feedback.as_str(), o.turn_taken),
        ("You can't see any such thing.", false)
    );
    assert_eq!(s.turns(), 1);
    let o = s.step("go north");
    assert_eq!(
        (o.feedback.as_str(), o.turn_taken),
        ("You can't go that way.", true)
    );
    assert!(o.logic_action.is_none());
    assert_eq!((s.turns(), s.moves()), (2, 0));
}

#[test]
fn names_sharing_words_are_read_like_inform() {
    // g3: "type X box" (in the room) and "type X latchkey" (locked in the chest).
    let game = Arc::new(Game::from_json_str(G3).unwrap());
    let mut s = Session::new(game);
    s.reset();
    assert_eq!(
        s.step("examine type X latchkey").feedback,
        "I only understood you as far as wanting to examine the type X box."
    );
    assert_eq!(
        s.step("insert type X latchkey into chest").feedback,
        "I didn't understand that sentence."
    );
    assert!(s
        .step("examine TYPE x BOX")
        .feedback
        .starts_with("The type X box looks strong"));
}

#[test]
fn pre_parsed_commands_step_like_text_and_clones_are_independent() {
    let game = Arc::new(Game::from_json_str(G1).unwrap());
    let mut a = Session::new(game.clone());
    a.reset();
    let take = game.parse("take key");
    let mut b = a.clone();
    let ob = b.step_parsed(&take);
    let oa = a.clone().step("take key");
    assert_eq!(oa, ob);
    assert_eq!(ob.feedback, "You pick up the key from the ground.");
    assert!(a.facts().contains(&"at(k_2, r_1)".to_string()));
    assert!(b.facts().contains(&"in(k_2, I)".to_string()));
    assert_eq!(b.inventory(), "You are carrying: a key and a passkey.");
    assert_eq!(
        game.action_string(&ob.logic_action.unwrap()),
        "take(P, r_1, k_2, I)"
    );
}

/// A session of G3 with its walkthrough played to the win.
fn won_g3() -> (Arc<Game>, Session) {
    let game = Arc::new(Game::from_json_str(G3).unwrap());
    let mut s = Session::new(game.clone());
    s.reset();
    for cmd in game.walkthrough() {
        s.step(cmd);
    }
    assert!(s.won());
    (game, s)
}

#[test]
fn restart_after_the_end_starts_the_game_again() {
    let (game, mut s) = won_g3();
    let o = s.step("RESTART");
    assert!(
        !o.done && !o.won && !o.turn_taken && o.reward == -1,
        "{o:?}"
    );
    assert!(o.feedback.contains(game.objective()) && o.feedback.contains("-= "));
    assert_eq!((s.score(), s.moves(), s.turns(), s.won()), (0, 0, 1, false));
    let fresh = Session::new(game.clone());
    assert_eq!(s.facts(), fresh.facts());
    for cmd in game.walkthrough() {
        s.step(cmd);
    }
    assert!(s.won(), "the restarted game can be won again");
}

#[test]
fn undo_after_the_end_takes_back_the_winning_command() {
    let (game, mut s) = won_g3();
    let last = game.walkthrough().last().unwrap().clone();
    let o = s.step("undo");
    assert_eq!(o.feedback, "[Previous turn undone.]");
    assert!(!o.done && !o.won && o.score == 0 && o.reward == -1, "{o:?}");
    assert_eq!((s.score(), s.moves(), s.turns(), s.won()), (0, 3, 4, false));
    assert_eq!(s.policy_commands(), std::slice::from_ref(&last));
    // One level, as in Inform.
    let o = s.step("undo");
    assert!(o.feedback.contains("twice in succession"), "{}", o.feedback);
    assert_eq!(s.moves(), 3);
    let o = s.step(&last);
    assert!(o.won && s.score() == 1);
}

#[test]
fn undo_takes_back_the_last_turn_in_mid_game() {
    let game = Arc::new(Game::from_json_str(G1).unwrap());
    let mut s = Session::new(game.clone());
    s.reset();
    let o = s.step("undo");
    assert_eq!(o.feedback, "You can't \"undo\" what hasn't been done.");
    let start = s.facts();
    s.step("go south");
    assert_ne!(s.facts(), start);
    // A parser error takes no turn: undo still takes back the move before it.
    s.step("dance");
    let o = s.step("undo");
    assert!(o.feedback.contains("undone") && !o.turn_taken);
    assert_eq!(s.facts(), start);
    assert_eq!((s.moves(), s.turns()), (0, 1));
    assert_eq!(s.description(), Session::new(game).description());
    // `undo` with more words is not the meta-command.
    let o = s.step("undo that");
    assert_eq!(o.feedback, "That's not a verb I recognise.");
}

#[test]
fn restore_brings_back_what_save_kept_or_says_there_is_none() {
    let (game, mut s) = won_g3();
    // Nothing saved: said plainly, and the final question asked again.
    let o = s.step("restore");
    assert!(
        o.feedback.starts_with("There is no saved game to restore")
            && o.feedback.ends_with("UNDO the last command?")
            && o.done,
        "{}",
        o.feedback
    );
    assert!(s.won());
    // `save` is not an answer to the final question.
    let o = s.step("save");
    assert!(o
        .feedback
        .starts_with("Please give one of the answers above."));
    assert!(!s.has_saved());

    let mut s = Session::new(game.clone());
    s.reset();
    let walk = game.walkthrough();
    s.step(&walk[0]);
    s.step(&walk[1]);
    let o = s.step("save");
    assert!(o.feedback == "Ok." && !o.turn_taken && s.has_saved());
    let (facts, turns) = (s.facts(), s.turns());
    for cmd in &walk[2..] {
        s.step(cmd);
    }
    assert!(s.won());
    let o = s.step("restore");
    assert!(o.feedback.starts_with("Ok.\n\n-= "), "{}", o.feedback);
    assert!(!o.done && o.reward == -1);
    assert_eq!((s.facts(), s.turns(), s.won()), (facts, turns, false));
    assert!(!s.can_undo(), "no undo past a restore");
    assert!(s.step("undo").feedback.contains("past a restore"));
    // The save survives a restart.
    s.step("restart");
    assert!(s.has_saved() && s.restore());
    for cmd in &walk[2..] {
        s.step(cmd);
    }
    assert!(s.won());
}

#[test]
fn quit_ends_the_session() {
    let (game, mut s) = won_g3();
    let o = s.step("quit");
    assert!(o.done && s.has_quit() && !o.turn_taken);
    let facts = s.facts();
    for cmd in ["look", "restart", "undo", "go north"] {
        let o = s.step(cmd);
        assert!(
            o.done && o.feedback.contains("you quit"),
            "{cmd}: {}",
            o.feedback
        );
    }
    assert_eq!(s.facts(), facts);
    // In mid-game too; a reset starts a new session.
    let mut s = Session::new(game);
    s.reset();
    assert!(s.step("quit").done && s.has_quit());
    s.reset();
    assert!(!s.has_quit() && !s.step("look").done);
}
