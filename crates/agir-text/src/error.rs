//! What can go wrong when loading a game.

use thiserror::Error;

/// Why a game file could not be loaded.
#[derive(Debug, Error)]
pub enum GameError {
    /// The file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// Not valid JSON, or a required field is missing or has the wrong shape.
    #[error("not a tw-make game JSON: {0} (give the `.json` file that `tw-make` writes next to the `.z8`)")]
    Json(#[from] serde_json::Error),
    /// A fact or quest names an entity that is not in `infos`.
    #[error("{place} names entity `{id}`, which is not in the game's `infos`")]
    UnknownEntity {
        /// Where it was named.
        place: String,
        /// The id.
        id: String,
    },
    /// An entity has a type outside TextWorld's (t, o, k, f, c, s, d, r, P, I).
    #[error("entity `{id}` has type `{ty}`, not one of TextWorld's types t o k f c s d r P I")]
    UnknownType {
        /// The entity id.
        id: String,
        /// The type.
        ty: String,
    },
    /// A fact uses a predicate outside the TextWorld model.
    #[error("{place} uses predicate `{name}`, which the TextWorld model does not have")]
    UnknownPredicate {
        /// Where.
        place: String,
        /// The predicate.
        name: String,
    },
    /// `KB.logic` holds rules this engine does not implement.
    #[error("the game's KB.logic has rules this engine does not implement (TextWorld 1.7.0's standard rule set and tw-cooking's are supported): {}", rules.join("; "))]
    UnsupportedRules {
        /// The rule definitions not supported.
        rules: Vec<String>,
    },
    /// A rule definition could not be parsed.
    #[error("bad rule `{rule}`: {why}")]
    BadRule {
        /// The rule text.
        rule: String,
        /// What is wrong.
        why: String,
    },
    /// A quest action names a rule the game does not have, or does not fit it.
    #[error("quest action `{action}` does not match rule `{rule}` of the game: {why}")]
    BadQuestAction {
        /// The action name.
        action: String,
        /// The rule name.
        rule: String,
        /// What is wrong.
        why: String,
    },
    /// A `desc` nests `[if]` substitutions deeper than the engine follows.
    #[error("entity `{id}`: its desc nests `[if]`s more than {max} deep (tw-make nests at most two; flatten the text)")]
    TextTooDeep {
        /// The entity.
        id: String,
        /// The deepest nesting supported.
        max: usize,
    },
    /// The `world` facts do not put the player in exactly one room.
    #[error("the game has no `at(P, r)` fact for the player{}: a game's `world` needs exactly one `at(P, ROOM)` fact, ROOM an entity of type `r` in `infos` (tw-make writes one; check that the file is a whole tw-make game JSON)", found_at(.found))]
    NoPlayerRoom {
        /// The player's `at` facts that were there (none, or ones naming a non-room).
        found: Vec<String>,
    },
    /// The `world` facts put the player in several places at once.
    #[error("the game puts the player in {} places at once ({}): a game's `world` needs exactly one `at(P, ROOM)` fact, ROOM an entity of type `r`", .facts.len(), .facts.join(", "))]
    PlayerInSeveralPlaces {
        /// The player's `at` facts.
        facts: Vec<String>,
    },
    /// A feature of the game this engine does not implement.
    #[error("unsupported game: {0}")]
    Unsupported(String),
    /// An Inform text substitution in a `desc` the engine does not implement.
    #[error("entity `{id}`: unsupported text substitution `[{tag}]` in its desc")]
    UnsupportedText {
        /// The entity.
        id: String,
        /// The substitution.
        tag: String,
    },
}

/// ` (it has only at(P, c_0), not in a room)` for [`GameError::NoPlayerRoom`], or nothing.
fn found_at(found: &[String]) -> String {
    if found.is_empty() {
        String::new()
    } else {
        format!(" (it has only {}, not in a room)", found.join(", "))
    }
}
