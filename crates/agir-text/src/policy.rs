//! The quest's winning policy as TextWorld tracks it (§3): start from the quest's actions; after
//! every action, first try to shorten the policy by dropping a contiguous block of it when the
//! rest still wins from the new state; otherwise, when the action undid something the policy
//! needs, put its reverse in before the first action that needs it. If what is left does not win
//! (a case TextWorld's dependency tree handles in its own way), a breadth-first planner finds a
//! shortest policy; if none exists the quest is unfinishable and the policy is empty.

use std::collections::{HashSet, VecDeque};

use crate::admissible::applicable_actions;
use crate::game::Game;
use crate::logic::Fact;
use crate::state::{applicable, ground, ActionInst, World};

/// Whether `seq` can be executed in order from `world` and ends with the quest won.
pub fn wins(game: &Game, world: &World, seq: &[ActionInst], win: &[Fact]) -> bool {
    let mut w = world.clone();
    for a in seq {
        let r = &game.rules[a.rule as usize];
        if !applicable(r, &a.args, &w) {
            return false;
        }
        w.apply(r, &a.args);
    }
    win.iter().all(|f| w.has(*f))
}

fn compress_once(
    game: &Game,
    world: &World,
    p: &[ActionInst],
    win: &[Fact],
) -> Option<Vec<ActionInst>> {
    // TextWorld's loop runs over the policy plus the quest's trigger; the trigger always stays.
    let n = p.len() + 1;
    for j in 0..n {
        for i in ((j + 1)..n).rev() {
            let shorter: Vec<ActionInst> = p[..j].iter().chain(&p[i..]).copied().collect();
            if wins(game, world, &shorter, win) {
                return Some(shorter);
            }
        }
    }
    None
}

fn added(game: &Game, a: &ActionInst) -> Vec<Fact> {
    let r = &game.rules[a.rule as usize];
    let pre: Vec<Fact> = r.pre.iter().map(|x| ground(x, &a.args)).collect();
    r.post
        .iter()
        .map(|x| ground(x, &a.args))
        .filter(|f| !pre.contains(f))
        .collect()
}

/// The reverse of `done` (applied in `before`, giving `after`): the instance of the reverse
/// rule that takes `after` back to `before`.
fn reverse_of(game: &Game, done: &ActionInst, before: &World, after: &World) -> Option<ActionInst> {
    let rev = game.rules[done.rule as usize].reverse?;
    if rev == done.rule as usize {
        return None;
    }
    let mut acts = Vec::new();
    applicable_actions(game, after, &mut acts);
    acts.into_iter()
        .filter(|a| a.rule as usize == rev)
        .find(|a| {
            let mut w = after.clone();
            w.apply(&game.rules[rev], &a.args);
            w.facts() == before.facts()
        })
}

/// Whether every fact of `win` can be reached from `world` when rules never delete facts (the
/// delete relaxation). The test is sound: `false` means no plan exists, which saves the
/// planner from exhausting the state space after, say, the quest's food was eaten.
pub fn relaxed_reachable(game: &Game, world: &World, win: &[Fact]) -> bool {
    let n = game.entities().len();
    let mut facts: Vec<Fact> = world.facts().to_vec();
    let mut acts = Vec::new();
    loop {
        if win.iter().all(|f| facts.binary_search(f).is_ok()) {
            return true;
        }
        let w = World::new(facts.clone(), n);
        applicable_actions(game, &w, &mut acts);
        let before = facts.len();
        for a in &acts {
            for atom in &game.rules[a.rule as usize].post {
                facts.push(ground(atom, &a.args));
            }
        }
        facts.sort_unstable();
        facts.dedup();
        if facts.len() == before {
            return false;
        }
    }
}

/// A shortest winning sequence from `world`, if any (breadth-first over fact sets).
pub fn plan(game: &Game, world: &World, win: &[Fact]) -> Option<Vec<ActionInst>> {
    let mut seen: HashSet<Vec<Fact>> = HashSet::new();
    let mut queue: VecDeque<(World, Vec<ActionInst>)> = VecDeque::new();
    seen.insert(world.facts().to_vec());
    queue.push_back((world.clone(), Vec::new()));
    let mut acts = Vec::new();
    while let Some((w, path)) = queue.pop_front() {
        if win.iter().all(|f| w.has(*f)) {
            return Some(path);
        }
        if path.len() >= 32 || seen.len() > 200_000 {
            continue;
        }
        applicable_actions(game, &w, &mut acts);
        for a in &acts {
            let mut n = w.clone();
            n.apply(&game.rules[a.rule as usize], &a.args);
            if seen.insert(n.facts().to_vec()) {
                let mut p = path.clone();
                p.push(*a);
                queue.push_back((n, p));
            }
        }
    }
    None
}

/// The tracked winning policy.
#[derive(Debug)]
pub struct Policy {
    quest: usize,
    actions: Vec<ActionInst>,
    winnable: bool,
}

// By hand for `clone_from`, which reuses the action vector (see `World`'s `Clone`).
impl Clone for Policy {
    fn clone(&self) -> Policy {
        Policy {
            quest: self.quest,
            actions: self.actions.clone(),
            winnable: self.winnable,
        }
    }

    fn clone_from(&mut self, source: &Policy) {
        self.quest = source.quest;
        self.actions.clone_from(&source.actions);
        self.winnable = source.winnable;
    }
}

impl Policy {
    /// Quest `quest`'s own actions.
    pub fn new(game: &Game, quest: usize) -> Policy {
        Policy {
            quest,
            actions: game.quests[quest].actions.clone(),
            winnable: true,
        }
    }

    /// The remaining actions (empty once won or unfinishable).
    pub fn actions(&self) -> &[ActionInst] {
        &self.actions
    }

    /// Marks the quest done: nothing left to do.
    pub fn complete(&mut self) {
        self.actions.clear();
    }

    /// Whether the quest can still be finished.
    pub fn winnable(&self) -> bool {
        self.winnable
    }

    /// Updates after `done` took `before` to `after`.
    pub fn update(&mut self, game: &Game, done: &ActionInst, before: &World, after: &World) {
        if !self.winnable {
            return;
        }
        let win = &game.quests[self.quest].win;
        if win.iter().all(|f| after.has(*f)) {
            self.actions.clear();
            return;
        }
        let mut compressed = false;
        while let Some(p) = compress_once(game, after, &self.actions, win) {
            self.actions = p;
            compressed = true;
        }
        if !compressed {
            if let Some(rev) = reverse_of(game, done, before, after) {
                let add = added(game, &rev);
                let needs = |a: &ActionInst| {
                    let r = &game.rules[a.rule as usize];
                    r.pre.iter().any(|x| add.contains(&ground(x, &a.args)))
                };
                let at = self.actions.iter().position(needs);
                let trigger_needs = win.iter().any(|f| add.contains(f));
                match at {
                    Some(i) => self.actions.insert(i, rev),
                    None if trigger_needs => self.actions.push(rev),
                    None => {}
                }
            }
        }
        if !wins(game, after, &self.actions, win) {
            let planned = if relaxed_reachable(game, after, win) {
                plan(game, after, win)
            } else {
                None
            };
            match planned {
                Some(p) => self.actions = p,
                None => {
                    self.actions.clear();
                    self.winnable = false;
                }
            }
        }
    }
}
