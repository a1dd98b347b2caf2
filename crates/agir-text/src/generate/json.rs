//! The game JSON that [`super::generate`] writes: the same shape and key order as the file
//! `tw-make` writes (`version`, `world`, `grammar`, `quests`, `infos`, `KB`, `metadata`,
//! `objective`), so that [`crate::Game::from_json_str`] and TextWorld's own loader read it.

use serde::Serialize;

/// A variable of a fact: an entity id and its type (`{"name": "c_0", "type": "c"}`).
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct VarJson {
    /// The entity id.
    pub name: String,
    /// Its TextWorld type (`c`, `r`, `P`, ...).
    #[serde(rename = "type")]
    pub ty: String,
}

/// A ground fact (`{"name": "at", "arguments": [...]}`).
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct FactJson {
    /// The predicate.
    pub name: String,
    /// Its arguments.
    pub arguments: Vec<VarJson>,
}

/// A grounded rule instance of a quest (or the quest's `trigger` pseudo-action).
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct ActionJson {
    /// The rule name (`open/c`), or `trigger` for the win condition.
    pub name: String,
    /// Grounded preconditions, in the rule's order.
    pub preconditions: Vec<FactJson>,
    /// Grounded postconditions: the kept (`$`) preconditions, then the rule's postconditions.
    pub postconditions: Vec<FactJson>,
    /// `open {c_0}`: the command with entity ids as placeholders (`None` for the trigger).
    pub command_template: Option<String>,
    /// Always `None`, as tw-make writes it.
    pub reverse_name: Option<String>,
    /// The reverse rule's command template (`close {c_0}`), if the rule has a reverse.
    pub reverse_command_template: Option<String>,
}

/// A quest's win event: its commands, grounded actions and win condition.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct EventJson {
    /// The walkthrough commands.
    pub commands: Vec<String>,
    /// The walkthrough's grounded rule instances.
    pub actions: Vec<ActionJson>,
    /// The `trigger` pseudo-action whose preconditions are the win facts.
    pub condition: ActionJson,
}

/// A quest.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct QuestJson {
    /// The quest's instruction text.
    pub desc: String,
    /// Points for completing it (1).
    pub reward: i64,
    /// The walkthrough commands.
    pub commands: Vec<String>,
    /// One win event.
    pub win_events: Vec<EventJson>,
    /// Always empty.
    pub fail_events: Vec<serde_json::Value>,
    /// `false`.
    pub optional: bool,
    /// `false`.
    pub repeatable: bool,
}

/// What TextWorld records about an entity (`infos`).
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct InfoJson {
    /// The entity id.
    pub id: String,
    /// Its type.
    #[serde(rename = "type")]
    pub ty: String,
    /// The name used in commands and text (`None` for `P` and `I`).
    pub name: Option<String>,
    /// The noun (the whole name here: names have no separate adjective).
    pub noun: Option<String>,
    /// The adjective (always `None` here).
    pub adj: Option<String>,
    /// Inform text with substitutions.
    pub desc: Option<String>,
    /// The kind of room it belongs to (`cook`, `rest`, `work`, `storage`, `clean`).
    pub room_type: Option<String>,
    /// Always `None`.
    pub definite: Option<String>,
    /// Always `None` (the article follows from the name's first letter).
    pub indefinite: Option<String>,
    /// Always `None`.
    pub synonyms: Option<Vec<String>>,
}

/// The text-generation options tw-make records (constant here).
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct GrammarJson {
    /// `house`.
    pub theme: String,
    /// Empty.
    pub names_to_exclude: Vec<String>,
    /// `false`.
    pub include_adj: bool,
    /// `false`.
    pub blend_descriptions: bool,
    /// `false`.
    pub ambiguous_instructions: bool,
    /// `false`.
    pub only_last_action: bool,
    /// `false`.
    pub blend_instructions: bool,
    /// `false`.
    pub allowed_variables_numbering: bool,
    /// `false`.
    pub unique_expansion: bool,
}

impl Default for GrammarJson {
    fn default() -> Self {
        GrammarJson {
            theme: "house".into(),
            names_to_exclude: Vec::new(),
            include_adj: false,
            blend_descriptions: false,
            ambiguous_instructions: false,
            only_last_action: false,
            blend_instructions: false,
            allowed_variables_numbering: false,
            unique_expansion: false,
        }
    }
}

/// The knowledge base: the TWL rule text.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct KbJson {
    /// The standard TWL rules, as in every tw-make game.
    pub logic: String,
    /// Package-relative path of TextWorld's text grammars (unused when playing).
    pub text_grammars_path: String,
}

/// `metadata`: walkthrough and a game id.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct MetadataJson {
    /// The walkthrough commands.
    pub walkthrough: Vec<String>,
    /// An id made from the generator's configuration (`tw-agir-w3-o7-q4-s1`).
    pub uuid: String,
}

/// A whole game file.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
#[allow(non_snake_case)]
pub struct GameJson {
    /// Format version (1).
    pub version: u32,
    /// The initial facts, sorted.
    pub world: Vec<FactJson>,
    /// Text-generation options.
    pub grammar: GrammarJson,
    /// One quest.
    pub quests: Vec<QuestJson>,
    /// Entities: `[id, info]` pairs, `P` and `I` first, then rooms, then things.
    pub infos: Vec<(String, InfoJson)>,
    /// The rules.
    pub KB: KbJson,
    /// Walkthrough and id.
    pub metadata: MetadataJson,
    /// The instruction text printed on reset.
    pub objective: String,
}

/// Python's `json.dumps` layout, as in tw-make's files: one line, `", "` between items and
/// `": "` after keys.
struct PythonStyle;

impl serde_json::ser::Formatter for PythonStyle {
    fn begin_array_value<W: ?Sized + std::io::Write>(
        &mut self,
        writer: &mut W,
        first: bool,
    ) -> std::io::Result<()> {
        if first {
            Ok(())
        } else {
            writer.write_all(b", ")
        }
    }

    fn begin_object_key<W: ?Sized + std::io::Write>(
        &mut self,
        writer: &mut W,
        first: bool,
    ) -> std::io::Result<()> {
        if first {
            Ok(())
        } else {
            writer.write_all(b", ")
        }
    }

    fn begin_object_value<W: ?Sized + std::io::Write>(
        &mut self,
        writer: &mut W,
    ) -> std::io::Result<()> {
        writer.write_all(b": ")
    }
}

impl GameJson {
    /// The game as JSON text, laid out as tw-make writes it (Python's `json.dumps`: one line,
    /// `", "` and `": "` separators); deterministic.
    pub fn to_json_string(&self) -> String {
        let mut out = Vec::new();
        let mut ser = serde_json::Serializer::with_formatter(&mut out, PythonStyle);
        self.serialize(&mut ser)
            .expect("a GameJson always serialises");
        String::from_utf8(out).expect("serde_json writes UTF-8")
    }

    /// The game as indented JSON text.
    pub fn to_json_string_pretty(&self) -> String {
        serde_json::to_string_pretty(self).expect("a GameJson always serialises")
    }
}
