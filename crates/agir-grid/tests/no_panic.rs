//! No input makes the grid world panic: arbitrary bytes and structural mutations of shipped
//! MiniGrid traces fed to the trace parser (and every trace that parses replayed), and mutations
//! of their recorded initial states fed to the state loader (and every state that loads stepped
//! with every action). A bad input is an error, never a crash.
//!
//! The JSON mutator is the one of agir-text's `tests/no_panic.rs`.

use std::io::{Read, Write};
use std::sync::OnceLock;

use agir_grid::conformance::{parse, replay, shipped};
use agir_grid::state::InitialState;
use agir_grid::{GridAction, GridEnv};
use proptest::prelude::*;
use proptest::sample::Index;
use serde_json::Value;

/// Traces of four kinds of level: an empty room, a locked door, a pickup target, boxes.
const BASES: [&str; 4] = [
    "MiniGrid-Empty-8x8-v0__seed0.json.gz",
    "MiniGrid-DoorKey-5x5-v0__seed0.json.gz",
    "MiniGrid-KeyCorridorS4R3-v0__seed0.json.gz",
    "MiniGrid-ObstructedMaze-1Q-v0__seed0.json.gz",
];

fn gunzip(bytes: &[u8]) -> String {
    let mut s = String::new();
    flate2::read::GzDecoder::new(bytes)
        .read_to_string(&mut s)
        .unwrap();
    s
}

fn gzip(text: &str) -> Vec<u8> {
    let mut z = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    z.write_all(text.as_bytes()).unwrap();
    z.finish().unwrap()
}

/// The base traces, cut to two episodes of ten steps (mutations then land on the fields of an
/// episode, not on thousands of recorded steps), as JSON text.
fn base_traces() -> &'static [String] {
    static TRACES: OnceLock<Vec<String>> = OnceLock::new();
    TRACES.get_or_init(|| {
        let files = shipped();
        BASES
            .iter()
            .map(|name| {
                let (_, bytes) = files
                    .iter()
                    .find(|(n, _)| n.ends_with(name))
                    .expect("a shipped trace");
                let mut v: Value = serde_json::from_str(&gunzip(bytes)).unwrap();
                let obj = v.as_object_mut().unwrap();
                for k in ["tables", "layout", "policy"] {
                    obj.remove(k);
                }
                let eps = v["episodes"].as_array_mut().unwrap();
                eps.truncate(2);
                for e in eps {
                    e["steps"].as_array_mut().unwrap().truncate(10);
                }
                v.to_string()
            })
            .collect()
    })
}

/// The initial states of the base traces' episodes, as JSON text.
fn base_states() -> &'static [String] {
    static STATES: OnceLock<Vec<String>> = OnceLock::new();
    STATES.get_or_init(|| {
        base_traces()
            .iter()
            .flat_map(|t| {
                let v: Value = serde_json::from_str(t).unwrap();
                v["episodes"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|e| e["initial"].to_string())
                    .collect::<Vec<_>>()
            })
            .collect()
    })
}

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

/// Values to put in a node's place: the document's own short strings (kinds, colours, mission)
/// and values of the wrong shape or at the edge of their range (object encodings among them).
fn pool(doc: &Value) -> Vec<Value> {
    let mut s = Vec::new();
    strings(doc, &mut s);
    s.sort();
    s.dedup();
    let mut out: Vec<Value> = s.into_iter().map(Value::String).collect();
    for x in [
        "",
        "reach_goal",
        "pickup_target",
        "box",
        "key",
        "ball",
        "door",
        "red",
        "grey",
        "\u{e9}",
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
        "2147483647",
        "-2147483648",
        "4294967295",
        "1000001",
        "[1,0,0]",
        "[2,5,0]",
        "[4,0,2]",
        "[5,1,0]",
        "[7,1,0]",
        "[10,0,0]",
        "[255,255,255]",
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

/// Plays a loaded state: a few steps of every action, observing after each.
fn exercise(state: &InitialState) {
    let Ok(world) = state.to_world() else {
        return;
    };
    let _ = InitialState::from_world(&world);
    let v = world.view_size;
    let mut env = GridEnv::from_world(world);
    let mut obs = vec![0u8; v * v * 3];
    env.observe(&mut obs);
    for _ in 0..3 {
        for a in GridAction::ALL {
            env.step_action(a, &mut obs);
        }
    }
    let _ = InitialState::from_world(env.world());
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
    fn arbitrary_bytes_do_not_panic_the_trace_parser(
        gz in any::<bool>(),
        bytes in proptest::collection::vec(any::<u8>(), 0..512),
    ) {
        let bytes = if gz { [&[0x1f, 0x8b][..], &bytes].concat() } else { bytes };
        if let Ok(t) = parse(&bytes, "fuzz") {
            replay(&t);
        }
        if let Ok(s) = serde_json::from_slice::<InitialState>(&bytes) {
            exercise(&s);
        }
    }
}

proptest! {
    #![proptest_config(config(1000))]

    #[test]
    fn mutated_traces_parse_and_replay_or_fail_cleanly(
        base in 0..BASES.len(),
        gz in any::<bool>(),
        edits in proptest::collection::vec(an_edit(), 1..4),
    ) {
        let text = mutated(&base_traces()[base], &edits);
        let bytes = if gz { gzip(&text) } else { text.into_bytes() };
        if let Ok(t) = parse(&bytes, "fuzz") {
            replay(&t);
        }
    }

    #[test]
    fn mutated_states_load_or_fail_cleanly(
        base in 0..2 * BASES.len(),
        edits in proptest::collection::vec(an_edit(), 1..4),
    ) {
        let text = mutated(&base_states()[base], &edits);
        if let Ok(s) = serde_json::from_str::<InitialState>(&text) {
            exercise(&s);
        }
    }
}
