//! Free-text commands, parsed the way Inform 7's parser does (§5.2 of the model notes).
//!
//! Parsing has two stages. [`Game::parse`] reads the verb and turns the other words into
//! dictionary ids; it needs no state, so a fixed action list is parsed once. [`resolve`] then
//! matches the words against the things in scope: each word of a thing's name is one of its
//! dictionary words, a noun is the thing that matches the most consecutive words, and words left
//! over give Inform's "I only understood you as far as..." (or "I didn't understand that
//! sentence." where the verb needs a preposition there).

use crate::game::{dict_word, Game};
use crate::logic::{EntityId, Pred};
use crate::state::World;

/// A compass direction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Dir {
    /// North.
    North,
    /// South.
    South,
    /// East.
    East,
    /// West.
    West,
}

impl Dir {
    fn parse(w: &str) -> Option<Dir> {
        Some(match w {
            "north" | "n" => Dir::North,
            "south" | "s" => Dir::South,
            "east" | "e" => Dir::East,
            "west" | "w" => Dir::West,
            _ => return None,
        })
    }
    /// Index in north, south, east, west order.
    pub fn index(self) -> usize {
        self as usize
    }
}

/// The action a command asks for (Inform's action, before its nouns are resolved).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Verb {
    /// `go north`, `north`, `n`.
    Go(Dir),
    /// `look`, `l`.
    Look,
    /// `inventory`, `i`.
    Inventory,
    /// `examine X`, `x X`.
    Examine,
    /// `take X` / `take X from Y`.
    Take,
    /// `drop X`.
    Drop,
    /// `open X`.
    Open,
    /// `close X`.
    Close,
    /// `lock X with K`.
    Lock,
    /// `unlock X with K`.
    Unlock,
    /// `put X on S` (`put X in C` is [`Verb::Insert`]).
    Put,
    /// `insert X into C`.
    Insert,
    /// `eat X`.
    Eat,
    /// `wait`, `z`.
    Wait,
    /// `drink X` (cooking games).
    Drink,
    /// `slice X with K` (cooking games).
    Slice,
    /// `dice X with K` (cooking games).
    Dice,
    /// `chop X with K` (cooking games).
    Chop,
    /// `cut X`: Inform's cutting, which the cooking games answer by asking how.
    Cut,
    /// `cook X with H` (also `in`, `on`, `using`; cooking games).
    Cook,
    /// `prepare meal` (cooking games).
    Prepare,
    /// An empty command.
    Empty,
    /// A first word that is not a verb.
    Unknown,
}

/// One word of a command: its dictionary form and its id in the game's vocabulary.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Word {
    /// Lower case, at most 9 characters (the Z-machine dictionary).
    pub text: String,
    /// Vocabulary id, or `u16::MAX` for a word no name has.
    pub vocab: u16,
}

/// A command with its verb read and its words looked up; resolve it against a state with
/// [`resolve`] (or step it with [`crate::Session::step_parsed`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParsedCommand {
    /// The verb.
    pub verb: Verb,
    /// The verb as typed (used in "I only understood you as far as wanting to ...").
    pub verb_word: String,
    /// The words after the verb.
    pub words: Vec<Word>,
}

/// A command whose nouns name things in scope.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Resolved {
    /// The action.
    pub verb: Verb,
    /// First noun.
    pub noun: Option<EntityId>,
    /// Second noun.
    pub second: Option<EntityId>,
    /// `examine north` and the like.
    pub direction: Option<Dir>,
    /// What Inform chose among equally good matches, printed in brackets before the answer:
    /// `the passkey` or `the passkey into the box`.
    pub inferred: Option<String>,
}

/// A parser error: Inform answers it without taking a turn.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ParseError {
    /// `You can't see any such thing.`
    CantSee,
    /// `That's not a verb I recognise.`
    NotAVerb,
    /// `I beg your pardon?`
    Pardon,
    /// `I only understood you as far as wanting to ...` (the text after "wanting to ").
    OnlyUnderstood(String),
    /// `I didn't understand that sentence.`
    NotUnderstood,
    /// `Which do you mean, the X or the Y?`
    WhichOne(Vec<EntityId>),
    /// `What do you want to <verb>?` and the like (a noun is missing).
    Missing(String),
}

impl ParseError {
    /// The message Inform prints.
    pub fn message(&self, game: &Game) -> String {
        match self {
            ParseError::CantSee => "You can't see any such thing.".into(),
            ParseError::NotAVerb => "That's not a verb I recognise.".into(),
            ParseError::Pardon => "I beg your pardon?".into(),
            ParseError::OnlyUnderstood(s) => {
                format!("I only understood you as far as wanting to {s}.")
            }
            ParseError::NotUnderstood => "I didn't understand that sentence.".into(),
            ParseError::WhichOne(es) => {
                let mut s = String::from("Which do you mean, ");
                for (i, e) in es.iter().enumerate() {
                    if i > 0 {
                        s.push_str(if i + 1 == es.len() { " or " } else { ", " });
                    }
                    s.push_str(&game.the(*e));
                }
                s.push('?');
                s
            }
            ParseError::Missing(s) => s.clone(),
        }
    }
}

impl Game {
    /// Reads a command's verb and looks its words up (no state needed).
    pub fn parse(&self, command: &str) -> ParsedCommand {
        let lower = command.trim().to_lowercase();
        let mut words = lower.split_whitespace();
        let Some(first) = words.next() else {
            return ParsedCommand {
                verb: Verb::Empty,
                verb_word: String::new(),
                words: Vec::new(),
            };
        };
        let mut rest: Vec<&str> = words.collect();
        let mut verb_word = first.to_string();
        let verb = match first {
            "go" | "walk" | "run" => match rest.first().and_then(|w| Dir::parse(w)) {
                Some(d) if rest.len() == 1 => {
                    rest.clear();
                    Verb::Go(d)
                }
                _ => Verb::Unknown,
            },
            w if Dir::parse(w).is_some() && rest.is_empty() => {
                Verb::Go(Dir::parse(w).unwrap_or(Dir::North))
            }
            "look" | "l" => {
                if rest.first() == Some(&"at") {
                    rest.remove(0);
                    verb_word = "examine".into();
                    Verb::Examine
                } else {
                    Verb::Look
                }
            }
            "inventory" | "i" | "inv" => Verb::Inventory,
            "examine" | "x" | "check" | "describe" | "watch" => Verb::Examine,
            "take" | "get" | "carry" | "hold" => Verb::Take,
            "pick" if rest.first() == Some(&"up") => {
                rest.remove(0);
                verb_word = "pick up".into();
                Verb::Take
            }
            "drop" | "discard" => Verb::Drop,
            "open" => Verb::Open,
            "close" | "shut" => Verb::Close,
            "lock" => Verb::Lock,
            "unlock" => Verb::Unlock,
            "put" => Verb::Put,
            "insert" => Verb::Insert,
            "eat" => Verb::Eat,
            "wait" | "z" => Verb::Wait,
            // The cooking games' verbs: TextWorld's cooking logic declares them in Inform.
            "drink" if self.cooking => Verb::Drink,
            "slice" if self.cooking => Verb::Slice,
            "dice" if self.cooking => Verb::Dice,
            "chop" if self.cooking => Verb::Chop,
            "cut" if self.cooking => Verb::Cut,
            "cook" if self.cooking => Verb::Cook,
            "prepare" if self.cooking => Verb::Prepare,
            _ => Verb::Unknown,
        };
        let words = rest
            .iter()
            .map(|w| {
                let text = dict_word(w);
                let vocab = self
                    .vocab
                    .iter()
                    .position(|v| *v == text)
                    .map(|i| i as u16)
                    .unwrap_or(u16::MAX);
                Word { text, vocab }
            })
            .collect();
        ParsedCommand {
            verb,
            verb_word,
            words,
        }
    }
}

/// How a verb's grammar lines look: does it have a one-noun line, and which prepositions
/// introduce a second noun (with the action each gives).
fn grammar(verb: Verb) -> (bool, &'static [(&'static str, Verb)]) {
    match verb {
        Verb::Take => (true, &[("from", Verb::Take), ("off", Verb::Take)]),
        Verb::Examine
        | Verb::Drop
        | Verb::Open
        | Verb::Close
        | Verb::Eat
        | Verb::Drink
        | Verb::Cut => (true, &[]),
        Verb::Slice => (false, &[("with", Verb::Slice), ("using", Verb::Slice)]),
        Verb::Dice => (false, &[("with", Verb::Dice), ("using", Verb::Dice)]),
        Verb::Chop => (false, &[("with", Verb::Chop), ("using", Verb::Chop)]),
        Verb::Cook => (
            false,
            &[
                ("with", Verb::Cook),
                ("in", Verb::Cook),
                ("on", Verb::Cook),
                ("using", Verb::Cook),
            ],
        ),
        Verb::Lock => (false, &[("with", Verb::Lock)]),
        Verb::Unlock => (false, &[("with", Verb::Unlock)]),
        Verb::Put => (
            false,
            &[
                ("on", Verb::Put),
                ("onto", Verb::Put),
                ("in", Verb::Insert),
                ("into", Verb::Insert),
                ("inside", Verb::Insert),
            ],
        ),
        Verb::Insert => (false, &[("into", Verb::Insert), ("in", Verb::Insert)]),
        _ => (false, &[]),
    }
}

/// The things in `scope` matching the most consecutive words from `words[0]` (all of them when
/// several tie), and how many words they match.
fn candidates(
    game: &Game,
    words: &[Word],
    scope: &[EntityId],
) -> Result<(Vec<EntityId>, usize), ParseError> {
    let mut best = 0usize;
    let mut which: Vec<EntityId> = Vec::new();
    for &e in scope {
        let vocab = &game.entities[e as usize].words;
        let n = words
            .iter()
            .take_while(|w| w.vocab != u16::MAX && vocab.contains(&w.vocab))
            .count();
        if n > best {
            best = n;
            which.clear();
            which.push(e);
        } else if n == best && n > 0 {
            which.push(e);
        }
    }
    if which.is_empty() {
        Err(ParseError::CantSee)
    } else {
        Ok((which, best))
    }
}

/// Which things a grammar token prefers (Inform's `[something preferably held]`, and its
/// "very unlikely to mean taking what's already carried" rule).
#[derive(Clone, Copy, PartialEq, Eq)]
enum Prefer {
    Any,
    Held,
    NotHeld,
}

/// Inform's choice among things that match equally well: the token's preference first, then
/// TextWorld's "does the player mean" rule (a thing whose printed name appears in the command,
/// compared case-sensitively, is likely). `likely` is `None` when that rule cannot decide.
fn choose(
    game: &Game,
    world: &World,
    mut cands: Vec<EntityId>,
    prefer: Prefer,
    likely: Option<&dyn Fn(EntityId) -> bool>,
) -> Result<(EntityId, bool), ParseError> {
    if cands.len() == 1 {
        return Ok((cands[0], false));
    }
    let inv = game.inventory_entity();
    let held = |e: &EntityId| world.holds(Pred::In, *e, inv);
    // TextWorld's rule runs before the Standard Rules' "very unlikely to mean taking what's
    // already carried" (`take passkey` with a held `passkey` and a `cuboid passkey` in a
    // box: the held one), and the "does the player mean" score outweighs a grammar token's
    // preference for held things.
    if let Some(l) = likely {
        if cands.iter().any(|e| l(*e)) {
            cands.retain(|e| l(*e));
        }
    }
    if cands.len() > 1 {
        match prefer {
            Prefer::Held if cands.iter().any(held) => cands.retain(held),
            Prefer::NotHeld if cands.iter().any(|e| !held(e)) => cands.retain(|e| !held(e)),
            _ => {}
        }
    }
    if cands.len() == 1 {
        Ok((cands[0], true))
    } else {
        Err(which_one(game, world, cands))
    }
}

/// Inform's question among things that match equally well, listing them in the order its
/// scope search meets them: the object tree depth first, each holder's contents most recently
/// moved first (the player, with what it carries, is one of the room's contents).
fn which_one(game: &Game, world: &World, mut cands: Vec<EntityId>) -> ParseError {
    let inv = game.inventory_entity();
    let path = |e: EntityId| -> Vec<i32> {
        let mut chain = vec![world.stamp(e)];
        let mut x = e;
        // Holders nest a few deep at most (a thing in a container on nothing else).
        for _ in 0..8 {
            match world.location(x) {
                Some((Pred::In, h)) if h == inv => {
                    chain.push(world.stamp(game.player_entity()));
                    break;
                }
                Some((Pred::In | Pred::On, h)) => {
                    chain.push(world.stamp(h));
                    x = h;
                }
                _ => break,
            }
        }
        chain.reverse();
        chain
    };
    cands.sort_by_cached_key(|e| std::cmp::Reverse(path(*e)));
    ParseError::WhichOne(cands)
}

/// The best match for a noun (no preference): (thing, words used).
fn match_noun(
    game: &Game,
    world: &World,
    words: &[Word],
    scope: &[EntityId],
) -> Result<(EntityId, usize), ParseError> {
    let (c, used) = candidates(game, words, scope)?;
    if c.len() == 1 {
        Ok((c[0], used))
    } else {
        Err(which_one(game, world, c))
    }
}

/// Whether the command, as typed (lower case), contains a thing's printed name.
fn in_command(game: &Game, cmd: &ParsedCommand, e: EntityId) -> bool {
    let mut text = cmd.verb_word.clone();
    for w in &cmd.words {
        text.push(' ');
        text.push_str(&w.text);
    }
    text.contains(game.name(e))
}

fn preference(verb: Verb, second: bool) -> Prefer {
    match (verb, second) {
        (Verb::Drop | Verb::Eat | Verb::Put | Verb::Insert, false) => Prefer::Held,
        (Verb::Lock | Verb::Unlock, true) => Prefer::Held,
        (Verb::Take, false) => Prefer::NotHeld,
        // "Does the player mean cooking something with something carried: very unlikely."
        (Verb::Cook, true) => Prefer::NotHeld,
        _ => Prefer::Any,
    }
}

/// Resolves a parsed command against the things in scope (what the player can see).
pub fn resolve(
    game: &Game,
    cmd: &ParsedCommand,
    world: &World,
    scope: &[EntityId],
) -> Result<Resolved, ParseError> {
    let plain = |verb| Resolved {
        verb,
        noun: None,
        second: None,
        direction: None,
        inferred: None,
    };
    match cmd.verb {
        Verb::Empty => return Err(ParseError::Pardon),
        Verb::Unknown => return Err(ParseError::NotAVerb),
        // `prepare meal` is a literal grammar line: nothing else follows `prepare`.
        Verb::Prepare => {
            return if cmd.words.len() == 1 && cmd.words[0].text == "meal" {
                Ok(plain(Verb::Prepare))
            } else {
                Err(ParseError::NotUnderstood)
            };
        }
        Verb::Go(_) | Verb::Look | Verb::Inventory | Verb::Wait => {
            return if cmd.words.is_empty() {
                Ok(plain(cmd.verb))
            } else {
                Err(ParseError::OnlyUnderstood(match cmd.verb {
                    Verb::Look => "look".into(),
                    Verb::Inventory => "take inventory".into(),
                    Verb::Wait => "wait".into(),
                    _ => cmd.verb_word.clone(),
                }))
            };
        }
        _ => {}
    }
    let words = &cmd.words;
    if words.is_empty() {
        return Err(ParseError::Missing(format!(
            "What do you want to {}?",
            cmd.verb_word
        )));
    }
    if cmd.verb == Verb::Examine && words.len() == 1 {
        if let Some(d) = Dir::parse(&words[0].text) {
            return Ok(Resolved {
                direction: Some(d),
                ..plain(Verb::Examine)
            });
        }
    }
    if cmd.verb == Verb::Take {
        return resolve_take(game, cmd, world, scope);
    }
    let (one_noun, preps) = grammar(cmd.verb);
    let (cands, used) = candidates(game, words, scope)?;
    let rest = &words[used..];
    let likely1 = |e: EntityId| in_command(game, cmd, e);
    if rest.is_empty() {
        let (noun, inferred) = choose(
            game,
            world,
            cands,
            preference(cmd.verb, false),
            Some(&likely1),
        )?;
        if one_noun {
            return Ok(Resolved {
                noun: Some(noun),
                inferred: inferred.then(|| game.the(noun)),
                ..plain(cmd.verb)
            });
        }
        return Err(ParseError::Missing(format!(
            "What do you want to {} {} {}?",
            cmd.verb_word,
            game.the(noun),
            preps.first().map(|p| p.0).unwrap_or("with")
        )));
    }
    let prep = preps.iter().find(|p| p.0 == rest[0].text).copied();
    let Some((prep, verb)) = prep else {
        let (noun, _) = choose(
            game,
            world,
            cands,
            preference(cmd.verb, false),
            Some(&likely1),
        )?;
        return Err(if one_noun {
            ParseError::OnlyUnderstood(format!("{} {}", cmd.verb_word, game.the(noun)))
        } else {
            ParseError::NotUnderstood
        });
    };
    let after = &rest[1..];
    if after.is_empty() {
        let (noun, _) = choose(game, world, cands, preference(verb, false), None)?;
        return Err(ParseError::Missing(format!(
            "What do you want to {} {} {}?",
            cmd.verb_word,
            game.the(noun),
            prep
        )));
    }
    // Among equally good first nouns, "does the player mean" (both printed names in the
    // command: very likely) comes first, then the token's preference; it needs the second noun.
    let second_cands = candidates(game, after, scope);
    let inferred1 = cands.len() > 1;
    let mut c1 = cands;
    if inferred1 {
        if let Ok((c2, _)) = &second_cands {
            if c2.len() == 1 {
                let both = |e: EntityId| in_command(game, cmd, e) && in_command(game, cmd, c2[0]);
                if c1.iter().any(|e| both(*e)) {
                    c1.retain(|e| both(*e));
                }
            }
        }
    }
    let (noun, _) = choose(game, world, c1, preference(verb, false), None)?;
    let (c2, used2) = second_cands?;
    let likely2 = |e: EntityId| in_command(game, cmd, e) && in_command(game, cmd, noun);
    let (second, inferred2) = choose(game, world, c2, preference(verb, true), Some(&likely2))?;
    if used2 < after.len() {
        return Err(ParseError::OnlyUnderstood(format!(
            "{} {} {} {}",
            cmd.verb_word,
            game.the(noun),
            prep,
            game.the(second)
        )));
    }
    let inferred = if inferred1 {
        Some(format!("{} {} {}", game.the(noun), prep, game.the(second)))
    } else if inferred2 {
        Some(game.the(second))
    } else {
        None
    };
    Ok(Resolved {
        verb,
        noun: Some(noun),
        second: Some(second),
        direction: None,
        inferred,
    })
}

/// Inform's parser errors by strength: when several grammar lines fail, the strongest wins.
fn strength(e: &ParseError) -> u8 {
    match e {
        ParseError::NotUnderstood => 1,
        ParseError::OnlyUnderstood(_) => 2,
        ParseError::CantSee => 4,
        _ => 9,
    }
}

/// `take` has two grammar lines, `take [things]` and `take [things inside] from [something]`.
/// For the second, Inform looks ahead to the noun after `from` and then looks for the first noun
/// only among the things in or on it.
fn resolve_take(
    game: &Game,
    cmd: &ParsedCommand,
    world: &World,
    scope: &[EntityId],
) -> Result<Resolved, ParseError> {
    let words = &cmd.words;
    let plain = |noun, second, inferred| Resolved {
        verb: Verb::Take,
        noun,
        second,
        direction: None,
        inferred,
    };
    let likely = |e: EntityId| in_command(game, cmd, e);
    // Line 1: take [things].
    let line1 = match candidates(game, words, scope).and_then(|(c, used)| {
        choose(game, world, c, Prefer::NotHeld, Some(&likely)).map(|(n, inf)| (n, used, inf))
    }) {
        Err(e) => Err(e),
        Ok((n, used, inf)) if used == words.len() => {
            return Ok(plain(Some(n), None, inf.then(|| game.the(n))))
        }
        Ok((n, _, _)) => Err(ParseError::OnlyUnderstood(format!(
            "{} {}",
            cmd.verb_word,
            game.the(n)
        ))),
    };
    // Line 2: take [things inside] from [something].
    let line2 = (|| {
        let Some(j) = words
            .iter()
            .skip(1)
            .position(|w| w.text == "from")
            .map(|j| j + 1)
        else {
            return Err(ParseError::NotUnderstood);
        };
        // When the look-ahead finds no second noun, the first is looked for everywhere.
        // The look-ahead resolves the holder as the second noun alone: among things that share
        // its words, the one whose printed name the command names is likely.
        let ahead = candidates(game, &words[j + 1..], scope).and_then(|(c, _)| {
            choose(
                game,
                world,
                c,
                Prefer::Any,
                Some(&|e| in_command(game, cmd, e)),
            )
        });
        let inside: Vec<EntityId> = match ahead {
            Ok((holder, _)) => scope
                .iter()
                .copied()
                .filter(
                    |&e| matches!(world.location(e), Some((Pred::In | Pred::On, h)) if h == holder),
                )
                .collect(),
            Err(_) => scope.to_vec(),
        };
        let (n, used) = match_noun(game, world, words, &inside)?;
        if words.get(used).map(|w| w.text.as_str()) != Some("from") {
            return Err(ParseError::NotUnderstood);
        }
        let after = &words[used + 1..];
        // The second noun among things that share its words: TextWorld's "does the player
        // mean" rule makes the one whose printed name the command names, with the first
        // noun's, very likely (`take X from chest` beside a `formless chest`: the chest).
        let (c2, used2) = candidates(game, after, scope)?;
        let likely2 = |e: EntityId| in_command(game, cmd, n) && in_command(game, cmd, e);
        let (second, inferred2) = choose(game, world, c2, Prefer::Any, Some(&likely2))?;
        if used2 < after.len() {
            return Err(ParseError::OnlyUnderstood(format!(
                "{} {} from {}",
                cmd.verb_word,
                game.the(n),
                game.the(second)
            )));
        }
        Ok(plain(
            Some(n),
            Some(second),
            inferred2.then(|| game.the(second)),
        ))
    })();
    match (line1, line2) {
        (_, Ok(r)) => Ok(r),
        (Err(a), Err(b)) => Err(if strength(&b) > strength(&a) { b } else { a }),
        (Ok(r), _) => Ok(r),
    }
}
