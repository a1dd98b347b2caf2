//! The state of a game: its fact set, kept sorted, plus the order in which Inform would list the
//! things a holder contains (the most recently moved first); rule matching and application.

use crate::logic::{Atom, EntityId, Fact, Pred, Rule, Ty, NONE};

/// Most placeholders a rule may have (`lock/d` has 6).
pub const MAX_PARAMS: usize = 16;

/// A grounded rule instance: the rule's index in its game and one entity per placeholder.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ActionInst {
    /// Index of the rule in [`crate::Game::rules`].
    pub rule: u8,
    /// Entities bound to the rule's placeholders, in the rule's placeholder order
    /// (unused slots hold 0xff).
    pub args: [EntityId; MAX_PARAMS],
}

/// The logic state plus the listing order of the object tree.
#[derive(Debug, PartialEq, Eq)]
pub struct World {
    facts: Vec<Fact>,
    /// Per entity: when it last moved (larger = later); initial values follow declaration order.
    stamps: Vec<i32>,
    clock: i32,
}

// By hand for `clone_from`, which reuses the vectors: the session copies its state before every
// turn (for UNDO) without allocating.
impl Clone for World {
    fn clone(&self) -> World {
        World {
            facts: self.facts.clone(),
            stamps: self.stamps.clone(),
            clock: self.clock,
        }
    }

    fn clone_from(&mut self, source: &World) {
        self.facts.clone_from(&source.facts);
        self.stamps.clone_from(&source.stamps);
        self.clock = source.clock;
    }
}

impl World {
    /// A state from facts (any order) for `n` entities.
    pub fn new(mut facts: Vec<Fact>, n: usize) -> World {
        facts.sort_unstable();
        facts.dedup();
        World {
            facts,
            stamps: (0..n as i32).map(|i| -i).collect(),
            clock: 0,
        }
    }

    /// The facts, sorted by their packed value.
    pub fn facts(&self) -> &[Fact] {
        &self.facts
    }

    /// Whether the fact holds.
    pub fn has(&self, f: Fact) -> bool {
        self.facts.binary_search(&f).is_ok()
    }

    /// The facts of one predicate.
    pub fn with_pred(&self, p: Pred) -> &[Fact] {
        pred_range(&self.facts, p)
    }

    /// Whether the fact `pred(a)` / `pred(a, b)` holds.
    pub fn holds(&self, p: Pred, a: EntityId, b: EntityId) -> bool {
        self.has(Fact::new(p, [a, b, NONE]))
    }

    /// Where a thing is: `(at|in|on, holder)`.
    pub fn location(&self, e: EntityId) -> Option<(Pred, EntityId)> {
        for p in [Pred::At, Pred::In, Pred::On] {
            if let Some(f) = self.with_pred(p).iter().find(|f| f.arg(0) == e) {
                return Some((p, f.arg(1)));
            }
        }
        None
    }

    /// When `e` last moved, as an order (larger = later; initially the declaration order).
    pub(crate) fn stamp(&self, e: EntityId) -> i32 {
        self.stamps.get(e as usize).copied().unwrap_or(i32::MIN)
    }

    /// The things `p(x, holder)` in listing order (most recently moved first), into `out`.
    pub fn contents(&self, p: Pred, holder: EntityId, out: &mut Vec<EntityId>) {
        out.clear();
        out.extend(
            self.with_pred(p)
                .iter()
                .filter(|f| f.arg(1) == holder)
                .map(|f| f.arg(0)),
        );
        out.sort_by_key(|&e| std::cmp::Reverse(self.stamps[e as usize]));
    }

    /// Applies a rule instance: removes the non-`$` preconditions, adds the postconditions;
    /// things that change holder become the first listed there, as in Inform's object tree.
    pub fn apply(&mut self, rule: &Rule, args: &[EntityId]) {
        for a in rule.pre.iter().filter(|a| !a.kept) {
            let f = ground(a, args);
            if let Ok(i) = self.facts.binary_search(&f) {
                self.facts.remove(i);
            }
        }
        for a in &rule.post {
            let f = ground(a, args);
            // A placeholder only postconditions name is bound by nothing (tw-cooking's
            // `--drop` logic frees a slot named only there in `make/recipe/4`): it adds no fact.
            if (0..a.pred.arity()).any(|k| f.arg(k) == NONE) {
                continue;
            }
            if let Err(i) = self.facts.binary_search(&f) {
                self.facts.insert(i, f);
                // A fact the rule takes and gives back (`examine/I`) moves nothing.
                let kept = rule
                    .pre
                    .iter()
                    .any(|p| p.pred == a.pred && p.args == a.args);
                if !kept && matches!(f.pred(), Pred::At | Pred::In | Pred::On) {
                    self.clock += 1;
                    self.stamps[f.arg(0) as usize] = self.clock;
                }
            }
        }
    }
}

fn pred_range(facts: &[Fact], p: Pred) -> &[Fact] {
    let lo = facts.partition_point(|f| f.pred() < p);
    let hi = facts.partition_point(|f| f.pred() <= p);
    &facts[lo..hi]
}

/// The fact an atom denotes under a binding.
pub fn ground(a: &Atom, args: &[EntityId]) -> Fact {
    let mut e = [NONE; 3];
    for i in 0..a.pred.arity() {
        e[i] = args[a.args[i] as usize];
    }
    Fact::new(a.pred, e)
}

/// Calls `found` for every injective, type-compatible binding of `rule`'s placeholders that makes
/// all its preconditions hold in `facts` (sorted), extending `bound` (0xff = free). `found`
/// returns `false` to stop the search.
pub fn for_each_match(
    rule: &Rule,
    facts: &[Fact],
    types: &[Ty],
    bound: [EntityId; MAX_PARAMS],
    found: &mut dyn FnMut(&[EntityId; MAX_PARAMS]) -> bool,
) {
    let mut b = bound;
    // `P` and `I` are constants: bind them before matching, as TextWorld does (`I` may appear
    // only in postconditions, e.g. `take`).
    for (slot, (_, ty)) in rule.params.iter().enumerate() {
        if matches!(ty, Ty::P | Ty::I) && b[slot] == NONE {
            match types.iter().position(|t| t == ty) {
                Some(e) => b[slot] = e as EntityId,
                None => return,
            }
        }
    }
    search(rule, 0, facts, types, &mut b, found);
}

fn search(
    rule: &Rule,
    depth: usize,
    facts: &[Fact],
    types: &[Ty],
    b: &mut [EntityId; MAX_PARAMS],
    found: &mut dyn FnMut(&[EntityId; MAX_PARAMS]) -> bool,
) -> bool {
    let Some(atom) = rule.pre.get(depth) else {
        return found(b);
    };
    let n = atom.pred.arity();
    // All arguments bound: a lookup, not a scan.
    if (0..n).all(|i| b[atom.args[i] as usize] != NONE) {
        let f = ground(atom, &b[..]);
        if facts.binary_search(&f).is_ok() {
            return search(rule, depth + 1, facts, types, b, found);
        }
        return true;
    }
    // Facts sort by predicate, then by their arguments in order: the arguments bound so far,
    // from the first, narrow the scan to one contiguous run.
    let mut key = (atom.pred as u32) << 24;
    let mut span = 1u32 << 24;
    for i in 0..n {
        let e = b[atom.args[i] as usize];
        if e == NONE {
            break;
        }
        let shift = 16 - 8 * i as u32;
        key |= (e as u32) << shift;
        span = 1 << shift;
    }
    let lo = facts.partition_point(|f| f.0 < key);
    let hi = lo + facts[lo..].partition_point(|f| f.0 < key + span);
    for f in &facts[lo..hi] {
        let saved = *b;
        let mut ok = true;
        for i in 0..n {
            let slot = atom.args[i] as usize;
            let e = f.arg(i);
            if b[slot] == NONE {
                if !types[e as usize].is_a(rule.params[slot].1)
                    || b[..rule.params.len()].contains(&e)
                {
                    ok = false;
                    break;
                }
                b[slot] = e;
            } else if b[slot] != e {
                ok = false;
                break;
            }
        }
        if ok && !search(rule, depth + 1, facts, types, b, found) {
            *b = saved;
            return false;
        }
        *b = saved;
    }
    true
}

/// The first applicable instance of `rule` that extends `bound`.
pub fn first_match(
    rule_index: usize,
    rule: &Rule,
    facts: &[Fact],
    types: &[Ty],
    bound: [EntityId; MAX_PARAMS],
) -> Option<ActionInst> {
    let mut out = None;
    for_each_match(rule, facts, types, bound, &mut |b| {
        out = Some(ActionInst {
            rule: rule_index as u8,
            args: *b,
        });
        false
    });
    out
}

/// Whether every precondition of the instance holds.
pub fn applicable(rule: &Rule, args: &[EntityId], world: &World) -> bool {
    rule.pre.iter().all(|a| world.has(ground(a, args)))
}
