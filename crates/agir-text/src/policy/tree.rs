//! TextWorld's action dependency tree, reimplemented from its behaviour (TextWorld 1.7.0,
//! `ActionDependencyTree` over `DependencyTree`): a quest's remaining actions as a tree whose
//! root is the quest's trigger (its preconditions are the win condition) and where an action's
//! children are the actions that add facts it needs. Flattening pops leaves greedily; removing a
//! performed action pushes its reverse back where something needs what it undid.
//!
//! The details that decide the order of a policy are TextWorld's own, and copied as such:
//! - a pushed action is attached (a copy under each node) wherever it adds a fact that node
//!   needs, unless that node's children already add all its new facts; it becomes a root only
//!   when the tree is empty;
//! - each pushed action is one element shared by its copies; an element's parent is the last
//!   node it was attached under (post-order), and the ordering of leaves walks these parents;
//! - leaves are sorted by a comparison that is not an order (an action that removes more of
//!   what the other's ancestors need goes later), with CPython's sort ([`super::pysort`]);
//! - removing an action removes every node equal to it, subtrees included; actions are equal
//!   when their names and pre- and postcondition sets are.

use std::sync::Arc;

use crate::game::Game;
use crate::logic::Fact;
use crate::state::{ground, ActionInst};

use super::pysort;

/// How an action is named, as TextWorld compares names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Name {
    /// A rule's name: a rule instance, or the inverse of an action named after its reverse rule
    /// (`close/c` for the inverse of an `open/c`).
    Rule(u8),
    /// `r_` and a rule's name: the inverse of an action whose rule has no reverse (`r_eat`).
    Unreversed(u8),
    /// A quest's trigger.
    Trigger,
    /// The inverse of a trigger (`r_trigger`: it adds nothing, so it is never attached).
    Untrigger,
}

/// An action as the tree holds it.
#[derive(Clone, Debug)]
pub(crate) struct Act {
    pub name: Name,
    /// The rule instance it is, or the one it is the inverse of.
    pub inst: ActionInst,
    /// Whether it is the inverse of `inst` (its command is the reverse rule's).
    pub inverse: bool,
    /// Preconditions, sorted, each once.
    pub pre: Vec<Fact>,
    /// Postconditions (`$` facts of the rule included, as TextWorld keeps them), sorted.
    pub post: Vec<Fact>,
    /// `post - pre`.
    pub added: Vec<Fact>,
    /// `pre - post`.
    pub removed: Vec<Fact>,
}

impl PartialEq for Act {
    fn eq(&self, o: &Act) -> bool {
        self.name == o.name && self.pre == o.pre && self.post == o.post
    }
}

fn sorted(mut v: Vec<Fact>) -> Vec<Fact> {
    v.sort_unstable();
    v.dedup();
    v
}

fn minus(a: &[Fact], b: &[Fact]) -> Vec<Fact> {
    a.iter()
        .filter(|f| b.binary_search(f).is_err())
        .copied()
        .collect()
}

fn overlap(a: &[Fact], b: &[Fact]) -> usize {
    a.iter().filter(|f| b.binary_search(f).is_ok()).count()
}

impl Act {
    fn with(name: Name, inst: ActionInst, inverse: bool, pre: Vec<Fact>, post: Vec<Fact>) -> Act {
        let added = minus(&post, &pre);
        let removed = minus(&pre, &post);
        Act {
            name,
            inst,
            inverse,
            pre,
            post,
            added,
            removed,
        }
    }

    /// A rule instance (its conditions with the predicate aliases expanded, as TextWorld's
    /// rules have them: the inverse of a `go/north` is then equal to the `go/south` back).
    pub fn of(game: &Game, inst: &ActionInst) -> Act {
        let r = &game.rules[inst.rule as usize];
        let fact = |a| ground(a, &inst.args).canonical();
        let pre = sorted(r.pre.iter().map(fact).collect());
        let post = sorted(
            r.post
                .iter()
                .chain(r.pre.iter().filter(|a| a.kept))
                .map(fact)
                .collect(),
        );
        Act::with(Name::Rule(inst.rule), *inst, false, pre, post)
    }

    /// A quest's trigger: applicable exactly when `win` holds.
    pub fn trigger(win: &[Fact]) -> Act {
        let win = sorted(win.iter().map(|f| f.canonical()).collect());
        let none = ActionInst {
            rule: u8::MAX,
            args: [crate::logic::NONE; crate::state::MAX_PARAMS],
        };
        Act::with(Name::Trigger, none, false, win.clone(), win)
    }

    /// Whether this is a quest's trigger.
    pub fn is_trigger(&self) -> bool {
        self.name == Name::Trigger
    }

    fn flipped(&self, name: Name) -> Act {
        Act {
            name,
            inst: self.inst,
            inverse: !self.inverse,
            pre: self.post.clone(),
            post: self.pre.clone(),
            added: self.removed.clone(),
            removed: self.added.clone(),
        }
    }

    /// TextWorld's `KnowledgeBase.get_reverse_action`: the inverse, named after the reverse
    /// rule, when the action's name has a reverse rule.
    pub fn reverse(&self, game: &Game) -> Option<Act> {
        match self.name {
            Name::Rule(r) => game.rules[r as usize]
                .reverse
                .map(|rev| self.flipped(Name::Rule(rev as u8))),
            _ => None,
        }
    }

    /// TextWorld's `Action.inverse()` without a name: `r_` and the name.
    fn unnamed_inverse(&self) -> Act {
        let name = match self.name {
            Name::Rule(r) | Name::Unreversed(r) => Name::Unreversed(r),
            Name::Trigger | Name::Untrigger => Name::Untrigger,
        };
        self.flipped(name)
    }

    /// The command TextWorld writes for it: the rule's template, or for an inverse the
    /// reverse rule's template with the placeholders bound by name.
    pub fn command(&self, game: &Game) -> String {
        let name = |e| game.name(e).to_string();
        let r = &game.rules[self.inst.rule as usize];
        if !self.inverse {
            return r.format_command(&self.inst.args, name);
        }
        let Some(rev) = r.reverse.map(|i| &game.rules[i]) else {
            return format!("r_{}", r.name);
        };
        let mut args = [crate::logic::NONE; crate::state::MAX_PARAMS];
        for (i, (p, _)) in rev.params.iter().enumerate() {
            if let Some(j) = r.params.iter().position(|q| q.0 == *p) {
                args[i] = self.inst.args[j];
            }
        }
        rev.format_command(&args, name)
    }
}

/// One pushed action, shared by the nodes it was copied to.
#[derive(Debug)]
pub(crate) struct Elem {
    pub act: Arc<Act>,
    parent: Option<Arc<Elem>>,
    /// [`Elem::required`], computed once (an element never changes once pushed).
    required: std::sync::OnceLock<Vec<Fact>>,
}

impl Elem {
    /// TextWorld's `_required_facts`: the preconditions of the element and its parents, less
    /// what each step down adds.
    fn required(&self) -> &[Fact] {
        self.required.get_or_init(|| {
            let mut set = self.act.pre.clone();
            let mut node = self;
            while let Some(p) = node.parent.as_deref() {
                set.extend_from_slice(&p.act.pre);
                set = sorted(set);
                set = minus(&set, &node.act.added);
                node = p;
            }
            set
        })
    }

    fn new(act: Arc<Act>, parent: Option<Arc<Elem>>) -> Elem {
        Elem {
            act,
            parent,
            required: std::sync::OnceLock::new(),
        }
    }
}

/// TextWorld's `ActionDependencyTreeElement.__lt__`.
fn before(a: &Elem, b: &Elem) -> bool {
    overlap(&b.act.removed, a.required()) > overlap(&a.act.removed, b.required())
}

#[derive(Clone, Debug)]
struct Node {
    elem: Arc<Elem>,
    children: Vec<Node>,
}

impl Node {
    fn leaf(elem: Arc<Elem>) -> Node {
        Node {
            elem,
            children: Vec::new(),
        }
    }

    /// Post-order: whether to attach `act` here, decided on the tree as it was.
    fn decide(&self, act: &Act, marks: &mut Vec<bool>, last: &mut Option<Arc<Elem>>) {
        for c in &self.children {
            c.decide(act, marks, last);
        }
        let depends = overlap(&act.added, &self.elem.act.pre) > 0;
        let yes = depends && !self.already_added(act);
        if yes {
            *last = Some(self.elem.clone());
        }
        marks.push(yes);
    }

    /// Whether the children already add every fact `act` adds.
    fn already_added(&self, act: &Act) -> bool {
        act.added.iter().all(|f| {
            self.children
                .iter()
                .any(|c| c.elem.act.added.binary_search(f).is_ok())
        })
    }

    fn attach(&mut self, elem: &Arc<Elem>, marks: &[bool], i: &mut usize) {
        for c in &mut self.children {
            c.attach(elem, marks, i);
        }
        if marks[*i] {
            self.children.push(Node::leaf(elem.clone()));
        }
        *i += 1;
    }

    fn prune(&mut self, value: &Act) {
        self.children.retain(|c| *c.elem.act != *value);
        for c in &mut self.children {
            c.prune(value);
        }
    }

    fn leaves<'a>(&'a self, out: &mut Vec<&'a Arc<Elem>>) {
        for c in &self.children {
            c.leaves(out);
        }
        if self.children.is_empty() && !out.iter().any(|e| Arc::ptr_eq(e, &self.elem)) {
            out.push(&self.elem);
        }
    }
}

/// The most leaves a flattening pops before it gives up: TextWorld's loop has no bound, and a
/// tree whose reverse actions keep coming back would never end.
const MAX_FLATTEN_STEPS: usize = 4096;

/// A dependency tree of actions.
#[derive(Clone, Debug, Default)]
pub(crate) struct Tree {
    roots: Vec<Node>,
}

impl Tree {
    /// A tree with the roots of all `trees` (TextWorld's merge of the quests' trees).
    pub fn merged<'a>(trees: impl IntoIterator<Item = &'a Tree>) -> Tree {
        Tree {
            roots: trees.into_iter().flat_map(|t| t.roots.clone()).collect(),
        }
    }

    /// Whether it has no node.
    pub fn is_empty(&self) -> bool {
        self.roots.is_empty()
    }

    /// Adds `act` where it is needed (a root if the tree is empty); whether it was added.
    pub fn push(&mut self, act: Arc<Act>) -> bool {
        if self.roots.is_empty() {
            self.roots.push(Node::leaf(Arc::new(Elem::new(act, None))));
            return true;
        }
        let mut marks = Vec::new();
        let mut last = None;
        for r in &self.roots {
            r.decide(&act, &mut marks, &mut last);
        }
        if last.is_none() {
            return false;
        }
        let elem = Arc::new(Elem::new(act, last));
        let mut i = 0;
        for r in &mut self.roots {
            r.attach(&elem, &marks, &mut i);
        }
        true
    }

    /// The leaf elements, post-order, each once.
    fn leaves(&self) -> Vec<&Arc<Elem>> {
        let mut out = Vec::new();
        for r in &self.roots {
            r.leaves(&mut out);
        }
        out
    }

    /// `DependencyTree.remove`: removes every node equal to `value` if some leaf is.
    fn remove_value(&mut self, value: &Act) -> bool {
        if !self.leaves().iter().any(|e| *e.act == *value) {
            return false;
        }
        self.roots.retain(|r| *r.elem.act != *value);
        for r in &mut self.roots {
            r.prune(value);
        }
        true
    }

    /// `ActionDependencyTree.remove`: removes `act` as [`Tree::remove_value`], then pushes its
    /// reverse (or, without one, its inverse): whether the tree changed that way (TextWorld's
    /// value), and the reverse.
    pub fn remove(&mut self, game: &Game, act: &Act) -> (bool, Option<Arc<Act>>) {
        let mut changed = self.remove_value(act);
        let reverse = act.reverse(game).map(Arc::new);
        if self.roots.is_empty() {
            return (changed, reverse);
        }
        match &reverse {
            Some(r) => changed = self.push(r.clone()),
            None => {
                if self.push(Arc::new(act.unnamed_inverse())) {
                    changed = true;
                }
            }
        }
        (changed, reverse)
    }

    /// The actions in the order TextWorld's `flatten` yields them (triggers included), into
    /// `out` (cleared first).
    pub fn flatten(&self, game: &Game, out: &mut Vec<Arc<Elem>>) {
        out.clear();
        let mut tree = self.clone();
        let mut last_reverse: Option<Arc<Act>> = None;
        let mut changed = false;
        let mut steps = 0;
        while !tree.roots.is_empty() && steps < MAX_FLATTEN_STEPS {
            steps += 1;
            let mut leaves: Vec<Arc<Elem>> = tree.leaves().into_iter().cloned().collect();
            pysort::sort(&mut leaves, |a, b| before(a, b));
            let mut pick = leaves.last().expect("a tree with roots has leaves").clone();
            for l in &leaves {
                pick = l.clone();
                if last_reverse.as_deref() != Some(&*l.act) || !changed {
                    break;
                }
            }
            (changed, last_reverse) = tree.remove(game, &pick.act);
            out.push(pick);
            let roots: Vec<Arc<Elem>> = tree.roots.iter().map(|r| r.elem.clone()).collect();
            for e in roots {
                let bare = tree
                    .roots
                    .iter()
                    .any(|r| Arc::ptr_eq(&r.elem, &e) && r.children.is_empty());
                if bare {
                    tree.remove(game, &e.act);
                    out.push(e);
                }
            }
        }
    }
}
