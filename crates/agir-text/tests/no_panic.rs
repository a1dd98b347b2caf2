//! No input makes the engine panic: arbitrary bytes and structural mutations of the shipped game
//! JSONs fed to the game and vocabulary loaders (and every game that loads then played a few
//! turns), and arbitrary commands stepped in a session. A bad input is an error, never a crash.

use std::sync::Arc;

use agir_text::{Game, Session, Vocabulary};
use proptest::prelude::*;
use proptest::sample::Index;
use serde_json::Value;

const GAMES: [&str; 7] = [
    include_str!("../conformance/textworld/g1.game.json"),
    include_str!("../conformance/textworld/g2.game.json"),
    include_str!("../conformance/textworld/g3.game.json"),
    include_str!("../conformance/textworld/g4.game.json"),
    include_str!("../conformance/textworld/g5.game.json"),
    // tw-cooking, and tw-cooking with `--drop`'s limited inventory.
    include_str!("../conformance/textworld-cooking/cook2-1.game.json"),
    include_str!("../conformance/textworld-cooking/cook3-2.game.json"),
];

/// One structural edit of a JSON document, at a node chosen by its pre-order index.
#[derive(Clone, Debug)]
enum Op {
    /// Put a value of the pool in the node's place.
    Replace(Index),
    /// Take the node out of its array or object.
    Remove,
    /// Insert a copy of the node beside it (arrays) or under a new key (objects).
    Duplicate,
    /// Empty an array, object or string; zero a number.
    Clear,
    /// Insert a pool string into a string node, at a character position.
    Splice(Index, Index),
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        3 => any::<Index>().prop_map(Op::Replace),
        2 => Just(Op::Remove),
        1 => Just(Op::Duplicate),
        1 => Just(Op::Clear),
        2 => (any::<Index>(), any::<Index>()).prop_map(|(a, b)| Op::Splice(a, b)),
    ]
}

fn strings(v: &Value, out: &mut Vec<String>) {
    match v {
        Value::String(s) if s.len() < 200 => out.push(s.clone()),
        Value::Array(a) => a.iter().for_each(|x| strings(x, out)),
        Value::Object(m) => m.values().for_each(|x| strings(x, out)),
        _ => {}
    }
}

/// Values to put in a node's place: the document's own short strings (entity ids, predicate and
/// rule names, types) and values of the wrong shape or at the edge of their range.
fn pool(doc: &Value) -> Vec<Value> {
    let mut s = Vec::new();
    strings(doc, &mut s);
    s.sort();
    s.dedup();
    let mut out: Vec<Value> = s.into_iter().map(Value::String).collect();
    for x in [
        "",
        "P",
        "I",
        "r",
        "at",
        "[",
        "]",
        "[if",
        "[end if]",
        "[otherwise]",
        "{",
        "}",
        "::",
        "->",
        "\u{e9}",
        "\u{1F600}",
    ] {
        out.push(Value::String(x.into()));
    }
    for n in [
        "0",
        "-1",
        "1",
        "255",
        "256",
        "65536",
        "9223372036854775807",
        "-9223372036854775808",
        "18446744073709551615",
        "1e300",
        "0.5",
        "null",
        "true",
        "[]",
        "{}",
        "[[]]",
    ] {
        out.push(serde_json::from_str(n).unwrap());
    }
    out
}

fn clear(v: &mut Value) {
    match v {
        Value::Array(a) => a.clear(),
        Value::Object(m) => m.clear(),
        Value::String(s) => s.clear(),
        Value::Number(_) => *v = Value::from(0),
        _ => {}
    }
}

fn splice(v: &mut Value, at: Index, what: &Value) {
    if let (Value::String(s), Value::String(w)) = (v, what) {
        let positions: Vec<usize> = s
            .char_indices()
            .map(|(i, _)| i)
            .chain(std::iter::once(s.len()))
            .collect();
        s.insert_str(positions[at.index(positions.len())], w);
    }
}

/// Applies `op` to a node reached by walking down from `v`, a child chosen by each index of
/// `path` in turn (stopping early at a leaf). Walking down by levels, rather than picking a node
/// among all of them, reaches small sections (the player's `at` fact, a quest's reward) as often
/// as the large ones.
fn edit(v: &mut Value, path: &[Index], op: &Op, pool: &[Value]) {
    let pick = |i: &Index| pool[i.index(pool.len())].clone();
    let Some((choice, rest)) = path.split_first() else {
        match op {
            Op::Replace(p) => *v = pick(p),
            Op::Clear => clear(v),
            Op::Splice(at, p) => splice(v, *at, &pick(p)),
            Op::Remove | Op::Duplicate => {}
        }
        return;
    };
    let descend = |child: &Value| {
        !rest.is_empty()
            && match child {
                Value::Array(a) => !a.is_empty(),
                Value::Object(m) => !m.is_empty(),
                _ => false,
            }
    };
    match v {
        Value::Array(items) if !items.is_empty() => {
            let i = choice.index(items.len());
            if descend(&items[i]) {
                return edit(&mut items[i], rest, op, pool);
            }
            match op {
                Op::Remove => {
                    items.remove(i);
                }
                Op::Duplicate => {
                    let c = items[i].clone();
                    items.insert(i, c);
                }
                _ => edit(&mut items[i], &[], op, pool),
            }
        }
        Value::Object(map) if !map.is_empty() => {
            let Some(k) = map.keys().nth(choice.index(map.len())).cloned() else {
                return;
            };
            let Some(child) = map.get_mut(&k) else {
                return;
            };
            if descend(child) {
                return edit(child, rest, op, pool);
            }
            match op {
                Op::Remove => {
                    map.remove(&k);
                }
                Op::Duplicate => {
                    let c = child.clone();
                    map.insert(format!("{k}2"), c);
                }
                _ => edit(child, &[], op, pool),
            }
        }
        _ => edit(v, &[], op, pool),
    }
}

/// One edit: the path down to its node, and what to do there.
fn an_edit() -> impl Strategy<Value = (Vec<Index>, Op)> {
    (proptest::collection::vec(any::<Index>(), 0..10), op())
}

/// `doc` with the edits applied, as JSON text.
fn mutated(doc: &str, edits: &[(Vec<Index>, Op)]) -> String {
    let mut v: Value = serde_json::from_str(doc).unwrap();
    let pool = pool(&v);
    for (path, op) in edits {
        edit(&mut v, path, op, &pool);
    }
    v.to_string()
}

/// Plays a loaded game a little: the opening, its texts, the start of the walkthrough and a few
/// admissible commands, and the end-of-game meta-commands.
fn exercise(game: Game) {
    let game = Arc::new(game);
    let _ = (game.command_templates(), game.verbs(), game.max_score());
    let mut s = Session::new(game.clone());
    s.reset();
    let _ = (
        s.description(),
        s.inventory(),
        s.facts(),
        s.policy_commands(),
    );
    for cmd in game.walkthrough().iter().take(6) {
        s.step(cmd);
    }
    for _ in 0..3 {
        let Some(cmd) = s.admissible_commands().into_iter().next() else {
            break;
        };
        s.step(&cmd);
    }
    for cmd in ["save", "undo", "restore", "look", "restart", "quit", "look"] {
        s.step(cmd);
    }
}

fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        // Panics found here become unit tests beside the fix; no regression files.
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config(512))]

    #[test]
    fn arbitrary_bytes_do_not_panic_the_loaders(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
        let text = String::from_utf8_lossy(&bytes);
        if let Ok(g) = Game::from_json_str(&text) {
            exercise(g);
        }
        let _ = Vocabulary::for_game_json(&text);
        let _ = Vocabulary::from_json_str(&text);
    }

    #[test]
    fn byte_edits_of_a_game_do_not_panic_the_loaders(
        game in 0..GAMES.len(),
        edits in proptest::collection::vec((any::<Index>(), any::<u8>()), 1..8),
    ) {
        let mut bytes = GAMES[game].as_bytes().to_vec();
        for (at, b) in edits {
            let i = at.index(bytes.len());
            bytes[i] = b;
        }
        let text = String::from_utf8_lossy(&bytes);
        if let Ok(g) = Game::from_json_str(&text) {
            exercise(g);
        }
        let _ = Vocabulary::for_game_json(&text);
    }
}

proptest! {
    #![proptest_config(config(1500))]

    #[test]
    fn mutated_games_load_or_fail_cleanly(
        game in 0..GAMES.len(),
        edits in proptest::collection::vec(an_edit(), 1..4),
    ) {
        let text = mutated(GAMES[game], &edits);
        if let Ok(g) = Game::from_json_str(&text) {
            exercise(g);
        }
        let _ = Vocabulary::for_game_json(&text);
    }

    #[test]
    fn mutated_vocabularies_load_or_fail_cleanly(
        edits in proptest::collection::vec(an_edit(), 1..4),
    ) {
        let mut v = Vocabulary::for_game_json(GAMES[0]).unwrap();
        v.add_text("chest locker").unwrap();
        // What `save` writes: the words in id order.
        let words: Vec<&str> = (0..v.len()).filter_map(|i| v.word(i as u16)).collect();
        let saved = serde_json::to_string(&words).unwrap();
        prop_assert!(Vocabulary::from_json_str(&saved).unwrap() == v);
        let text = mutated(&saved, &edits);
        if let Ok(v) = Vocabulary::from_json_str(&text) {
            let mut out = [0u16; 16];
            v.encode_into("You take the chest from the locker.", &mut out);
            let _ = v.word(u16::MAX);
            let mut merged = Vocabulary::new();
            let _ = merged.merge(&v);
        }
    }
}

fn word() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => prop::sample::select(vec![
            "take", "drop", "open", "close", "lock", "unlock", "put", "insert", "eat", "examine",
            "x", "look", "l", "at", "i", "inventory", "go", "north", "south", "east", "west", "n",
            "s", "e", "w", "from", "with", "on", "into", "in", "the", "pick", "up", "wait", "z",
            "save", "restore", "restart", "undo", "quit", "q", "key", "locker", "box", "door",
            "chest", "fly", "larva", "type", "latchkey", "bread", "whisk", "all", "it", "and",
            "then", ".", ",", "cook", "slice", "dice", "chop", "cut", "prune", "prepare", "meal",
            "drink", "using", "knife", "stove", "oven", "bbq", "red", "potato", "yellow", "bell",
            "pepper", "fridge", "counter", "cookbook", "recipe",
        ]).prop_map(String::from),
        1 => "\\PC{0,12}",
    ]
}

proptest! {
    #![proptest_config(config(400))]

    #[test]
    fn arbitrary_commands_do_not_panic_a_session(
        game in 0..GAMES.len(),
        walk in 0usize..40,
        commands in proptest::collection::vec(proptest::collection::vec(word(), 0..6), 1..12),
    ) {
        let g = Arc::new(Game::from_json_str(GAMES[game]).unwrap());
        let mut s = Session::new(g.clone());
        s.reset();
        for cmd in g.walkthrough().iter().take(walk) {
            s.step(cmd);
        }
        for words in commands {
            let o = s.step(&words.join(" "));
            prop_assert!(o.score == s.score());
            let _ = (s.description(), s.inventory(), s.admissible_commands());
        }
    }
}

const TRACE: &str = include_str!("../conformance/textworld/g1.trace.jsonl");
const PROBES: &[u8] = include_bytes!("../conformance/textworld/g1.probes.json.gz");

proptest! {
    #![proptest_config(config(512))]

    /// The conformance readers of recorded traces and probe files: arbitrary bytes, the
    /// shipped files cut anywhere, and a byte of them changed, are errors or traces, never a
    /// panic.
    #[test]
    fn trace_and_probe_files_of_any_bytes_do_not_panic(
        bytes in proptest::collection::vec(any::<u8>(), 0..512),
        cut in any::<Index>(),
        flip in any::<Index>(),
        byte in any::<u8>(),
    ) {
        use agir_text::conformance::{parse_probes, parse_trace};
        let _ = parse_trace(&String::from_utf8_lossy(&bytes), "fuzz.trace.jsonl");
        let _ = parse_probes(&bytes, "fuzz.probes.json.gz");
        let mut at = cut.index(TRACE.len());
        while !TRACE.is_char_boundary(at) {
            at -= 1;
        }
        let _ = parse_trace(&TRACE[..at], "cut.trace.jsonl");
        let _ = parse_probes(&PROBES[..cut.index(PROBES.len())], "cut.probes.json.gz");
        let mut trace = TRACE.as_bytes().to_vec();
        let i = flip.index(trace.len());
        trace[i] = byte;
        let _ = parse_trace(&String::from_utf8_lossy(&trace), "flipped.trace.jsonl");
        let mut probes = PROBES.to_vec();
        let i = flip.index(probes.len());
        probes[i] = byte;
        let _ = parse_probes(&probes, "flipped.probes.json.gz");
    }
}
