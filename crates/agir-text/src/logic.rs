//! The logic of TextWorld games (§3 of the model notes): types with their hierarchy, predicates,
//! facts packed into integers, and rules parsed from the TWL rule language of `KB.logic`.
//!
//! Only the rule set that tw-make writes is supported, because the game's text and parser
//! behaviour (Inform 7's side) is implemented per rule: [`check_supported`] rejects any other.

use std::fmt;

use crate::error::GameError;

/// An entity's index in its game (the order of the game's `infos`).
pub type EntityId = u8;

/// Entity types: `t > o > {k, f}`, `t > {c, s, d}`, and the untyped `r`, `P`, `I`.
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
        }
    }

    fn parent(self) -> Option<Ty> {
        match self {
            Ty::O | Ty::C | Ty::S | Ty::D => Some(Ty::T),
            Ty::K | Ty::F => Some(Ty::O),
            _ => None,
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
}

const PREDS: [(Pred, &str, u8); 19] = [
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
];

impl Pred {
    /// Parses a predicate name.
    pub fn parse(s: &str) -> Option<Pred> {
        PREDS.iter().find(|p| p.1 == s).map(|p| p.0)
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
    let pred = Pred::parse(name).ok_or_else(|| bad(&format!("unknown predicate `{name}`")))?;
    let inner = t[open + 1..]
        .strip_suffix(')')
        .ok_or_else(|| bad("an atom has no closing `)`"))?;
    let mut args = [NONE; 3];
    let parts: Vec<&str> = inner.split(',').map(str::trim).collect();
    if parts.len() != pred.arity() {
        return Err(bad(&format!("`{name}` takes {} arguments", pred.arity())));
    }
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

/// The standard rule set as parsed rules, with their templates and reverses.
pub fn standard_rules() -> Vec<Rule> {
    let mut defs: Vec<&str> = SUPPORTED_RULES.to_vec();
    defs.push(EXAMINE_T.0);
    let mut rules: Vec<Rule> = defs
        .iter()
        .map(|d| parse_rule(d).expect("the built-in rules parse"))
        .collect();
    for r in rules.iter_mut() {
        let t = SUPPORTED_COMMANDS
            .iter()
            .chain(std::iter::once(&("examine/t", EXAMINE_T.1)))
            .find(|c| c.0 == r.name)
            .map(|c| c.1)
            .expect("every built-in rule has a template");
        r.template = parse_template(r, t).expect("the built-in templates parse");
    }
    for (a, b) in SUPPORTED_REVERSE {
        let ia = rules.iter().position(|r| r.name == a).expect("known rule");
        let ib = rules.iter().position(|r| r.name == b).expect("known rule");
        rules[ia].reverse = Some(ib);
        rules[ib].reverse = Some(ia);
    }
    rules
}

/// Checks that every rule of a game's `KB.logic` is one this engine implements, word for word.
pub fn check_supported(logic: &str) -> Result<(), GameError> {
    let found = rules_in_logic(logic);
    if found.is_empty() {
        return Err(GameError::UnsupportedRules {
            rules: vec!["(KB.logic holds no `rules { ... }` block)".into()],
        });
    }
    let supported: Vec<String> = SUPPORTED_RULES
        .iter()
        .chain(std::iter::once(&EXAMINE_T.0))
        .map(|s| normalise(s))
        .collect();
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
