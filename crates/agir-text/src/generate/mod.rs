//! A game generator in the manner of `tw-make custom`: new games from a world size (rooms), a
//! number of objects, a quest length and a seed, written as the same game JSON tw-make writes
//! and played by this crate's engine.
//!
//! How a game is made:
//! 1. **Rooms** grow as a random tree on a grid (each new room next to an earlier one); every
//!    passage is stored in both directions (`north_of`/`south_of`, `east_of`/`west_of`) and is
//!    `free` both ways, unless [`GenerateConfig::doors`] puts a door on it (`link` facts both
//!    ways; `free` only while the door is open).
//! 2. **Things** (`nb_objects` of them, counting containers `c`, supporters `s`, keys `k`, food
//!    `f` and other objects `o`, as TextWorld does): containers and supporters stand in rooms;
//!    each key `match`es one container (or door), which may then be locked; portable things lie on a
//!    room's floor, in the inventory, on a supporter or in a container. Keys are placed first and
//!    only where they can be reached, so no key is shut away behind its own lock.
//! 3. **The quest** is a random walk of `quest_length` state-changing logic actions from the
//!    initial state (no look, examine or inventory; no state visited twice, so nothing is undone).
//!    As in tw-make's quests, which mostly open the world up, the walk favours unlock, open and
//!    take over drop, close and lock, and favours actions that use what the walk has made (the
//!    key just taken, the container just opened); half the walks in a world with a locked
//!    container or door begin with a shortest plan to unlock it (fetch the key, go there,
//!    unlock), when that fits in the quest. The first half of the worlds tried only accept a
//!    walk that ends on a thing rather than a move.
//!    Its win condition is, as in TextWorld, the last action's postconditions, plus every fact the
//!    walk established that still holds at its end (`in(o, I)`, `open(c)`, `at(o, r)`, ...), so
//!    each step matters. A breadth-first search over all state-changing actions then checks that
//!    no plan shorter than `quest_length` wins; walks that can be shortened are thrown away and
//!    another is drawn. The walkthrough is therefore a shortest plan, of exactly `quest_length`
//!    commands. Finally the game is loaded and the walkthrough replayed on a [`Session`]: each
//!    command admissible, the game won at the last command and not before.
//! 4. **Text**: names from house-theme word lists in which no two names share a word; room and
//!    thing descriptions with the Inform substitutions the engine renders; an objective in
//!    TextWorld's style (`Your first objective is to ... Then, ... And then, ... That's it!`).
//!
//! Everything is drawn from one seeded PCG generator and written without hash-map order, so
//! the same [`GenerateConfig`] always gives byte-identical JSON.
//!
//! ```
//! use std::sync::Arc;
//! use agir_text::generate::{generate_game, GenerateConfig};
//! use agir_text::Session;
//!
//! let cfg = GenerateConfig { world_size: 3, nb_objects: 7, quest_length: 4, seed: 1, ..Default::default() };
//! let (json, game) = generate_game(&cfg).unwrap();
//! assert!(json.starts_with("{\"version\": 1, \"world\": [{\"name\": \"at\", "));
//! let game = Arc::new(game);
//! let mut play = Session::new(game.clone());
//! play.reset();
//! for cmd in game.walkthrough() {
//!     assert!(play.admissible_commands().contains(cmd));
//!     play.step(cmd);
//! }
//! assert!(play.won() && play.score() == game.max_score());
//! ```

mod json;
mod names;
mod text;
mod world;

use std::collections::HashSet;
use std::sync::{Arc, OnceLock};

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::Deserialize;
use thiserror::Error;

pub use json::{
    ActionJson, EventJson, FactJson, GameJson, GrammarJson, InfoJson, KbJson, MetadataJson,
    QuestJson, VarJson,
};

use crate::admissible::applicable_actions;
use crate::game::Game;
use crate::logic::{EntityId, Fact, Pred, TemplatePart, Ty, NONE};
use crate::play::Session;
use crate::state::{ground, ActionInst, World};
use world::{Holder, Layout, Lock};

/// The longest quest the generator searches for.
pub const MAX_QUEST_LENGTH: usize = 20;

/// The most quests a game may have.
pub const MAX_PARALLEL_QUESTS: usize = 8;

/// States the shortest-plan check may visit before it gives up on a walk.
const BFS_CAP: usize = 200_000;
/// Worlds tried per game, and walks per world.
const WORLD_TRIES: usize = 40;
const WALK_TRIES: usize = 30;

/// What to generate (the options of `tw-make custom`).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct GenerateConfig {
    /// Number of rooms (`--world-size`), at least 1.
    pub world_size: usize,
    /// Number of things (`--nb-objects`): containers, supporters, keys, food and other
    /// objects together.
    pub nb_objects: usize,
    /// Number of commands of the walkthrough (`--quest-length`), 1 to [`MAX_QUEST_LENGTH`].
    pub quest_length: usize,
    /// The seed: the same configuration always gives the same game.
    pub seed: u64,
    /// Only quests whose walkthrough needs no two-object command: no `lock`/`unlock ... with`,
    /// `insert ... into` or `put ... on`. `take X from C` (and `from S`) is allowed: the
    /// walkthrough writes it as TextWorld does (it is the admissible form), and the game also
    /// carries it out when typed as the one-object `take X`.
    pub one_object_quest: bool,
    /// Put doors on some passages (about 2 in 5), open, closed or locked, whose keys count
    /// among `nb_objects`; the doors themselves come on top of `nb_objects`. Off by default,
    /// like the games g1-g3, which have none.
    pub doors: bool,
    /// Number of quests (`--nb-parallel-quests`), at least 1: each its own walk of
    /// `quest_length` commands and its own win condition and point, drawn one after another
    /// so that a later quest never undoes an earlier one's win; the game is won when all are
    /// completed, in any order.
    pub parallel_quests: usize,
    /// How many independent branches a quest has (`--quest-breadth`), 1 (a chain) to
    /// `quest_length`: the quest's `quest_length` commands are split into this many walks on
    /// disjoint sets of things (moves shared), whose ends the quest's win condition joins, so
    /// the branches can be done in any order or interleaved. (tw-make's branches meet in one
    /// final action; here they meet only in the win condition.)
    pub quest_breadth: usize,
}

impl Default for GenerateConfig {
    /// tw-make's `--world-size 3 --nb-objects 7 --quest-length 4`, seed 0.
    fn default() -> Self {
        GenerateConfig {
            world_size: 3,
            nb_objects: 7,
            quest_length: 4,
            seed: 0,
            one_object_quest: false,
            doors: false,
            parallel_quests: 1,
            quest_breadth: 1,
        }
    }
}

/// Why a game could not be generated.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum GenerateError {
    /// `world_size` is 0.
    #[error("world_size is 0: a game needs at least one room (give world_size >= 1)")]
    NoRooms,
    /// More rooms than the room names.
    #[error("world_size {asked} is more than the {max} rooms the generator can name (give world_size <= {max})")]
    TooManyRooms {
        /// Asked for.
        asked: usize,
        /// The most.
        max: usize,
    },
    /// More things than the word lists can name.
    #[error("nb_objects {asked} is more than the {max} things the generator can name and place (give nb_objects <= {max})")]
    TooManyObjects {
        /// Asked for.
        asked: usize,
        /// The most.
        max: usize,
    },
    /// `quest_length` is 0.
    #[error("quest_length is 0: a quest needs at least one action (give quest_length >= 1)")]
    NoQuest,
    /// `quest_length` is more than [`MAX_QUEST_LENGTH`].
    #[error(
        "quest_length {asked} is more than {max}, the longest quest the generator searches for"
    )]
    QuestTooLong {
        /// Asked for.
        asked: usize,
        /// The most.
        max: usize,
    },
    /// `parallel_quests` is 0 or more than the most.
    #[error("parallel_quests {asked}: a game has 1 to {max} quests")]
    BadParallelQuests {
        /// Asked for.
        asked: usize,
        /// The most.
        max: usize,
    },
    /// `quest_breadth` is 0 or more than the quest's commands.
    #[error("quest_breadth {asked}: a quest of {quest_length} commands has 1 to {quest_length} branches (give 1 <= quest_breadth <= quest_length)")]
    BadBreadth {
        /// Asked for.
        asked: usize,
        /// The quest's length.
        quest_length: usize,
    },
    /// No quest of the length was found in any of the worlds tried.
    #[error("no quest of exactly {quest_length} actions whose walkthrough cannot be shortened was found in {worlds} worlds of {world_size} rooms and {nb_objects} objects{}: {why} (try a shorter quest, more rooms or objects, or another seed)", if *one_object { " (one-object quests only)" } else { "" })]
    NoQuestFound {
        /// The quest length asked for.
        quest_length: usize,
        /// Rooms.
        world_size: usize,
        /// Objects.
        nb_objects: usize,
        /// Whether only one-object quests were allowed.
        one_object: bool,
        /// Worlds tried.
        worlds: usize,
        /// What went wrong most.
        why: String,
    },
    /// The generated game failed its own checks: a bug in the generator.
    #[error("generated game failed its own check (a bug in the generator, please report it with the configuration): {0}")]
    Internal(String),
}

#[derive(Deserialize)]
struct ShippedKb {
    logic: String,
    text_grammars_path: String,
}

#[derive(Deserialize)]
#[allow(non_snake_case)]
struct Shipped {
    KB: ShippedKb,
}

/// The standard `KB` of tw-make's games, taken from the shipped game g1.
fn kb() -> &'static KbJson {
    static KB: OnceLock<KbJson> = OnceLock::new();
    KB.get_or_init(|| {
        let g: Shipped =
            serde_json::from_str(include_str!("../../conformance/textworld/g1.game.json"))
                .expect("the shipped g1 game parses");
        KbJson {
            logic: g.KB.logic,
            text_grammars_path: g.KB.text_grammars_path,
        }
    })
}

fn var(id: &str, ty: &str) -> VarJson {
    VarJson {
        name: id.to_string(),
        ty: ty.to_string(),
    }
}

fn fact_json(name: &str, args: &[(&str, &str)]) -> FactJson {
    FactJson {
        name: name.to_string(),
        arguments: args.iter().map(|(i, t)| var(i, t)).collect(),
    }
}

fn sort_facts(facts: &mut [FactJson]) {
    facts.sort_by(|a, b| {
        (
            a.name.as_str(),
            a.arguments
                .iter()
                .map(|v| v.name.as_str())
                .collect::<Vec<_>>(),
        )
            .cmp(&(
                b.name.as_str(),
                b.arguments
                    .iter()
                    .map(|v| v.name.as_str())
                    .collect::<Vec<_>>(),
            ))
    });
}

/// The initial facts of a layout, sorted by predicate then arguments.
fn world_facts(layout: &Layout) -> Vec<FactJson> {
    let mut out = Vec::new();
    let room = |r: usize| layout.rooms[r].id.as_str();
    out.push(fact_json("at", &[("P", "P"), (room(layout.start), "r")]));
    for (i, rm) in layout.rooms.iter().enumerate() {
        for &(d, j, door) in &rm.exits {
            // `d` leads from i to j: j is `d` of i.
            let name = match d {
                world::Dir::North => "north_of",
                world::Dir::South => "south_of",
                world::Dir::East => "east_of",
                world::Dir::West => "west_of",
            };
            out.push(fact_json(name, &[(room(j), "r"), (room(i), "r")]));
            match door {
                Some(k) if layout.things[k].lock != Lock::Open => {}
                _ => out.push(fact_json("free", &[(room(i), "r"), (room(j), "r")])),
            }
            if let Some(k) = door {
                let d = layout.things[k].id.as_str();
                out.push(fact_json(
                    "link",
                    &[(room(i), "r"), (d, "d"), (room(j), "r")],
                ));
            }
        }
    }
    for t in &layout.things {
        let me = (t.id.as_str(), t.ty.name());
        match t.holder {
            Holder::Room(r) => out.push(fact_json("at", &[me, (room(r), "r")])),
            Holder::Inventory => out.push(fact_json("in", &[me, ("I", "I")])),
            Holder::In(c) => out.push(fact_json("in", &[me, (layout.things[c].id.as_str(), "c")])),
            Holder::On(s) => out.push(fact_json("on", &[me, (layout.things[s].id.as_str(), "s")])),
            Holder::Between(..) => {}
        }
        match t.ty {
            Ty::C | Ty::D => {
                let p = match t.lock {
                    Lock::Open => "open",
                    Lock::Closed => "closed",
                    Lock::Locked => "locked",
                };
                out.push(fact_json(p, &[me]));
            }
            Ty::F => out.push(fact_json("edible", &[me])),
            Ty::K => {
                if let Some(c) = t.opens {
                    // A key opens a container or a door: the lock's own type.
                    let lock = &layout.things[c];
                    out.push(fact_json(
                        "match",
                        &[me, (lock.id.as_str(), lock.ty.name())],
                    ));
                }
            }
            _ => {}
        }
    }
    sort_facts(&mut out);
    out
}

fn info(
    id: &str,
    ty: &str,
    name: Option<&str>,
    desc: Option<String>,
    rt: Option<&str>,
) -> InfoJson {
    InfoJson {
        id: id.to_string(),
        ty: ty.to_string(),
        name: name.map(str::to_string),
        noun: name.map(str::to_string),
        adj: None,
        desc,
        room_type: rt.map(str::to_string),
        definite: None,
        indefinite: None,
        synonyms: None,
    }
}

fn infos(rng: &mut Pcg64Mcg, layout: &Layout) -> Vec<(String, InfoJson)> {
    let mut out = vec![
        (
            "P".to_string(),
            info(
                "P",
                "P",
                None,
                None,
                Some(layout.rooms[layout.start].room_type),
            ),
        ),
        ("I".to_string(), info("I", "I", None, None, None)),
    ];
    for (r, rm) in layout.rooms.iter().enumerate() {
        let d = text::room_desc(rng, layout, r);
        out.push((
            rm.id.clone(),
            info(&rm.id, "r", Some(rm.name), Some(d), Some(rm.room_type)),
        ));
    }
    for (i, t) in layout.things.iter().enumerate() {
        let d = text::thing_desc(rng, layout, i);
        out.push((
            t.id.clone(),
            info(&t.id, t.ty.name(), Some(t.name), Some(d), Some(t.room_type)),
        ));
    }
    out
}

fn fact_to_json(game: &Game, f: Fact) -> FactJson {
    FactJson {
        name: f.pred().name().to_string(),
        arguments: (0..f.pred().arity())
            .map(|i| {
                let e = f.arg(i);
                var(&game.entities()[e as usize].id, game.ty(e).name())
            })
            .collect(),
    }
}

fn push_unique(v: &mut Vec<Fact>, f: Fact) {
    if !v.contains(&f) {
        v.push(f);
    }
}

/// The grounded facts of a rule instance: (preconditions, kept preconditions then
/// postconditions).
fn grounded(game: &Game, a: &ActionInst) -> (Vec<Fact>, Vec<Fact>) {
    let r = &game.rules()[a.rule as usize];
    let mut pre = Vec::new();
    let mut post = Vec::new();
    for at in &r.pre {
        // South and east facts in their canonical north/west forms, as TextWorld writes quest
        // actions.
        let f = ground(at, &a.args).canonical();
        push_unique(&mut pre, f);
        if at.kept {
            push_unique(&mut post, f);
        }
    }
    for at in &r.post {
        push_unique(&mut post, ground(at, &a.args).canonical());
    }
    (pre, post)
}

fn template_with_ids(game: &Game, rule: usize, bind: &dyn Fn(&str) -> Option<EntityId>) -> String {
    let r = &game.rules()[rule];
    let mut s = String::new();
    for p in &r.template {
        match p {
            TemplatePart::Text(t) => s.push_str(t),
            TemplatePart::Param(i) => {
                let e = bind(&r.params[*i as usize].0).unwrap_or(NONE);
                s.push('{');
                s.push_str(
                    game.entities()
                        .get(e as usize)
                        .map(|x| x.id.as_str())
                        .unwrap_or("?"),
                );
                s.push('}');
            }
        }
    }
    s
}

fn action_json(game: &Game, a: &ActionInst) -> ActionJson {
    let r = &game.rules()[a.rule as usize];
    let (pre, post) = grounded(game, a);
    let by_name = |n: &str| r.params.iter().position(|(p, _)| p == n).map(|i| a.args[i]);
    ActionJson {
        name: r.name.clone(),
        preconditions: pre.iter().map(|f| fact_to_json(game, *f)).collect(),
        postconditions: post.iter().map(|f| fact_to_json(game, *f)).collect(),
        command_template: Some(template_with_ids(game, a.rule as usize, &by_name)),
        reverse_name: None,
        reverse_command_template: r
            .reverse
            .filter(|&x| x != a.rule as usize)
            .map(|x| template_with_ids(game, x, &by_name)),
    }
}

fn trigger_json(game: &Game, win: &[Fact]) -> ActionJson {
    let pre: Vec<FactJson> = win.iter().map(|f| fact_to_json(game, *f)).collect();
    let mut ents: Vec<EntityId> = win
        .iter()
        .flat_map(|f| (0..f.pred().arity()).map(move |i| f.arg(i)))
        .collect();
    ents.sort_by(|a, b| {
        game.entities()[*a as usize]
            .id
            .cmp(&game.entities()[*b as usize].id)
    });
    ents.dedup();
    let mut post = pre.clone();
    post.push(FactJson {
        name: "event".into(),
        arguments: ents
            .iter()
            .map(|&e| var(&game.entities()[e as usize].id, game.ty(e).name()))
            .collect(),
    });
    ActionJson {
        name: "trigger".into(),
        preconditions: pre,
        postconditions: post,
        command_template: None,
        reverse_name: None,
        reverse_command_template: None,
    }
}

/// Rules a quest (and the shortest-plan search) may use: everything that changes the state.
fn state_changing(name: &str) -> bool {
    !matches!(name, "look" | "inventory") && !name.starts_with("examine")
}

/// Rules whose command names two objects.
fn two_object(name: &str) -> bool {
    matches!(
        name,
        "lock/c" | "unlock/c" | "lock/d" | "unlock/d" | "insert" | "put"
    )
}

fn successors(game: &Game, w: &World, out: &mut Vec<(ActionInst, World)>, one_object: bool) {
    let mut acts = Vec::new();
    applicable_actions(game, w, &mut acts);
    out.clear();
    for a in acts {
        let r = &game.rules()[a.rule as usize];
        if !state_changing(&r.name) || (one_object && two_object(&r.name)) {
            continue;
        }
        let mut n = w.clone();
        n.apply(r, &a.args);
        out.push((a, n));
    }
}

/// What a walk may not do: remove a fact of `protect` (an earlier quest's or branch's win),
/// or use a thing of `avoid` (things an earlier branch of the same quest used).
#[derive(Default)]
struct Bounds {
    protect: Vec<Fact>,
    avoid: Vec<EntityId>,
}

impl Bounds {
    fn allows(&self, game: &Game, a: &ActionInst, next: &World) -> bool {
        let r = &game.rules()[a.rule as usize];
        self.protect.iter().all(|f| next.has(*f))
            && (0..r.params.len()).all(|i| !self.avoid.contains(&a.args[i]))
    }
}

/// The things an action uses (not the player, the inventory or rooms).
fn things_of<'g>(game: &'g Game, a: &ActionInst) -> impl Iterator<Item = EntityId> + 'g {
    let n = game.rules()[a.rule as usize].params.len();
    let a = *a;
    (0..n)
        .map(move |i| a.args[i])
        .filter(|&e| !matches!(game.ty(e), Ty::P | Ty::I | Ty::R))
}

/// A random walk of `len` actions from `start` that never revisits a state and stays within
/// `bounds`.
#[allow(clippy::too_many_arguments)]
fn walk(
    rng: &mut Pcg64Mcg,
    game: &Game,
    start: &World,
    len: usize,
    one_object: bool,
    object_last: bool,
    prefix: &[ActionInst],
    bounds: &Bounds,
) -> Option<(Vec<ActionInst>, World)> {
    let mut w = start.clone();
    let mut seen: HashSet<Vec<Fact>> = HashSet::new();
    seen.insert(w.facts().to_vec());
    let mut path = Vec::new();
    for a in prefix {
        w.apply(&game.rules()[a.rule as usize], &a.args);
        if !seen.insert(w.facts().to_vec()) {
            return None;
        }
        path.push(*a);
    }
    let mut next = Vec::new();
    for step in prefix.len()..len {
        successors(game, &w, &mut next, one_object);
        next.retain(|(a, n)| !seen.contains(n.facts()) && bounds.allows(game, a, n));
        if object_last && step + 1 == len {
            next.retain(|(a, _)| !game.rules()[a.rule as usize].name.starts_with("go/"));
        }
        if next.is_empty() {
            return None;
        }
        // Like tw-make's quests, which mostly open things up (unlock, open, take) and whose
        // steps feed each other: such actions, and any that uses what the walk has made so far
        // (a key picked up, a container opened), are drawn more often than undoing kinds
        // (drop, close, lock).
        let player = game.player_entity();
        let weights: Vec<u32> = next
            .iter()
            .map(|(a, _)| {
                let r = &game.rules()[a.rule as usize];
                let base = match r.name.as_str() {
                    "unlock/c" | "unlock/d" => 12,
                    "open/c" | "open/d" => 6,
                    "take" | "take/c" | "take/s" => 4,
                    "eat" => 3,
                    "insert" | "put" => 2,
                    "drop" | "close/c" | "close/d" | "lock/c" | "lock/d" => 1,
                    _ => 2,
                };
                let chained = r.pre.iter().any(|at| {
                    let f = ground(at, &a.args);
                    !(f.pred() == Pred::At && f.arg(0) == player)
                        && w.has(f)
                        && !game.initial.has(f)
                });
                if chained {
                    base + 6
                } else {
                    base
                }
            })
            .collect();
        let total: u32 = weights.iter().sum();
        let mut x = rng.random_range(0..total);
        let mut k = 0;
        while x >= weights[k] {
            x -= weights[k];
            k += 1;
        }
        let (a, n) = next.swap_remove(k);
        seen.insert(n.facts().to_vec());
        path.push(a);
        w = n;
    }
    Some((path, w))
}

/// A shortest plan of at most `max_len` actions from the initial state to a state where
/// `goal` holds (breadth-first; `None` if there is none or the search grows too big).
fn plan_to(game: &Game, goal: Fact, max_len: usize) -> Option<Vec<ActionInst>> {
    let mut seen: HashSet<Vec<Fact>> = HashSet::new();
    seen.insert(game.initial.facts().to_vec());
    let mut frontier = vec![(game.initial.clone(), Vec::new())];
    let mut next = Vec::new();
    for _ in 0..max_len {
        let mut layer = Vec::new();
        for (w, path) in &frontier {
            successors(game, w, &mut next, false);
            for (a, n) in next.drain(..) {
                if seen.insert(n.facts().to_vec()) {
                    let mut p: Vec<ActionInst> = path.clone();
                    p.push(a);
                    if n.has(goal) {
                        return Some(p);
                    }
                    layer.push((n, p));
                }
            }
            if seen.len() > BFS_CAP / 4 {
                return None;
            }
        }
        frontier = layer;
    }
    None
}

/// Shortest plans to unlock each locked container or door, as quest openings in the manner of
/// tw-make's key quests (fetch the key, go there, unlock, open, take).
fn unlock_openings(game: &Game, max_len: usize) -> Vec<Vec<ActionInst>> {
    let mut out = Vec::new();
    for f in game.initial.with_pred(Pred::Locked) {
        let closed = Fact::new(Pred::Closed, [f.arg(0), NONE, NONE]);
        if let Some(p) = plan_to(game, closed, max_len) {
            out.push(p);
        }
    }
    out
}

/// The win condition of a walk from `start`: the last action's postconditions, then the facts
/// the walk added that still hold at its end, in fact order.
fn win_facts(game: &Game, path: &[ActionInst], start: &World, end: &World) -> Vec<Fact> {
    let mut win = grounded(game, path.last().expect("a quest has an action")).1;
    for f in end.facts() {
        if !start.has(*f) {
            push_unique(&mut win, f.canonical());
        }
    }
    win
}

/// Whether some plan of fewer than `len` actions reaches `win` (`None`: too many states to
/// tell).
fn has_shorter_plan(game: &Game, win: &[Fact], len: usize) -> Option<bool> {
    let holds = |w: &World| win.iter().all(|f| w.has(*f));
    let mut seen: HashSet<Vec<Fact>> = HashSet::new();
    seen.insert(game.initial.facts().to_vec());
    let mut frontier = vec![game.initial.clone()];
    let mut next = Vec::new();
    for depth in 0..len {
        if frontier.iter().any(holds) {
            return Some(true);
        }
        if depth + 1 == len {
            break;
        }
        let mut layer = Vec::new();
        for w in &frontier {
            successors(game, w, &mut next, false);
            for (_, n) in next.drain(..) {
                if seen.insert(n.facts().to_vec()) {
                    layer.push(n);
                }
            }
            if seen.len() > BFS_CAP {
                return None;
            }
        }
        frontier = layer;
    }
    Some(false)
}

fn check_config(cfg: &GenerateConfig) -> Result<(), GenerateError> {
    if cfg.world_size == 0 {
        return Err(GenerateError::NoRooms);
    }
    if cfg.world_size > names::ROOMS.len() {
        return Err(GenerateError::TooManyRooms {
            asked: cfg.world_size,
            max: names::ROOMS.len(),
        });
    }
    if cfg.nb_objects > world::capacity() {
        return Err(GenerateError::TooManyObjects {
            asked: cfg.nb_objects,
            max: world::capacity(),
        });
    }
    if cfg.quest_length == 0 {
        return Err(GenerateError::NoQuest);
    }
    if cfg.quest_length > MAX_QUEST_LENGTH {
        return Err(GenerateError::QuestTooLong {
            asked: cfg.quest_length,
            max: MAX_QUEST_LENGTH,
        });
    }
    if cfg.parallel_quests == 0 || cfg.parallel_quests > MAX_PARALLEL_QUESTS {
        return Err(GenerateError::BadParallelQuests {
            asked: cfg.parallel_quests,
            max: MAX_PARALLEL_QUESTS,
        });
    }
    if cfg.quest_breadth == 0 || cfg.quest_breadth > cfg.quest_length {
        return Err(GenerateError::BadBreadth {
            asked: cfg.quest_breadth,
            quest_length: cfg.quest_length,
        });
    }
    Ok(())
}

/// Generates a game (see the [module docs](self)).
pub fn generate(cfg: &GenerateConfig) -> Result<GameJson, GenerateError> {
    check_config(cfg)?;
    let mut rng = Pcg64Mcg::seed_from_u64(cfg.seed);
    let (mut no_walk, mut shorter, mut too_big) = (0usize, 0usize, 0usize);
    for world_try in 0..WORLD_TRIES {
        let layout = world::build(&mut rng, cfg.world_size, cfg.nb_objects, cfg.doors);
        let world = world_facts(&layout);
        let infos = infos(&mut rng, &layout);
        let start = layout.rooms[layout.start].id.clone();
        let mut game_json = GameJson {
            version: 1,
            world,
            grammar: GrammarJson::default(),
            quests: vec![QuestJson {
                desc: String::new(),
                reward: 1,
                commands: Vec::new(),
                win_events: vec![EventJson {
                    commands: Vec::new(),
                    actions: Vec::new(),
                    condition: ActionJson {
                        name: "trigger".into(),
                        preconditions: vec![fact_json("at", &[("P", "P"), (&start, "r")])],
                        postconditions: Vec::new(),
                        command_template: None,
                        reverse_name: None,
                        reverse_command_template: None,
                    },
                }],
                fail_events: Vec::new(),
                optional: false,
                repeatable: false,
            }],
            infos,
            KB: kb().clone(),
            metadata: MetadataJson {
                walkthrough: Vec::new(),
                uuid: format!(
                    "tw-agir-w{}-o{}-q{}-s{}{}{}{}{}",
                    cfg.world_size,
                    cfg.nb_objects,
                    cfg.quest_length,
                    cfg.seed,
                    if cfg.one_object_quest { "-1obj" } else { "" },
                    if cfg.doors { "-doors" } else { "" },
                    match cfg.parallel_quests {
                        1 => String::new(),
                        n => format!("-p{n}"),
                    },
                    match cfg.quest_breadth {
                        1 => String::new(),
                        n => format!("-b{n}"),
                    }
                ),
            },
            objective: String::new(),
        };
        let game = Game::from_json_str(&game_json.to_json_string())
            .map_err(|e| GenerateError::Internal(format!("the world does not load: {e}")))?;
        // Quests that end on a thing (not a move) first, as tw-make's do; moves later.
        let object_last = world_try < WORLD_TRIES / 2;
        let openings = if cfg.one_object_quest {
            Vec::new()
        } else {
            unlock_openings(&game, cfg.quest_length)
        };
        for _ in 0..WALK_TRIES {
            // Half the walks start with a way to unlock something, when there is one.
            let opening: &[ActionInst] = if !openings.is_empty() && rng.random_bool(0.5) {
                &openings[rng.random_range(0..openings.len())]
            } else {
                &[]
            };
            match draw_quests(&mut rng, &game, cfg, object_last, opening) {
                Ok(quests) => {
                    finish(&mut rng, &mut game_json, &game, &quests);
                    verify(&game_json)?;
                    return Ok(game_json);
                }
                Err(Miss::NoWalk) => no_walk += 1,
                Err(Miss::Shorter) => shorter += 1,
                Err(Miss::TooBig) => too_big += 1,
            }
        }
    }
    let why = if too_big > 0 && too_big >= shorter {
        format!(
            "the check that no shorter plan exists met more than {BFS_CAP} states {too_big} times"
        )
    } else if no_walk >= shorter {
        "the worlds have too few things to do for that many actions without undoing one".to_string()
    } else {
        format!("all {shorter} quests drawn could be done in fewer actions")
    };
    Err(GenerateError::NoQuestFound {
        quest_length: cfg.quest_length,
        world_size: cfg.world_size,
        nb_objects: cfg.nb_objects,
        one_object: cfg.one_object_quest,
        worlds: WORLD_TRIES,
        why,
    })
}

/// Why a draw of the quests failed.
enum Miss {
    /// A walk found no new state to go to.
    NoWalk,
    /// A quest can be won in fewer commands than its length.
    Shorter,
    /// The shortest-plan check met too many states.
    TooBig,
}

/// A quest drawn: its actions and its win condition.
type Drawn = (Vec<ActionInst>, Vec<Fact>);

/// The lengths of a quest's branches: `len` commands split as evenly as possible.
fn branch_lengths(len: usize, breadth: usize) -> impl Iterator<Item = usize> {
    (0..breadth).map(move |b| len / breadth + usize::from(b < len % breadth))
}

/// Draws the game's quests, one after another: each quest's branches are walks on disjoint
/// things, each from where the last ended, none undoing an earlier branch's or quest's win;
/// a quest's win condition joins its branches' and must need all its commands.
fn draw_quests(
    rng: &mut Pcg64Mcg,
    game: &Game,
    cfg: &GenerateConfig,
    object_last: bool,
    opening: &[ActionInst],
) -> Result<Vec<Drawn>, Miss> {
    let mut quests = Vec::new();
    let mut w = game.initial.clone();
    let mut protect: Vec<Fact> = Vec::new();
    for q in 0..cfg.parallel_quests {
        let (mut path, mut win, mut avoid) = (Vec::new(), Vec::new(), Vec::new());
        for (b, len) in branch_lengths(cfg.quest_length, cfg.quest_breadth).enumerate() {
            let prefix = if q == 0 && b == 0 && opening.len() <= len {
                opening
            } else {
                &[]
            };
            let bounds = Bounds {
                protect: protect.clone(),
                avoid: avoid.clone(),
            };
            let (p, end) = walk(
                rng,
                game,
                &w,
                len,
                cfg.one_object_quest,
                object_last,
                prefix,
                &bounds,
            )
            .ok_or(Miss::NoWalk)?;
            let branch_win = win_facts(game, &p, &w, &end);
            for f in &branch_win {
                push_unique(&mut win, *f);
                push_unique(&mut protect, *f);
            }
            avoid.extend(p.iter().flat_map(|a| things_of(game, a)));
            path.extend(p);
            w = end;
        }
        match has_shorter_plan(game, &win, cfg.quest_length) {
            Some(false) => {}
            Some(true) => return Err(Miss::Shorter),
            None => return Err(Miss::TooBig),
        }
        quests.push((path, win));
    }
    Ok(quests)
}

/// Writes the quests, walkthrough and objective into the game.
fn finish(rng: &mut Pcg64Mcg, g: &mut GameJson, game: &Game, quests: &[Drawn]) {
    let all: Vec<ActionInst> = quests.iter().flat_map(|q| q.0.iter().copied()).collect();
    let commands: Vec<String> = all.iter().map(|a| game.action_command(a)).collect();
    let steps: Vec<String> = all
        .iter()
        .map(|a| {
            let r = &game.rules()[a.rule as usize];
            let role = |n: &str| -> String {
                if n == "dir" {
                    return r.name.trim_start_matches("go/").to_string();
                }
                // `o` also names keys and food bound to an `o` placeholder; `f` only food.
                r.params
                    .iter()
                    .position(|(p, _)| p == n)
                    .map(|i| game.name(a.args[i]).to_string())
                    .unwrap_or_default()
            };
            text::step_phrase(rng, &r.name, &role)
        })
        .collect();
    let objective = text::objective(rng, &steps);
    let template = g.quests[0].clone();
    g.quests.clear();
    let mut first = 0;
    for (path, win) in quests {
        let mut q = template.clone();
        let range = first..first + path.len();
        first = range.end;
        q.desc = if quests.len() == 1 {
            objective.clone()
        } else {
            text::objective(rng, &steps[range.clone()])
        };
        q.commands = commands[range].to_vec();
        let ev = &mut q.win_events[0];
        ev.commands = q.commands.clone();
        ev.actions = path.iter().map(|a| action_json(game, a)).collect();
        ev.condition = trigger_json(game, win);
        g.quests.push(q);
    }
    g.metadata.walkthrough = commands;
    g.objective = objective;
}

/// Loads the game and replays its walkthrough: every command admissible when played, the game
/// won at the last command and not before.
fn verify(g: &GameJson) -> Result<Game, GenerateError> {
    let game = Game::from_json_str(&g.to_json_string())
        .map_err(|e| GenerateError::Internal(format!("the game does not load: {e}")))?;
    let game = Arc::new(game);
    let mut play = Session::new(game.clone());
    play.reset();
    let n = game.walkthrough().len();
    for (i, cmd) in game.walkthrough().iter().enumerate() {
        if !play.admissible_commands().contains(cmd) {
            return Err(GenerateError::Internal(format!(
                "walkthrough command {} `{cmd}` is not admissible",
                i + 1
            )));
        }
        let out = play.step(cmd);
        if out.logic_action.is_none() {
            return Err(GenerateError::Internal(format!(
                "walkthrough command {} `{cmd}` did nothing: {}",
                i + 1,
                out.feedback
            )));
        }
        if out.won != (i + 1 == n) {
            return Err(GenerateError::Internal(format!(
                "the game is {} after walkthrough command {} of {n}",
                if out.won { "won" } else { "not won" },
                i + 1
            )));
        }
    }
    if play.score() != game.max_score() {
        return Err(GenerateError::Internal(
            "the walkthrough does not reach the max score".into(),
        ));
    }
    Ok(Arc::try_unwrap(game).unwrap_or_else(|g| (*g).clone()))
}

/// Generates a game and loads it: its JSON text and the [`Game`].
pub fn generate_game(cfg: &GenerateConfig) -> Result<(String, Game), GenerateError> {
    let g = generate(cfg)?;
    let json = g.to_json_string();
    let game = Game::from_json_str(&json)
        .map_err(|e| GenerateError::Internal(format!("the game does not load: {e}")))?;
    Ok((json, game))
}
