//! The text the game prints (§5 of the model notes): Inform 7 text substitutions in `desc`s,
//! lists of things, room descriptions, inventory, the reset banner and the end-of-game text.

use crate::error::GameError;
use crate::game::Game;
use crate::logic::{EntityId, Pred, Ty};
use crate::state::World;

/// The ASCII "TextWorld" banner printed on reset (before the objective).
pub const BANNER: &str = include_str!("banner.txt");

/// `*** You lost! ***`, centred as [`THE_END`] is (Inform's `center` on the same width).
pub const YOU_LOST: &str =
    "                                                      *** You lost! ***";
/// `*** The End ***` centred as Inform prints it on an 80-column screen... as jericho records it.
pub const THE_END: &str = "                                                       *** The End ***";

/// The question asked once the game is over.
pub const END_QUESTION: &str =
    "Would you like to RESTART, RESTORE a saved game, QUIT or UNDO the last command?";

/// A condition of an `[if ...]` substitution.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Cond {
    /// `X is open` (or bare `open` for the described thing).
    Open(EntityId),
    /// `X is closed`: true for locked things too, as in Inform.
    Closed(EntityId),
    /// `X is locked`.
    Locked(EntityId),
    /// `there is something in X` / `on X`.
    Something(Pred, EntityId),
    /// `there is nothing on X` / `X contains nothing`.
    Nothing(Pred, EntityId),
    /// All of these.
    And(Vec<Cond>),
}

/// A piece of Inform text.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Node {
    /// Literal text.
    Text(String),
    /// `[a list of things in/on X]`.
    List(Pred, EntityId),
    /// `[noun]`: the thing the text describes, named as while examining it.
    Noun(EntityId),
    /// `[if C]...[else if C]...[otherwise]...[end if]`.
    If(Vec<(Cond, Vec<Node>)>, Vec<Node>),
}

fn parse_cond(s: &str, this: EntityId, id_of: &dyn Fn(&str) -> Option<EntityId>) -> Option<Cond> {
    let parts: Vec<&str> = s.split(" and ").map(str::trim).collect();
    if parts.len() > 1 {
        return parts
            .iter()
            .map(|p| parse_cond(p, this, id_of))
            .collect::<Option<Vec<_>>>()
            .map(Cond::And);
    }
    let ent = |w: &str| id_of(w.trim_start_matches("the ").trim());
    match s {
        "open" => return Some(Cond::Open(this)),
        "closed" => return Some(Cond::Closed(this)),
        "locked" => return Some(Cond::Locked(this)),
        _ => {}
    }
    if let Some(x) = s.strip_suffix(" is open") {
        return ent(x).map(Cond::Open);
    }
    if let Some(x) = s.strip_suffix(" is closed") {
        return ent(x).map(Cond::Closed);
    }
    if let Some(x) = s.strip_suffix(" is locked") {
        return ent(x).map(Cond::Locked);
    }
    for (prefix, p, some) in [
        ("there is something in ", Pred::In, true),
        ("there is something on ", Pred::On, true),
        ("there is nothing in ", Pred::In, false),
        ("there is nothing on ", Pred::On, false),
    ] {
        if let Some(x) = s.strip_prefix(prefix) {
            return ent(x).map(|e| {
                if some {
                    Cond::Something(p, e)
                } else {
                    Cond::Nothing(p, e)
                }
            });
        }
    }
    if let Some(x) = s.strip_suffix(" contains nothing") {
        return ent(x).map(|e| Cond::Nothing(Pred::In, e));
    }
    None
}

/// The deepest nesting of `[if]`s a text may have.
pub const MAX_IF_DEPTH: usize = 32;

/// Inform's quotation marks: in a text literal a single quote prints as a double quote, unless
/// letters stand on both sides of it (an apostrophe: `don't`). TextWorld's descriptions and
/// objective are Inform text literals (`a technique you call 'looking.'` prints with `"`).
pub fn inform_quotes(s: &str) -> std::borrow::Cow<'_, str> {
    if !s.contains('\'') {
        return std::borrow::Cow::Borrowed(s);
    }
    let chars: Vec<char> = s.chars().collect();
    let letter = |i: Option<usize>| {
        i.and_then(|i| chars.get(i))
            .is_some_and(|c| c.is_alphabetic())
    };
    let out = chars
        .iter()
        .enumerate()
        .map(|(i, &c)| {
            if c == '\'' && !(letter(i.checked_sub(1)) && letter(Some(i + 1))) {
                '"'
            } else {
                c
            }
        })
        .collect();
    std::borrow::Cow::Owned(out)
}

/// Parses Inform text with substitutions. `id_of` resolves entity ids (`c_0`).
pub fn parse_text(
    text: &str,
    owner: &str,
    this: EntityId,
    id_of: &dyn Fn(&str) -> Option<EntityId>,
) -> Result<Vec<Node>, GameError> {
    // A stack of open `[if]`s: (branches so far, current condition, current body).
    struct Open {
        branches: Vec<(Cond, Vec<Node>)>,
        cond: Option<Cond>,
        body: Vec<Node>,
    }
    let bad = |tag: &str| GameError::UnsupportedText {
        id: owner.to_string(),
        tag: tag.to_string(),
    };
    let mut top: Vec<Node> = Vec::new();
    let mut stack: Vec<Open> = Vec::new();
    let mut rest = text;
    fn push(stack: &mut [Open], top: &mut Vec<Node>, n: Node) {
        match stack.last_mut() {
            Some(o) => o.body.push(n),
            None => top.push(n),
        }
    }
    while !rest.is_empty() {
        let Some(open) = rest.find('[') else {
            push(&mut stack, &mut top, Node::Text(rest.to_string()));
            break;
        };
        if open > 0 {
            push(&mut stack, &mut top, Node::Text(rest[..open].to_string()));
        }
        let close = rest[open..].find(']').ok_or_else(|| bad(&rest[open..]))? + open;
        let tag = rest[open + 1..close].trim();
        rest = &rest[close + 1..];
        if let Some(c) = tag.strip_prefix("if ") {
            // Parsed text is rendered, cloned and dropped recursively: a bound on the nesting
            // keeps a hostile desc from overflowing the stack (tw-make nests two deep).
            if stack.len() >= MAX_IF_DEPTH {
                return Err(GameError::TextTooDeep {
                    id: owner.to_string(),
                    max: MAX_IF_DEPTH,
                });
            }
            let cond = parse_cond(c.trim(), this, id_of).ok_or_else(|| bad(tag))?;
            stack.push(Open {
                branches: Vec::new(),
                cond: Some(cond),
                body: Vec::new(),
            });
        } else if let Some(c) = tag.strip_prefix("else if ") {
            let cond = parse_cond(c.trim(), this, id_of).ok_or_else(|| bad(tag))?;
            let o = stack.last_mut().ok_or_else(|| bad(tag))?;
            let prev = o.cond.take().ok_or_else(|| bad(tag))?;
            o.branches.push((prev, std::mem::take(&mut o.body)));
            o.cond = Some(cond);
        } else if tag == "otherwise" || tag == "else" {
            let o = stack.last_mut().ok_or_else(|| bad(tag))?;
            let prev = o.cond.take().ok_or_else(|| bad(tag))?;
            o.branches.push((prev, std::mem::take(&mut o.body)));
        } else if tag == "end if" {
            let mut o = stack.pop().ok_or_else(|| bad(tag))?;
            let otherwise = match o.cond.take() {
                Some(c) => {
                    o.branches.push((c, o.body));
                    Vec::new()
                }
                None => o.body,
            };
            push(&mut stack, &mut top, Node::If(o.branches, otherwise));
        } else if tag == "noun" {
            push(&mut stack, &mut top, Node::Noun(this));
        } else if let Some(x) = tag.strip_prefix("a list of things in ") {
            let e = id_of(x.trim_start_matches("the ")).ok_or_else(|| bad(tag))?;
            push(&mut stack, &mut top, Node::List(Pred::In, e));
        } else if let Some(x) = tag.strip_prefix("a list of things on ") {
            let e = id_of(x.trim_start_matches("the ")).ok_or_else(|| bad(tag))?;
            push(&mut stack, &mut top, Node::List(Pred::On, e));
        } else {
            return Err(bad(tag));
        }
    }
    if !stack.is_empty() {
        return Err(bad("if (no [end if])"));
    }
    Ok(top)
}

fn eval(c: &Cond, world: &World) -> bool {
    match c {
        Cond::Open(e) => world.holds(Pred::Open, *e, crate::logic::NONE),
        Cond::Closed(e) => {
            world.holds(Pred::Closed, *e, crate::logic::NONE)
                || world.holds(Pred::Locked, *e, crate::logic::NONE)
        }
        Cond::Locked(e) => world.holds(Pred::Locked, *e, crate::logic::NONE),
        Cond::Something(p, e) => world.with_pred(*p).iter().any(|f| f.arg(1) == *e),
        Cond::Nothing(p, e) => !world.with_pred(*p).iter().any(|f| f.arg(1) == *e),
        Cond::And(cs) => cs.iter().all(|c| eval(c, world)),
    }
}

/// Renders parsed text into `out`.
pub fn render(nodes: &[Node], game: &Game, world: &World, out: &mut String) {
    for n in nodes {
        match n {
            Node::Text(t) => out.push_str(t),
            Node::List(p, e) => {
                let mut things = Vec::new();
                world.contents(*p, *e, &mut things);
                list(game, world, &things, out);
            }
            Node::Noun(e) => {
                food_state(game, world, *e, out);
                out.push_str(game.name(*e));
            }
            Node::If(branches, otherwise) => match branches.iter().find(|(c, _)| eval(c, world)) {
                Some((_, body)) => render(body, game, world, out),
                None => render(otherwise, game, world, out),
            },
        }
    }
}

/// `a X`, `a X and a Y`, `a X, a Y and a Z` (Inform's list writer, no serial comma), foods
/// named with their state (see [`food_state`]).
pub fn list(game: &Game, world: &World, things: &[EntityId], out: &mut String) {
    for (i, &e) in things.iter().enumerate() {
        if i > 0 {
            out.push_str(if i + 1 == things.len() { " and " } else { ", " });
        }
        // Inform picks `a` or `an` from the first letter it prints, the food's state included
        // (`an orange bell pepper`, `a roasted orange bell pepper`), unless the game gives the
        // article.
        let at = out.len();
        food_state(game, world, e, out);
        let article = match out[at..].chars().next() {
            Some(c) if !game.explicit_article(e) => {
                if "aeiouAEIOU".contains(c) {
                    "an "
                } else {
                    "a "
                }
            }
            _ => "",
        };
        if article.is_empty() {
            out.insert_str(at, game.indefinite(e));
            out.insert(at + game.indefinite(e).len(), ' ');
        } else {
            out.insert_str(at, article);
        }
        out.push_str(game.name(e));
    }
}

/// The words the cooking games' Inform prints before a food's name while looking, examining,
/// listing contents or taking inventory: how it was cut (`sliced `), then `raw ` when it
/// needs cooking, else `burned `, else how it was cooked (`fried `). Nothing for other things
/// and for uncut, uncooked food (the article stays the name's own: `a raw red potato`).
pub fn food_state(game: &Game, world: &World, e: EntityId, out: &mut String) {
    if game.ty(e).kind() != Ty::F {
        return;
    }
    let has = |p: Pred| world.holds(p, e, crate::logic::NONE);
    if let Some(c) = cutting_of(world, e) {
        out.push_str(c);
        out.push(' ');
    }
    if has(Pred::NeedsCooking) {
        out.push_str("raw ");
    } else if has(Pred::Burned) {
        out.push_str("burned ");
    } else if let Some(c) = cooking_of(world, e) {
        out.push_str(c);
        out.push(' ');
    }
}

/// Inform's `type of cooking` of a food or an ingredient other than `raw` (its default):
/// `grilled`, `roasted` or `fried`, from the facts.
pub fn cooking_of(world: &World, e: EntityId) -> Option<&'static str> {
    first_held(
        world,
        e,
        [
            (Pred::Grilled, "grilled"),
            (Pred::Roasted, "roasted"),
            (Pred::Fried, "fried"),
        ],
    )
}

/// Inform's `type of cutting` other than `uncut` (its default): `sliced`, `diced` or
/// `chopped`, from the facts.
pub fn cutting_of(world: &World, e: EntityId) -> Option<&'static str> {
    first_held(
        world,
        e,
        [
            (Pred::Sliced, "sliced"),
            (Pred::Diced, "diced"),
            (Pred::Chopped, "chopped"),
        ],
    )
}

/// The word of the first of `values` whose predicate holds of `e`.
fn first_held(
    world: &World,
    e: EntityId,
    values: [(Pred, &'static str); 3],
) -> Option<&'static str> {
    values
        .into_iter()
        .find(|(p, _)| world.holds(*p, e, crate::logic::NONE))
        .map(|(_, w)| w)
}

/// Whether [`food_state`] prints anything for `e` (without building the text).
pub fn has_food_state(game: &Game, world: &World, e: EntityId) -> bool {
    game.ty(e).kind() == Ty::F
        && (cutting_of(world, e).is_some()
            || world.holds(Pred::NeedsCooking, e, crate::logic::NONE)
            || world.holds(Pred::Burned, e, crate::logic::NONE)
            || cooking_of(world, e).is_some())
}

/// Drops the spaces Inform does not print at the start of a line.
pub fn drop_line_leading_spaces(s: &mut String) {
    if !s.contains("\n ") {
        return;
    }
    let mut out = String::with_capacity(s.len());
    let mut after_newline = false;
    for ch in s.chars() {
        if ch == ' ' && after_newline {
            continue;
        }
        after_newline = ch == '\n';
        out.push(ch);
    }
    *s = out;
}

/// `-= Room Name =-\n{desc}` plus the things on the floor: what `look` prints. Returns whether
/// things on the floor were listed (the text then ends with them).
pub fn room_description(game: &Game, world: &World, room: EntityId, out: &mut String) -> bool {
    room_title(game.name(room), out);
    out.push('\n');
    let mut body = String::new();
    if let Some(d) = game.desc(room) {
        render(d, game, world, &mut body);
    }
    drop_line_leading_spaces(&mut body);
    out.push_str(&body);
    let mut things = Vec::new();
    world.contents(Pred::At, room, &mut things);
    things.retain(|&e| game.ty(e).is_portable());
    if !things.is_empty() {
        out.push_str("\n\nThere is ");
        list(game, world, &things, out);
        out.push_str(" on the floor.");
    }
    !things.is_empty()
}

/// A room's printed name as TextWorld declares it: `-= Kitchen =-`.
pub fn room_title(name: &str, out: &mut String) {
    out.push_str("-= ");
    title_case(name, out);
    out.push_str(" =-");
}

fn title_case(s: &str, out: &mut String) {
    let mut up = true;
    for ch in s.chars() {
        if up {
            out.extend(ch.to_uppercase());
        } else {
            out.push(ch);
        }
        up = ch == ' ' || ch == '-';
    }
}

/// `You are carrying: a X and a Y.` / `You are carrying nothing.`
pub fn inventory(game: &Game, world: &World, out: &mut String) {
    let mut things = Vec::new();
    world.contents(Pred::In, game.inventory_entity(), &mut things);
    if things.is_empty() {
        out.push_str("You are carrying nothing.");
    } else {
        out.push_str("You are carrying: ");
        list(game, world, &things, out);
        out.push('.');
    }
}

/// What `examine X` prints: the desc, then what an open container or a supporter holds.
pub fn examine(game: &Game, world: &World, e: EntityId, out: &mut String) {
    let start = out.len();
    let mut body = String::new();
    if let Some(d) = game.desc(e) {
        // TextWorld writes a thing's description with `[line break]`s, after which Inform
        // keeps the spaces (a room's description keeps its literal line breaks, after which
        // it drops them).
        render(d, game, world, &mut body);
    }
    if body.trim().is_empty() {
        // Inform's "examine undescribed things" rule: no description, or an empty one.
        out.push_str("You see nothing special about the ");
        food_state(game, world, e, out);
        out.push_str(game.name(e));
        out.push('.');
    } else {
        out.push_str(body.trim());
    }
    let ty = game.ty(e).kind();
    let holds = match ty {
        Ty::C if world.holds(Pred::Open, e, crate::logic::NONE) => Some((Pred::In, "In")),
        Ty::S => Some((Pred::On, "On")),
        _ => None,
    };
    if let Some((p, word)) = holds {
        let mut things = Vec::new();
        world.contents(p, e, &mut things);
        if !things.is_empty() {
            if out.len() > start {
                out.push_str("\n\n");
            }
            out.push_str(word);
            out.push_str(" the ");
            out.push_str(game.name(e));
            out.push_str(if things.len() == 1 { " is " } else { " are " });
            list(game, world, &things, out);
            out.push('.');
        }
    }
}

/// `Your score has just gone up by one point.` (Inform's notification, in words).
pub fn score_notice(delta: i64, out: &mut String) {
    const WORDS: [&str; 13] = [
        "zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten",
        "eleven", "twelve",
    ];
    let n = delta.unsigned_abs() as usize;
    let words = WORDS
        .get(n)
        .map(|w| w.to_string())
        .unwrap_or_else(|| n.to_string());
    if delta > 0 {
        out.push_str("Your score has just gone up by ");
    } else {
        out.push_str("Your score changed by ");
    }
    out.push_str(&words);
    out.push_str(if n == 1 { " point." } else { " points." });
}

/// The end of a lost game (a quest's losing condition held): Inform's obituary, centred on the
/// same line width as [`THE_END`], the score and the final question.
pub fn lost_text(score: i64, max_score: i64, turns: u32, out: &mut String) {
    out.push_str(YOU_LOST);
    out.push_str(&format!(
        "\n\nYou scored {score} out of a possible {max_score}, in {turns} turns.\n\n\n"
    ));
    out.push_str(END_QUESTION);
}

/// The text after the score notification when the game is won.
pub fn won_text(score: i64, max_score: i64, turns: u32, out: &mut String) {
    out.push_str("\n\n\n");
    out.push_str(THE_END);
    out.push_str(&format!(
        "\n\nYou scored {score} out of a possible {max_score}, in {turns} turns.\n\n\n"
    ));
    out.push_str(END_QUESTION);
}
