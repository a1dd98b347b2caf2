//! The logic of TextWorld games (§3 of the model notes): types with their hierarchy, predicates,
//! facts packed into integers, and rules parsed from the TWL rule language of `KB.logic`.
//!
//! Only the rule set that tw-make writes is supported, because the game's text and parser
//! behaviour (Inform 7's side) is implemented per rule: [`check_supported`] rejects any other.

use std::fmt;

use crate::error::GameError;

/// An entity's index in its game (the order of the game's `infos`).
pub type EntityId = u8;

/// Entity types: `t > o > {k, f}`, `t > {c, s, d}`, and the untyped `r`, `P`, `I`; the
/// cooking games (tw-cooking) add `c > {oven, toaster}`, `s > stove`, `f > meal`,
/// `t > ingredient` and the untyped `RECIPE`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Ty {
    /// Thing.
    T,
    /// Portable object.
    O,
    /// Key.
    K,
    /// Food.
    F,
    /// Container.
    C,
    /// Supporter.
    S,
    /// Door.
    D,
    /// Room.
    R,
    /// The player.
    P,
    /// The inventory.
    I,
    /// An oven (a container that roasts).
    Oven,
    /// A toaster, TextWorld's BBQ (a container that grills).
    Toaster,
    /// A stove (a supporter that fries).
    Stove,
    /// The meal a recipe makes.
    Meal,
    /// A recipe's ingredient: which food, cooked and cut how.
    Ingredient,
    /// The recipe.
    Recipe,
    /// One place in the player's hands (tw-cooking's `--drop`: a limited inventory).
    Slot,
}

impl Ty {
    /// Parses a TWL type name (`t`, `o`, `k`, ...).
    pub fn parse(s: &str) -> Option<Ty> {
        Some(match s {
            "t" => Ty::T,
            "o" => Ty::O,
            "k" => Ty::K,
            "f" => Ty::F,
            "c" => Ty::C,
            "s" => Ty::S,
            "d" => Ty::D,
            "r" => Ty::R,
            "P" => Ty::P,
            "I" => Ty::I,
            "oven" => Ty::Oven,
            "toaster" => Ty::Toaster,
            "stove" => Ty::Stove,
            "meal" => Ty::Meal,
            "ingredient" => Ty::Ingredient,
            "RECIPE" => Ty::Recipe,
            "slot" => Ty::Slot,
            _ => return None,
        })
    }

    /// The TWL name of the type.
    pub fn name(self) -> &'static str {
        match self {
            Ty::T => "t",
            Ty::O => "o",
            Ty::K => "k",
            Ty::F => "f",
            Ty::C => "c",
            Ty::S => "s",
            Ty::D => "d",
            Ty::R => "r",
            Ty::P => "P",
            Ty::I => "I",
            Ty::Oven => "oven",
            Ty::Toaster => "toaster",
            Ty::Stove => "stove",
            Ty::Meal => "meal",
            Ty::Ingredient => "ingredient",
            Ty::Recipe => "RECIPE",
            Ty::Slot => "slot",
        }
    }

    fn parent(self) -> Option<Ty> {
        match self {
            Ty::O | Ty::C | Ty::S | Ty::D | Ty::Ingredient => Some(Ty::T),
            Ty::K | Ty::F => Some(Ty::O),
            Ty::Oven | Ty::Toaster => Some(Ty::C),
            Ty::Stove => Some(Ty::S),
            Ty::Meal => Some(Ty::F),
            _ => None,
        }
    }

    /// The standard kind a type behaves as in Inform's world model: an oven is a container, a
    /// stove a supporter, a meal a food; the standard types are their own kind.
    pub fn kind(self) -> Ty {
        match self {
            Ty::Oven | Ty::Toaster => Ty::C,
            Ty::Stove => Ty::S,
            Ty::Meal => Ty::F,
            t => t,
        }
    }

    /// Whether an entity of type `self` can fill a placeholder of type `of` (subtypes allowed).
    pub fn is_a(self, of: Ty) -> bool {
        let mut t = Some(self);
        while let Some(x) = t {
            if x == of {
                return true;
            }
            t = x.parent();
        }
        false
    }

    /// Portable objects (`o`, `k`, `f`).
    pub fn is_portable(self) -> bool {
        self.is_a(Ty::O)
    }
}

/// The predicates of the TextWorld model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
#[allow(missing_docs)]
pub enum Pred {
    At,
    In,
    On,
    Open,
    Closed,
    Locked,
    Match,
    Edible,
    Eaten,
    NorthOf,
    SouthOf,
    EastOf,
    WestOf,
    Free,
    Link,
    NorthOfD,
    SouthOfD,
    EastOfD,
    WestOfD,
    Consumed,
    Inedible,
    NeedsCooking,
    Raw,
    Cooked,
    Burned,
    Roasted,
    Fried,
    Grilled,
    Uncut,
    Chopped,
    Sliced,
    Diced,
    Sharp,
    Drinkable,
    Cookable,
    Cuttable,
    Base,
    Ingredient1,
    Ingredient2,
    Ingredient3,
    Ingredient4,
    Ingredient5,
    Used,
    CookingLocation,
    Out,
    /// `free(slot)`: a free place in the player's hands (`free(r, r')` is [`Pred::Free`]).
    FreeSlot,
}

const PREDS: [(Pred, &str, u8); 46] = [
    (Pred::At, "at", 2),
    (Pred::In, "in", 2),
    (Pred::On, "on", 2),
    (Pred::Open, "open", 1),
    (Pred::Closed, "closed", 1),
    (Pred::Locked, "locked", 1),
    (Pred::Match, "match", 2),
    (Pred::Edible, "edible", 1),
    (Pred::Eaten, "eaten", 1),
    (Pred::NorthOf, "north_of", 2),
    (Pred::SouthOf, "south_of", 2),
    (Pred::EastOf, "east_of", 2),
    (Pred::WestOf, "west_of", 2),
    (Pred::Free, "free", 2),
    (Pred::Link, "link", 3),
    (Pred::NorthOfD, "north_of/d", 3),
    (Pred::SouthOfD, "south_of/d", 3),
    (Pred::EastOfD, "east_of/d", 3),
    (Pred::WestOfD, "west_of/d", 3),
    (Pred::Consumed, "consumed", 1),
    (Pred::Inedible, "inedible", 1),
    (Pred::NeedsCooking, "needs_cooking", 1),
    (Pred::Raw, "raw", 1),
    (Pred::Cooked, "cooked", 1),
    (Pred::Burned, "burned", 1),
    (Pred::Roasted, "roasted", 1),
    (Pred::Fried, "fried", 1),
    (Pred::Grilled, "grilled", 1),
    (Pred::Uncut, "uncut", 1),
    (Pred::Chopped, "chopped", 1),
    (Pred::Sliced, "sliced", 1),
    (Pred::Diced, "diced", 1),
    (Pred::Sharp, "sharp", 1),
    (Pred::Drinkable, "drinkable", 1),
    (Pred::Cookable, "cookable", 1),
    (Pred::Cuttable, "cuttable", 1),
    (Pred::Base, "base", 2),
    (Pred::Ingredient1, "ingredient_1", 1),
    (Pred::Ingredient2, "ingredient_2", 1),
    (Pred::Ingredient3, "ingredient_3", 1),
    (Pred::Ingredient4, "ingredient_4", 1),
    (Pred::Ingredient5, "ingredient_5", 1),
    (Pred::Used, "used", 1),
    (Pred::CookingLocation, "cooking_location", 2),
    (Pred::Out, "out", 2),
    (Pred::FreeSlot, "free", 1),
];

impl Pred {
    /// Parses a predicate name with its number of arguments (`free` with one is the cooking
    /// games' free slot, with two a free passage).
    pub fn parse(s: &str, arity: usize) -> Option<Pred> {
        PREDS
            .iter()
            .find(|p| p.1 == s && p.2 as usize == arity)
            .map(|p| p.0)
    }
    /// The predicate's TWL name.
    pub fn name(self) -> &'static str {
        PREDS[self as usize].1
    }
    /// Number of arguments.
    pub fn arity(self) -> usize {
        PREDS[self as usize].2 as usize
    }
    fn from_u8(v: u8) -> Pred {
        PREDS[v as usize].0
    }
}

/// A ground fact packed into 32 bits: predicate, then up to three entity ids (unused = 0xff).
/// The packing orders facts by predicate first, so a sorted fact list groups them.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Fact(pub u32);

/// Marks an unused argument slot of a [`Fact`].
pub const NONE: u8 = 0xff;

impl Fact {
    /// Builds a fact.
    pub fn new(p: Pred, args: [u8; 3]) -> Fact {
        Fact(
            ((p as u32) << 24)
                | ((args[0] as u32) << 16)
                | ((args[1] as u32) << 8)
                | args[2] as u32,
        )
    }
    /// Its predicate.
    pub fn pred(self) -> Pred {
        Pred::from_u8((self.0 >> 24) as u8)
    }
    /// Its argument `i` (0..3).
    pub fn arg(self, i: usize) -> EntityId {
        (self.0 >> (16 - 8 * i)) as u8
    }

    /// The fact with TextWorld's predicate aliases expanded, as its rules are once loaded:
    /// `south_of(r, r')` is `north_of(r', r)`, `east_of(r, r')` is `west_of(r', r)`, and the
    /// same for their door forms (`south_of/d(r, d, r')` is `north_of/d(r', d, r)`). A world
    /// keeps both forms; a rule instance's conditions use the canonical one.
    pub fn canonical(self) -> Fact {
        match self.pred() {
            Pred::SouthOf => Fact::new(Pred::NorthOf, [self.arg(1), self.arg(0), NONE]),
            Pred::EastOf => Fact::new(Pred::WestOf, [self.arg(1), self.arg(0), NONE]),
            Pred::SouthOfD => Fact::new(Pred::NorthOfD, [self.arg(2), self.arg(1), self.arg(0)]),
            Pred::EastOfD => Fact::new(Pred::WestOfD, [self.arg(2), self.arg(1), self.arg(0)]),
            _ => self,
        }
    }
}

impl fmt::Debug for Fact {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}(", self.pred().name())?;
        for i in 0..self.pred().arity() {
            if i > 0 {
                write!(f, ", ")?;
            }
            write!(f, "#{}", self.arg(i))?;
        }
        write!(f, ")")
    }
}

/// A predicate applied to rule placeholders (indices into [`Rule::params`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Atom {
    /// The predicate.
    pub pred: Pred,
    /// Placeholder indices.
    pub args: [u8; 3],
    /// `$` in a precondition: checked but kept.
    pub kept: bool,
}

/// A rule: `name :: preconditions -> postconditions`.
#[derive(Clone, Debug)]
pub struct Rule {
    /// E.g. `take/c`.
    pub name: String,
    /// Placeholders in order of first appearance (pre- then postconditions), with their types.
    pub params: Vec<(String, Ty)>,
    /// Preconditions.
    pub pre: Vec<Atom>,
    /// Postconditions.
    pub post: Vec<Atom>,
    /// The command template, e.g. `take {o} from {c}`, split into literal text and placeholder
    /// indices.
    pub template: Vec<TemplatePart>,
    /// The reverse rule's index, if any.
    pub reverse: Option<usize>,
}

/// A piece of a command template.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum TemplatePart {
    /// Literal text.
    Text(String),
    /// A placeholder index.
    Param(u8),
}

impl Rule {
    /// Formats the rule's command with entity names.
    pub fn format_command(&self, bind: &[EntityId], name: impl Fn(EntityId) -> String) -> String {
        let mut s = String::new();
        for p in &self.template {
            match p {
                TemplatePart::Text(t) => s.push_str(t),
                TemplatePart::Param(i) => s.push_str(&name(bind[*i as usize])),
            }
        }
        s
    }

    /// The template as TextWorld writes it, with type placeholders (`take {o} from {c}`).
    pub fn template_text(&self) -> String {
        let mut s = String::new();
        for p in &self.template {
            match p {
                TemplatePart::Text(t) => s.push_str(t),
                TemplatePart::Param(i) => {
                    s.push('{');
                    s.push_str(self.params[*i as usize].1.name());
                    s.push('}');
                }
            }
        }
        s
    }
}

/// The TWL rules this engine implements (TextWorld 1.7.0's standard rule set), whitespace
/// normalised. A game's `KB.logic` may hold only these.
pub const SUPPORTED_RULES: [&str; 25] = [
    "lock/c :: $at(P, r) & $at(c, r) & $in(k, I) & $match(k, c) & closed(c) -> locked(c)",
    "unlock/c :: $at(P, r) & $at(c, r) & $in(k, I) & $match(k, c) & locked(c) -> closed(c)",
    "open/c :: $at(P, r) & $at(c, r) & closed(c) -> open(c)",
    "close/c :: $at(P, r) & $at(c, r) & open(c) -> closed(c)",
    "look :: at(P, r) -> at(P, r)",
    "lock/d :: $at(P, r) & $link(r, d, r') & $link(r', d, r) & $in(k, I) & $match(k, d) & closed(d) -> locked(d)",
    "unlock/d :: $at(P, r) & $link(r, d, r') & $link(r', d, r) & $in(k, I) & $match(k, d) & locked(d) -> closed(d)",
    "open/d :: $at(P, r) & $link(r, d, r') & $link(r', d, r) & closed(d) -> open(d) & free(r, r') & free(r', r)",
    "close/d :: $at(P, r) & $link(r, d, r') & $link(r', d, r) & open(d) & free(r, r') & free(r', r) -> closed(d)",
    "examine/d :: at(P, r) & $link(r, d, r') -> at(P, r)",
    "inventory :: at(P, r) -> at(P, r)",
    "take :: $at(P, r) & at(o, r) -> in(o, I)",
    "drop :: $at(P, r) & in(o, I) -> at(o, r)",
    "take/c :: $at(P, r) & $at(c, r) & $open(c) & in(o, c) -> in(o, I)",
    "insert :: $at(P, r) & $at(c, r) & $open(c) & in(o, I) -> in(o, c)",
    "take/s :: $at(P, r) & $at(s, r) & on(o, s) -> in(o, I)",
    "put :: $at(P, r) & $at(s, r) & in(o, I) -> on(o, s)",
    "examine/I :: in(o, I) -> in(o, I)",
    "examine/s :: at(P, r) & $at(s, r) & $on(o, s) -> at(P, r)",
    "examine/c :: at(P, r) & $at(c, r) & $open(c) & $in(o, c) -> at(P, r)",
    "eat :: in(f, I) -> eaten(f)",
    "go/north :: at(P, r) & $north_of(r', r) & $free(r, r') & $free(r', r) -> at(P, r')",
    "go/south :: at(P, r) & $south_of(r', r) & $free(r, r') & $free(r', r) -> at(P, r')",
    "go/east :: at(P, r) & $east_of(r', r) & $free(r, r') & $free(r', r) -> at(P, r')",
    "go/west :: at(P, r) & $west_of(r', r) & $free(r, r') & $free(r', r) -> at(P, r')",
];

/// The command templates and Inform event strings of the supported rules
/// (`name :: "template" :: "event"`).
pub const SUPPORTED_COMMANDS: [(&str, &str); 25] = [
    ("open/c", "open {c}"),
    ("close/c", "close {c}"),
    ("lock/c", "lock {c} with {k}"),
    ("unlock/c", "unlock {c} with {k}"),
    ("look", "look"),
    ("open/d", "open {d}"),
    ("close/d", "close {d}"),
    ("unlock/d", "unlock {d} with {k}"),
    ("lock/d", "lock {d} with {k}"),
    ("examine/d", "examine {d}"),
    ("take", "take {o}"),
    ("drop", "drop {o}"),
    ("take/c", "take {o} from {c}"),
    ("insert", "insert {o} into {c}"),
    ("take/s", "take {o} from {s}"),
    ("put", "put {o} on {s}"),
    ("inventory", "inventory"),
    ("examine/I", "examine {o}"),
    ("examine/s", "examine {o}"),
    ("examine/c", "examine {o}"),
    ("eat", "eat {f}"),
    ("go/north", "go north"),
    ("go/south", "go south"),
    ("go/east", "go east"),
    ("go/west", "go west"),
];

/// Reverse rules of the supported set.
pub const SUPPORTED_REVERSE: [(&str, &str); 15] = [
    ("lock/c", "unlock/c"),
    ("open/c", "close/c"),
    ("look", "look"),
    ("lock/d", "unlock/d"),
    ("open/d", "close/d"),
    ("examine/d", "examine/d"),
    ("inventory", "inventory"),
    ("take", "drop"),
    ("take/c", "insert"),
    ("take/s", "put"),
    ("examine/I", "examine/I"),
    ("examine/s", "examine/s"),
    ("examine/c", "examine/c"),
    ("go/north", "go/south"),
    ("go/west", "go/east"),
];

/// `examine/t`'s rule, command (it is in the `t` type block).
const EXAMINE_T: (&str, &str) = (
    "examine/t :: at(P, r) & $at(t, r) -> at(P, r)",
    "examine {t}",
);

/// The normalised rule text: single spaces, no trailing `;`.
pub fn normalise(s: &str) -> String {
    s.split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
        .trim_end_matches(';')
        .trim()
        .to_string()
}

/// The type of a TWL placeholder: `r'` is an `r`, `d1: d` names its type explicitly.
fn placeholder_type(name: &str) -> Option<Ty> {
    let base = name.trim_end_matches('\'');
    Ty::parse(base)
}

fn parse_atom(text: &str, params: &mut Vec<(String, Ty)>, rule: &str) -> Result<Atom, GameError> {
    let bad = |why: &str| GameError::BadRule {
        rule: rule.to_string(),
        why: why.to_string(),
    };
    let mut t = text.trim();
    let kept = t.starts_with('$');
    if kept {
        t = &t[1..];
    }
    let open = t.find('(').ok_or_else(|| bad("an atom has no `(`"))?;
    let name = &t[..open];
    let inner = t[open + 1..]
        .strip_suffix(')')
        .ok_or_else(|| bad("an atom has no closing `)`"))?;
    let mut args = [NONE; 3];
    let parts: Vec<&str> = inner.split(',').map(str::trim).collect();
    let pred = Pred::parse(name, parts.len()).ok_or_else(|| {
        bad(&format!(
            "unknown predicate `{name}` with {} arguments",
            parts.len()
        ))
    })?;
    for (i, p) in parts.iter().enumerate() {
        let (pname, ty) = match p.split_once(':') {
            Some((n, t)) => (n.trim(), Ty::parse(t.trim())),
            None => (*p, placeholder_type(p)),
        };
        let ty = ty.ok_or_else(|| bad(&format!("placeholder `{p}` has no known type")))?;
        let idx = match params.iter().position(|q| q.0 == pname) {
            Some(i) => i,
            None => {
                params.push((pname.to_string(), ty));
                params.len() - 1
            }
        };
        args[i] = idx as u8;
    }
    Ok(Atom { pred, args, kept })
}

/// Parses one TWL rule definition `name :: a & $b -> c & d`.
pub fn parse_rule(def: &str) -> Result<Rule, GameError> {
    let def = normalise(def);
    let (name, body) = def.split_once("::").ok_or_else(|| GameError::BadRule {
        rule: def.clone(),
        why: "no `::`".into(),
    })?;
    let (pre, post) = body.split_once("->").ok_or_else(|| GameError::BadRule {
        rule: def.clone(),
        why: "no `->`".into(),
    })?;
    let mut params = Vec::new();
    let pre = pre
        .split('&')
        .map(|a| parse_atom(a, &mut params, &def))
        .collect::<Result<Vec<_>, _>>()?;
    let post = post
        .split('&')
        .map(|a| parse_atom(a, &mut params, &def))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Rule {
        name: name.trim().to_string(),
        params,
        pre,
        post,
        template: Vec::new(),
        reverse: None,
    })
}

/// Splits a command template (`take {o} from {c}`) against a rule's placeholders.
pub fn parse_template(rule: &Rule, text: &str) -> Result<Vec<TemplatePart>, GameError> {
    let mut parts = Vec::new();
    let mut rest = text;
    while let Some(open) = rest.find('{') {
        if open > 0 {
            parts.push(TemplatePart::Text(rest[..open].to_string()));
        }
        let close = rest[open..].find('}').ok_or_else(|| GameError::BadRule {
            rule: rule.name.clone(),
            why: format!("template `{text}` has an unclosed `{{`"),
        })? + open;
        let pname = &rest[open + 1..close];
        let idx = rule
            .params
            .iter()
            .position(|p| p.0 == pname)
            .ok_or_else(|| GameError::BadRule {
                rule: rule.name.clone(),
                why: format!("template `{text}` names `{pname}`, not a placeholder of the rule"),
            })?;
        parts.push(TemplatePart::Param(idx as u8));
        rest = &rest[close + 1..];
    }
    if !rest.is_empty() {
        parts.push(TemplatePart::Text(rest.to_string()));
    }
    Ok(parts)
}

/// The rule definitions found in the `rules { ... }` blocks of a `KB.logic` text, normalised.
pub fn rules_in_logic(logic: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut section: Vec<String> = Vec::new();
    for raw in logic.lines() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        if let Some(head) = line.strip_suffix('{') {
            section.push(head.trim().to_string());
            continue;
        }
        if line == "}" {
            section.pop();
            continue;
        }
        if section.last().map(String::as_str) == Some("rules") && line.contains("::") {
            out.push(normalise(line));
        }
    }
    out
}

/// The rules the cooking games (tw-cooking) add to or change in the standard set, with their
/// command templates, as TextWorld 1.7.0's `tw_cooking` logic writes them (`eat` needs the
/// food edible and makes it consumed; `examine/I` is written with `at(o, I)`, so it never
/// applies). `make/recipe/N` uses the alias `player_in_cooking_location(P, r)`, which
/// [`expand_aliases`] replaces by its definition.
pub const COOKING_RULES: [(&str, &str); 20] = [
    ("examine/I :: at(o, I) -> at(o, I)", "examine {o}"),
    ("eat :: in(f, I) & edible(f) -> consumed(f)", "eat {f}"),
    ("drink :: in(f, I) & drinkable(f) -> consumed(f)", "drink {f}"),
    ("slice :: $in(f, I) & $in(o, I) & $sharp(o) & uncut(f) -> sliced(f)", "slice {f} with {o}"),
    ("dice :: $in(f, I) & $in(o, I) & $sharp(o) & uncut(f) -> diced(f)", "dice {f} with {o}"),
    ("chop :: $in(f, I) & $in(o, I) & $sharp(o) & uncut(f) -> chopped(f)", "chop {f} with {o}"),
    ("cook/oven/burned :: $at(P, r) & $at(oven, r) & $in(f, I) & cooked(f) & edible(f) -> burned(f) & inedible(f)", "cook {f} with {oven}"),
    ("cook/oven/cooked/raw :: $at(P, r) & $at(oven, r) & $in(f, I) & raw(f) -> roasted(f) & cooked(f)", "cook {f} with {oven}"),
    ("cook/oven/cooked/needs_cooking :: $at(P, r) & $at(oven, r) & $in(f, I) & needs_cooking(f) & inedible(f) -> roasted(f) & edible(f) & cooked(f)", "cook {f} with {oven}"),
    ("cook/toaster/burned :: $at(P, r) & $at(toaster, r) & $in(f, I) & cooked(f) & edible(f) -> burned(f) & inedible(f)", "cook {f} with {toaster}"),
    ("cook/toaster/cooked/raw :: $at(P, r) & $at(toaster, r) & $in(f, I) & raw(f) -> grilled(f) & cooked(f)", "cook {f} with {toaster}"),
    ("cook/toaster/cooked/needs_cooking :: $at(P, r) & $at(toaster, r) & $in(f, I) & needs_cooking(f) & inedible(f) -> grilled(f) & edible(f) & cooked(f)", "cook {f} with {toaster}"),
    ("cook/stove/burned :: $at(P, r) & $at(stove, r) & $in(f, I) & cooked(f) & edible(f) -> burned(f) & inedible(f)", "cook {f} with {stove}"),
    ("cook/stove/cooked/raw :: $at(P, r) & $at(stove, r) & $in(f, I) & raw(f) -> fried(f) & cooked(f)", "cook {f} with {stove}"),
    ("cook/stove/cooked/needs_cooking :: $at(P, r) & $at(stove, r) & $in(f, I) & needs_cooking(f) & inedible(f) -> fried(f) & edible(f) & cooked(f)", "cook {f} with {stove}"),
    ("make/recipe/1 :: $player_in_cooking_location(P, r) & in(f, I) & $ingredient_1(f) & $out(meal, RECIPE) -> in(meal, I) & edible(meal) & used(f) & raw(meal)", "prepare meal"),
    ("make/recipe/2 :: $player_in_cooking_location(P, r) & in(f, I) & $ingredient_1(f) & in(f', I) & $ingredient_2(f') & $out(meal, RECIPE) -> in(meal, I) & edible(meal) & used(f) & used(f') & raw(meal)", "prepare meal"),
    ("make/recipe/3 :: $player_in_cooking_location(P, r) & in(f, I) & $ingredient_1(f) & in(f', I) & $ingredient_2(f') & in(f'', I) & $ingredient_3(f'') & $out(meal, RECIPE) -> in(meal, I) & edible(meal) & used(f) & used(f') & used(f'') & raw(meal)", "prepare meal"),
    ("make/recipe/4 :: $player_in_cooking_location(P, r) & in(f, I) & $ingredient_1(f) & in(f', I) & $ingredient_2(f') & in(f'', I) & $ingredient_3(f'') & in(f''', I) & $ingredient_4(f''') & $out(meal, RECIPE) -> in(meal, I) & edible(meal) & used(f) & used(f') & used(f'') & used(f''') & raw(meal)", "prepare meal"),
    ("make/recipe/5 :: $player_in_cooking_location(P, r) & in(f, I) & $ingredient_1(f) & in(f', I) & $ingredient_2(f') & in(f'', I) & $ingredient_3(f'') & in(f''', I) & $ingredient_4(f''') & in(f'''', I) & $ingredient_5(f'''') & $out(meal, RECIPE) -> in(meal, I) & edible(meal) & used(f) & used(f') & used(f'') & used(f''') & used(f'''') & raw(meal)", "prepare meal"),
];

/// The rules of the cooking games made with `--drop` (a limited inventory): taking fills one
/// of the player's slots, dropping, putting, inserting, eating and drinking free one.
pub const COOKING_DROP_RULES: [(&str, &str); 12] = [
    ("take :: $at(P, r) & at(o, r) & free(slot) -> in(o, I) & used(slot)", "take {o}"),
    ("drop :: $at(P, r) & in(o, I) & used(slot) -> at(o, r) & free(slot)", "drop {o}"),
    ("take/c :: $at(P, r) & $at(c, r) & $open(c) & in(o, c) & free(slot) -> in(o, I) & used(slot)", "take {o} from {c}"),
    ("insert :: $at(P, r) & $at(c, r) & $open(c) & in(o, I) & used(slot) -> in(o, c) & free(slot)", "insert {o} into {c}"),
    ("take/s :: $at(P, r) & $at(s, r) & on(o, s) & free(slot) -> in(o, I) & used(slot)", "take {o} from {s}"),
    ("put :: $at(P, r) & $at(s, r) & in(o, I) & used(slot) -> on(o, s) & free(slot)", "put {o} on {s}"),
    ("eat :: in(f, I) & edible(f) & used(slot) -> consumed(f) & free(slot)", "eat {f}"),
    ("drink :: in(f, I) & drinkable(f) & used(slot) -> consumed(f) & free(slot)", "drink {f}"),    ("make/recipe/2 :: $player_in_cooking_location(P, r) & in(f, I) & $ingredient_1(f) & in(f', I) & $ingredient_2(f') & $out(meal, RECIPE) & $used(slot) & used(slot') -> in(meal, I) & free(slot') & edible(meal) & used(f) & used(f') & raw(meal)", "prepare meal"),
    ("make/recipe/3 :: $player_in_cooking_location(P, r) & in(f, I) & $ingredient_1(f) & in(f', I) & $ingredient_2(f') & in(f'', I) & $ingredient_3(f'') & $out(meal, RECIPE) & $used(slot) & used(slot') & used(slot'') -> in(meal, I) & free(slot') & free(slot'') & edible(meal) & used(f) & used(f') & used(f'') & raw(meal)", "prepare meal"),
    ("make/recipe/4 :: $player_in_cooking_location(P, r) & in(f, I) & $ingredient_1(f) & in(f', I) & $ingredient_2(f') & in(f'', I) & $ingredient_3(f'') & in(f''', I) & $ingredient_4(f''') & $out(meal, RECIPE) & $used(slot) & used(slot') & used(slot'') & used(slot'') -> in(meal, I) & free(slot') & free(slot'') & free(slot''') & edible(meal) & used(f) & used(f') & used(f'') & used(f''') & raw(meal)", "prepare meal"),
    ("make/recipe/5 :: $player_in_cooking_location(P, r) & in(f, I) & $ingredient_1(f) & in(f', I) & $ingredient_2(f') & in(f'', I) & $ingredient_3(f'') & in(f''', I) & $ingredient_4(f''') & in(f'''', I) & $ingredient_5(f'''') & $out(meal, RECIPE) & $used(slot) & used(slot') & used(slot'') & used(slot''') & used(slot'''') -> in(meal, I) & free(slot') & free(slot'') & free(slot''') & free(slot'''') & edible(meal) & used(f) & used(f') & used(f'') & used(f''') & used(f'''') & raw(meal)", "prepare meal"),
];

/// TWL's derived predicates as the cooking logic defines them, replaced by their definitions
/// (TextWorld expands them when it loads the rules).
pub fn expand_aliases(def: &str) -> String {
    def.replace(
        "player_in_cooking_location(P, r)",
        "at(P, r) & $cooking_location(r, RECIPE)",
    )
}

/// Every rule definition this engine implements with its command template: the standard set,
/// then the cooking games' additions.
fn known_rules() -> Vec<(&'static str, &'static str)> {
    let mut v: Vec<(&str, &str)> = SUPPORTED_RULES
        .iter()
        .map(|d| {
            let name = d.split("::").next().unwrap_or("").trim();
            let t = SUPPORTED_COMMANDS
                .iter()
                .find(|c| c.0 == name)
                .map(|c| c.1)
                .expect("every built-in rule has a template");
            (*d, t)
        })
        .collect();
    v.push(EXAMINE_T);
    v.extend(COOKING_RULES);
    v.extend(COOKING_DROP_RULES);
    v
}

fn build_rules(defs: &[(&str, &str)]) -> Vec<Rule> {
    let mut rules: Vec<Rule> = defs
        .iter()
        .map(|(d, t)| {
            let mut r = parse_rule(&expand_aliases(d)).expect("the built-in rules parse");
            r.template = parse_template(&r, t).expect("the built-in templates parse");
            r
        })
        .collect();
    for (a, b) in SUPPORTED_REVERSE {
        let ia = rules.iter().position(|r| r.name == a);
        let ib = rules.iter().position(|r| r.name == b);
        if let (Some(ia), Some(ib)) = (ia, ib) {
            rules[ia].reverse = Some(ib);
            rules[ib].reverse = Some(ia);
        }
    }
    rules
}

/// The standard rule set as parsed rules, with their templates and reverses.
pub fn standard_rules() -> Vec<Rule> {
    let known = known_rules();
    build_rules(&known[..SUPPORTED_RULES.len() + 1])
}

/// The rules of a game's `KB.logic` (the standard set when it has none), in the engine's
/// fixed order (the standard set's, then the cooking additions'), with templates and
/// reverses. Every rule must be one this engine implements, word for word.
pub fn game_rules(logic: Option<&str>) -> Result<Vec<Rule>, GameError> {
    let Some(logic) = logic else {
        return Ok(standard_rules());
    };
    check_supported(logic)?;
    let present = rules_in_logic(logic);
    let defs: Vec<(&str, &str)> = known_rules()
        .into_iter()
        .filter(|(d, _)| present.contains(&normalise(d)))
        .collect();
    Ok(build_rules(&defs))
}

/// Checks that every rule of a game's `KB.logic` is one this engine implements, word for word.
pub fn check_supported(logic: &str) -> Result<(), GameError> {
    let found = rules_in_logic(logic);
    if found.is_empty() {
        return Err(GameError::UnsupportedRules {
            rules: vec!["(KB.logic holds no `rules { ... }` block)".into()],
        });
    }
    let supported: Vec<String> = known_rules().iter().map(|k| normalise(k.0)).collect();
    let unknown: Vec<String> = found
        .into_iter()
        .filter(|r| !supported.contains(r))
        .collect();
    if unknown.is_empty() {
        Ok(())
    } else {
        Err(GameError::UnsupportedRules { rules: unknown })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn types_follow_the_hierarchy() {
        assert!(Ty::K.is_a(Ty::O) && Ty::K.is_a(Ty::T) && Ty::C.is_a(Ty::T));
        assert!(!Ty::C.is_a(Ty::O) && !Ty::R.is_a(Ty::T) && !Ty::O.is_a(Ty::K));
    }

    #[test]
    fn rules_parse_with_placeholders_in_first_appearance_order() {
        let r = parse_rule("take/c :: $at(P, r) & $at(c, r) & $open(c) & in(o, c) -> in(o, I);")
            .unwrap();
        let names: Vec<&str> = r.params.iter().map(|p| p.0.as_str()).collect();
        assert_eq!(names, ["P", "r", "c", "o", "I"]);
        assert!(r.pre[0].kept && !r.pre[3].kept);
        let g = parse_rule("go/north :: at(P, r) & $north_of(r', r) -> at(P, r')").unwrap();
        assert_eq!(g.params[2], ("r'".to_string(), Ty::R));
    }

    #[test]
    fn unknown_rules_are_rejected() {
        let logic = "type t {\n rules {\n  fly :: at(P, r) -> at(P, r);\n }\n}";
        let e = check_supported(logic).unwrap_err().to_string();
        assert!(e.contains("fly :: at(P, r) -> at(P, r)"), "{e}");
    }

    #[test]
    fn facts_pack_and_unpack() {
        let f = Fact::new(Pred::Link, [3, 7, 200]);
        assert_eq!(
            (f.pred(), f.arg(0), f.arg(1), f.arg(2)),
            (Pred::Link, 3, 7, 200)
        );
    }
}
