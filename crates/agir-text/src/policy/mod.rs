//! The winning policy and its progress as TextWorld tracks them (TextWorld 1.7.0's
//! `GameProgression`, `QuestProgression` and `EventProgression`, reimplemented from their
//! behaviour): each quest's win event keeps its remaining actions as a dependency tree
//! ([`tree`]); after every action (and once at the start, from the initial state) it first
//! tries to shorten its policy by dropping a contiguous block of it when the rest still applies
//! from the new state, and otherwise removes the action from the tree, which pushes the reverse
//! of an action that undid something a quest needs. An action with no reverse that undoes
//! something needed (eating the quest's food) makes the quest unfinishable. A quest, once its
//! win or fail event has triggered, is no longer tracked. The game's policy merges the trees of
//! the quests still open and flattens them.
//!
//! Each update costs a few flattenings of trees of about the quest's length: no search of the
//! state space, so a policy stays as cheap on a 60-room world as on a 3-room one.

mod pysort;
mod tree;

use std::sync::Arc;

use crate::game::Game;
use crate::logic::Fact;
use crate::state::{ActionInst, World};

use tree::{Act, Elem, Tree};

/// The facts a sequence has changed so far, over an unchanged world.
#[derive(Clone, Debug, Default)]
struct Overlay {
    added: Vec<Fact>,
    gone: Vec<Fact>,
}

impl Overlay {
    fn has(&self, world: &World, f: Fact) -> bool {
        if self.added.contains(&f) {
            return true;
        }
        !self.gone.contains(&f) && world.has(f)
    }

    fn remove(&mut self, world: &World, f: Fact) {
        self.added.retain(|x| *x != f);
        if world.has(f) && !self.gone.contains(&f) {
            self.gone.push(f);
        }
    }

    fn add(&mut self, world: &World, f: Fact) {
        self.gone.retain(|x| *x != f);
        if !world.has(f) && !self.added.contains(&f) {
            self.added.push(f);
        }
    }

    /// Applies `a` if its preconditions hold (TextWorld's `State.is_sequence_applicable`, one
    /// action at a time: no win check, a trigger ends the sequences a policy is checked with);
    /// whether they did.
    fn apply(&mut self, world: &World, a: &Act) -> bool {
        if !a.pre.iter().all(|f| self.has(world, *f)) {
            return false;
        }
        for f in &a.pre {
            self.remove(world, *f);
        }
        for f in &a.post {
            self.add(world, *f);
        }
        true
    }
}

/// One event of a quest (winning, or for quests with losing conditions, failing).
#[derive(Clone, Debug)]
struct EventProgress {
    /// The conditions that trigger it.
    conditions: Vec<Fact>,
    tree: Tree,
    /// The tree flattened, while the tree has not changed since.
    flat: Option<Vec<Arc<Elem>>>,
    /// How many actions (triggers aside) TextWorld's `_policy` of the event holds: the event
    /// offers its tree only while this is not zero.
    policy_len: usize,
    triggered: bool,
    untriggerable: bool,
}

impl EventProgress {
    fn new(game: &Game, actions: &[ActionInst], conditions: &[Fact]) -> EventProgress {
        let mut tree = Tree::default();
        if !actions.is_empty() {
            tree.push(Arc::new(Act::trigger(conditions)));
            for a in actions.iter().rev() {
                tree.push(Arc::new(Act::of(game, a)));
            }
        }
        EventProgress {
            conditions: conditions.to_vec(),
            tree,
            flat: None,
            policy_len: actions.len(),
            triggered: false,
            untriggerable: false,
        }
    }

    fn done(&self) -> bool {
        self.triggered || self.untriggerable
    }

    /// The tree flattened (kept until the tree changes).
    fn flattened(&mut self, game: &Game) -> &[Arc<Elem>] {
        if self.flat.is_none() {
            let mut out = Vec::new();
            self.tree.flatten(game, &mut out);
            self.flat = Some(out);
        }
        self.flat.as_deref().unwrap_or_default()
    }

    fn update(&mut self, game: &Game, action: Option<&Act>, world: &World, s: &mut Scratch) {
        if self.done() {
            return;
        }
        self.triggered = self.conditions.iter().all(|f| world.has(*f));
        if self.compress(game, world, s) {
            return;
        }
        if let Some(a) = action {
            if !self.tree.is_empty() {
                self.flat = None;
                let (changed, reverse) = self.tree.remove(game, a);
                if changed && reverse.is_none() {
                    self.untriggerable = true;
                }
                if changed && reverse.is_some() {
                    let flat = self.flattened(game);
                    self.policy_len = flat.iter().filter(|e| !e.act.is_trigger()).count();
                }
            }
        }
    }

    /// TextWorld's `compress_policy`: drops the first contiguous block whose removal leaves a
    /// sequence that applies from `world`, again and again; whether anything was dropped.
    fn compress(&mut self, game: &Game, world: &World, s: &mut Scratch) -> bool {
        let mut policy: Vec<Arc<Act>> =
            self.flattened(game).iter().map(|e| e.act.clone()).collect();
        let mut compressed = false;
        while let Some(shorter) = shorter_policy(&policy, world, s) {
            compressed = true;
            self.tree = Tree::default();
            self.flat = None;
            for a in shorter.iter().rev() {
                self.tree.push(a.clone());
            }
            self.policy_len = shorter.iter().filter(|a| !a.is_trigger()).count();
            policy = shorter;
        }
        compressed
    }
}

/// `policy[..j] + policy[i..]` for the first `(j, i)` (j ascending, i from the end down) that
/// applies from `world`. The prefix is applied once per `j` (TextWorld applies the whole
/// sequence each time: the answer is the same, in O(n^2) steps instead of O(n^3)); once a prefix
/// fails, every longer one does.
fn shorter_policy(policy: &[Arc<Act>], world: &World, s: &mut Scratch) -> Option<Vec<Arc<Act>>> {
    let n = policy.len();
    s.prefix.added.clear();
    s.prefix.gone.clear();
    for j in 0..n {
        if j > 0 && !s.prefix.apply(world, &policy[j - 1]) {
            return None;
        }
        for i in ((j + 1)..n).rev() {
            // Most suffixes fail on their first action: test it before copying the prefix.
            if !policy[i].pre.iter().all(|f| s.prefix.has(world, *f)) {
                continue;
            }
            s.overlay.clone_from(&s.prefix);
            if policy[i..].iter().all(|a| s.overlay.apply(world, a)) {
                return Some(policy[..j].iter().chain(&policy[i..]).cloned().collect());
            }
        }
    }
    None
}

/// Buffers the updates reuse.
#[derive(Debug, Default)]
struct Scratch {
    prefix: Overlay,
    overlay: Overlay,
}

/// One quest's progress.
#[derive(Clone, Debug)]
struct QuestProgress {
    /// The win event (`None` for a quest that only has losing conditions).
    win: Option<EventProgress>,
    fail: Vec<EventProgress>,
}

impl QuestProgress {
    fn completed(&self) -> bool {
        self.win.as_ref().is_some_and(|w| w.triggered)
    }

    fn failed(&self) -> bool {
        self.fail.iter().any(|e| e.triggered)
    }

    fn unfinishable(&self) -> bool {
        self.win.as_ref().is_some_and(|w| w.untriggerable)
    }

    fn done(&self) -> bool {
        self.completed() || self.failed() || self.unfinishable()
    }

    fn update(&mut self, game: &Game, action: Option<&Act>, world: &World, s: &mut Scratch) {
        if self.done() {
            return;
        }
        for e in self.win.iter_mut().chain(&mut self.fail) {
            e.update(game, action, world, s);
        }
    }

    /// The tree of its win event, while it offers one.
    fn tree(&self) -> Option<&Tree> {
        let w = self.win.as_ref()?;
        (!w.done() && w.policy_len > 0).then_some(&w.tree)
    }
}

/// The progress of every quest of a game and the winning policy it gives.
#[derive(Debug)]
pub(crate) struct QuestTracker {
    quests: Vec<QuestProgress>,
    scratch: Scratch,
}

impl Clone for QuestTracker {
    fn clone(&self) -> QuestTracker {
        QuestTracker {
            quests: self.quests.clone(),
            scratch: Scratch::default(),
        }
    }

    fn clone_from(&mut self, source: &QuestTracker) {
        self.quests.clone_from(&source.quests);
    }
}

impl QuestTracker {
    /// The quests of `game` from `world` (the initial state), updated once as TextWorld does at
    /// the start: a policy that is already shorter from there is shortened.
    pub fn new(game: &Game, world: &World) -> QuestTracker {
        let quests = game
            .quests
            .iter()
            .map(|q| QuestProgress {
                win: q
                    .completable
                    .then(|| EventProgress::new(game, &q.actions, &q.win)),
                // A losing event keeps no tree: TextWorld tracks one, but what it could change
                // (the event frozen untriggerable, so the quest never counts as failed) shows in
                // nothing TextWorld gives: the game is lost by Inform's every-turn rule when the
                // condition holds, and the policy is gone then. Only its trigger is checked.
                fail: q
                    .fail
                    .iter()
                    .map(|f| EventProgress::new(game, &[], &f.conditions))
                    .collect(),
            })
            .collect();
        let mut t = QuestTracker {
            quests,
            scratch: Scratch::default(),
        };
        for q in &mut t.quests {
            q.update(game, None, world, &mut t.scratch);
        }
        t
    }

    /// Updates every quest after `action` took the game to `world`.
    pub fn update(&mut self, game: &Game, action: &ActionInst, world: &World) {
        let act = Act::of(game, action);
        for q in &mut self.quests {
            q.update(game, Some(&act), world, &mut self.scratch);
        }
    }

    /// Every quest that can be completed is.
    pub fn completed(&self) -> bool {
        self.quests.iter().all(|q| q.completed() || q.win.is_none())
    }

    /// Some quest has failed (a fail event triggered) or can no longer be completed.
    pub fn failed(&self) -> bool {
        self.quests.iter().any(|q| q.failed() || q.unfinishable())
    }

    /// The winning policy (TextWorld's `GameProgression.winning_policy`): `None` once the game
    /// is won, lost or unfinishable; otherwise the merged trees of the open quests, flattened,
    /// into `out`.
    pub fn winning_policy(&mut self, game: &Game, out: &mut Vec<Arc<Elem>>) -> bool {
        out.clear();
        if self.completed() || self.failed() {
            return false;
        }
        let open = self.quests.iter().filter(|q| q.win.is_some() && !q.done());
        let trees: Option<Vec<&Tree>> = open.map(|q| q.tree()).collect();
        let Some(trees) = trees else {
            return false;
        };
        if trees.len() == 1 {
            // One open quest: its own flattening, kept since its last change.
            let q = self
                .quests
                .iter_mut()
                .find(|q| q.win.is_some() && !q.done());
            let win = q.and_then(|q| q.win.as_mut()).expect("one quest is open");
            let flat = win.flattened(game);
            out.extend(flat.iter().filter(|e| !e.act.is_trigger()).cloned());
            return true;
        }
        Tree::merged(trees).flatten(game, out);
        out.retain(|e| !e.act.is_trigger());
        true
    }
}

/// A policy as commands.
pub(crate) fn commands(game: &Game, policy: &[Arc<Elem>]) -> Vec<String> {
    policy.iter().map(|e| e.act.command(game)).collect()
}

pub(crate) use tree::Elem as PolicyStep;
