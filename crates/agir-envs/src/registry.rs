//! Every environment id, by family, and [`make`].

use std::sync::Arc;

use agir_core::{ActionSpace, Env, ObservationSpace};
use agir_grid::envs::fetch_attr::{AttributeOrder, Split};
use agir_grid::envs::{FetchAttr, FetchAttrConfig, ForbiddenRooms, GridEnv, Rewardless};
use agir_text::{ActionSet, Game, RewardKind, TextEnv, TextEnvConfig, Vocabulary};

use crate::params::{FetchAttrParams, ForbiddenRoomsParams, GridParams, TextGameParams};
use crate::spec::{EnvError, EnvSpec};

/// The id of the DQN-F maze.
pub const FORBIDDEN_ROOMS: &str = "ForbiddenRooms-v0";
/// The id of text games.
pub const TEXT_WORLD: &str = "TextWorld-v0";

/// What kind of environment an id is, which decides its parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Family {
    /// A MiniGrid level ([`GridParams`]).
    Grid,
    /// The ForbiddenRooms maze ([`ForbiddenRoomsParams`]).
    ForbiddenRooms,
    /// A TextWorld game ([`TextGameParams`]).
    Text,
    /// HIGhER's FetchAttr room ([`FetchAttrParams`]).
    FetchAttr,
}

impl Family {
    /// The names of the family's parameters.
    pub fn params(self) -> &'static [&'static str] {
        match self {
            Family::Grid => &["rewardless", "view_size"],
            Family::ForbiddenRooms => &["size", "zones", "frames", "max_steps"],
            Family::FetchAttr => &["split", "attribute_order", "max_steps"],
            Family::Text => &[
                "game",
                "world_size",
                "nb_objects",
                "quest_length",
                "game_seed",
                "one_object_quest",
                "actions",
                "reward",
                "tokens",
                "max_steps",
            ],
        }
    }
}

/// A registered environment.
#[derive(Clone, Copy, Debug)]
pub struct Entry {
    /// The id.
    pub id: &'static str,
    /// Other names the id is known by (the `env.name` of DQN presets).
    pub aliases: &'static [&'static str],
    /// Its family.
    pub family: Family,
    /// One line saying what it is.
    pub description: &'static str,
}

/// The FetchAttr rooms: id, grid side with its walls, objects.
pub const FETCH_ATTR: [(&str, usize, usize); 3] = [
    ("MiniGrid-FetchAttr-10x10-N10-v0", 12, 10),
    ("MiniGrid-FetchAttr-11x11-N10-v0", 13, 10),
    ("MiniGrid-FetchAttr-6x6-N6-v0", 8, 6),
];

const OWN: [Entry; 5] = [
    Entry {
        id: FETCH_ATTR[0].0,
        aliases: &["fetch-attr"],
        family: Family::FetchAttr,
        description: "HIGhER's room (thesis 4.6.1): 10 objects of 4 attributes on a 10x10 floor, \
                      a language instruction, one pickup; the thesis' setting",
    },
    Entry {
        id: FETCH_ATTR[1].0,
        aliases: &[],
        family: Family::FetchAttr,
        description: "FetchAttr on the later code's 11x11 floor, 10 objects",
    },
    Entry {
        id: FETCH_ATTR[2].0,
        aliases: &[],
        family: Family::FetchAttr,
        description: "FetchAttr on the later code's small 6x6 floor, 6 objects",
    },
    Entry {
        id: FORBIDDEN_ROOMS,
        aliases: &["forbidden-rooms"],
        family: Family::ForbiddenRooms,
        description: "DQN-F's maze (thesis 2.5.1): k room colours, 3 k actions, only the 3 of \
                      the current room valid, the others rejected with feedback",
    },
    Entry {
        id: TEXT_WORLD,
        aliases: &["text"],
        family: Family::Text,
        description: "a TextWorld game (thesis 2.5.2): a tw-make game file or one generated \
                      from its parameters; token observations, verb-object actions",
    },
];

/// Every registered environment: the MiniGrid levels in `agir_grid`'s order, then the
/// FetchAttr rooms, ForbiddenRooms and the text games.
pub fn entries() -> Vec<Entry> {
    agir_grid::envs::ENVS
        .iter()
        .map(|e| Entry {
            id: e.id,
            aliases: &[],
            family: Family::Grid,
            description: e.description,
        })
        .chain(OWN)
        .collect()
}

/// The entry of `id` (an alias, or a MiniGrid id without its `MiniGrid-` prefix, works too).
pub fn lookup(id: &str) -> Result<Entry, EnvError> {
    if let Some(e) = OWN.iter().find(|e| e.id == id || e.aliases.contains(&id)) {
        return Ok(*e);
    }
    match agir_grid::envs::lookup(id) {
        Ok(info) => Ok(Entry {
            id: info.id,
            aliases: &[],
            family: Family::Grid,
            description: info.description,
        }),
        Err(unknown) => Err(EnvError::Unknown {
            id: id.to_string(),
            closest: unknown.closest.iter().map(|s| s.to_string()).collect(),
        }),
    }
}

/// A text game as played: the environment and the game's JSON (worth saving beside a run, so
/// that a generated game can be evaluated without regenerating it).
pub struct TextGame {
    /// The environment.
    pub env: TextEnv,
    /// Word ids of the game's vocabulary.
    pub vocab_len: usize,
    /// The game JSON played.
    pub json: String,
}

/// An environment of any family.
pub enum AnyEnv {
    /// A MiniGrid level.
    Grid(GridEnv),
    /// A MiniGrid level without external reward.
    Rewardless(Rewardless),
    /// The ForbiddenRooms maze.
    ForbiddenRooms(ForbiddenRooms),
    /// A text game.
    Text(Box<TextGame>),
    /// A FetchAttr room.
    FetchAttr(FetchAttr),
}

impl AnyEnv {
    /// The action space.
    pub fn action_space(&self) -> ActionSpace {
        match self {
            AnyEnv::Grid(e) => e.action_space(),
            AnyEnv::Rewardless(e) => e.action_space(),
            AnyEnv::ForbiddenRooms(e) => e.action_space(),
            AnyEnv::Text(g) => g.env.action_space(),
            AnyEnv::FetchAttr(e) => e.action_space(),
        }
    }

    /// The observation space.
    pub fn observation_space(&self) -> ObservationSpace {
        match self {
            AnyEnv::Grid(e) => e.observation_space(),
            AnyEnv::Rewardless(e) => e.observation_space(),
            AnyEnv::ForbiddenRooms(e) => e.observation_space(),
            AnyEnv::Text(g) => g.env.observation_space(),
            AnyEnv::FetchAttr(e) => e.observation_space(),
        }
    }
}

/// Builds the environment `spec` names.
pub fn make(spec: &EnvSpec) -> Result<AnyEnv, EnvError> {
    let entry = lookup(&spec.id)?;
    match entry.family {
        Family::Grid => {
            let p: GridParams = spec.params(entry.id)?;
            let env = grid(entry.id, &p)?;
            Ok(if p.rewardless {
                AnyEnv::Rewardless(env.rewardless())
            } else {
                AnyEnv::Grid(env)
            })
        }
        Family::ForbiddenRooms => Ok(AnyEnv::ForbiddenRooms(forbidden_rooms(
            &spec.params(entry.id)?,
        )?)),
        Family::Text => Ok(AnyEnv::Text(Box::new(text_game(&spec.params(entry.id)?)?))),
        Family::FetchAttr => Ok(AnyEnv::FetchAttr(fetch_attr(
            entry.id,
            &spec.params(entry.id)?,
        )?)),
    }
}

/// The FetchAttr room `id` with `p`'s split, order and step limit.
pub fn fetch_attr(id: &str, p: &FetchAttrParams) -> Result<FetchAttr, EnvError> {
    let err = |m: String| build_error(id, m);
    let &(_, size, objects) = FETCH_ATTR
        .iter()
        .find(|f| f.0 == id)
        .ok_or_else(|| err("not a FetchAttr room".into()))?;
    let split = match p.split.as_str() {
        "train" => Split::Train,
        "test" => Split::Test,
        "all" => Split::All,
        other => {
            return Err(err(format!(
                "split: unknown `{other}` (train, test or all)"
            )))
        }
    };
    let order = match p.attribute_order.as_str() {
        "shuffled" => AttributeOrder::Shuffled,
        "fixed" => AttributeOrder::Fixed,
        other => {
            return Err(err(format!(
                "attribute_order: unknown `{other}` (shuffled or fixed)"
            )))
        }
    };
    FetchAttr::new(FetchAttrConfig {
        size,
        objects,
        split,
        order,
        max_steps: p.max_steps,
    })
    .map_err(|e| err(e.to_string()))
}

fn build_error(id: &str, e: impl std::fmt::Display) -> EnvError {
    EnvError::Build {
        id: id.to_string(),
        message: e.to_string(),
    }
}

/// The MiniGrid level `id` with `p`'s view size (the `rewardless` flag is the caller's: it
/// changes the type).
pub fn grid(id: &str, p: &GridParams) -> Result<GridEnv, EnvError> {
    let entry = lookup(id)?;
    if entry.family != Family::Grid {
        return Err(build_error(id, "not a MiniGrid level"));
    }
    let env = agir_grid::make(entry.id).map_err(|e| build_error(entry.id, e))?;
    if p.view_size == 7 {
        return Ok(env);
    }
    env.with_view_size(p.view_size)
        .map_err(|e| build_error(entry.id, e))
}

/// The ForbiddenRooms maze of `p`.
pub fn forbidden_rooms(p: &ForbiddenRoomsParams) -> Result<ForbiddenRooms, EnvError> {
    ForbiddenRooms::new(p.size, p.zones, p.frames, p.max_steps)
        .map_err(|e| build_error(FORBIDDEN_ROOMS, e))
}

/// The game JSON `p` names: its `game` file, or a generated game.
pub fn text_game_json(p: &TextGameParams) -> Result<String, EnvError> {
    if !p.game.is_empty() {
        return std::fs::read_to_string(&p.game)
            .map_err(|e| build_error(TEXT_WORLD, format!("game: cannot read {}: {e}", p.game)));
    }
    let gen = agir_text::generate::GenerateConfig {
        world_size: p.world_size,
        nb_objects: p.nb_objects,
        quest_length: p.quest_length,
        seed: p.game_seed,
        one_object_quest: p.one_object_quest,
        ..agir_text::generate::GenerateConfig::default()
    };
    agir_text::generate::generate(&gen)
        .map(|g| g.to_json_string())
        .map_err(|e| build_error(TEXT_WORLD, format!("generating the game: {e}")))
}

/// The text game `p` names.
pub fn text_game(p: &TextGameParams) -> Result<TextGame, EnvError> {
    text_game_from_json(p, text_game_json(p)?)
}

/// The game `json` presented as `p` says (its `game` and generator values are ignored).
pub fn text_game_from_json(p: &TextGameParams, json: String) -> Result<TextGame, EnvError> {
    let err = |e: &dyn std::fmt::Display| build_error(TEXT_WORLD, e);
    let cfg = TextEnvConfig {
        actions: match p.actions.as_str() {
            "verb-object" => ActionSet::VerbObject,
            "templates" => ActionSet::Templates,
            other => {
                return Err(err(&format!(
                    "actions: unknown `{other}` (verb-object or templates)"
                )))
            }
        },
        reward: match p.reward.as_str() {
            "intermediate" => RewardKind::Intermediate,
            "score" => RewardKind::Score,
            other => {
                return Err(err(&format!(
                    "reward: unknown `{other}` (intermediate or score)"
                )))
            }
        },
        tokens: p.tokens,
        max_steps: p.max_steps,
    };
    let game = Arc::new(Game::from_json_str(&json).map_err(|e| err(&format!("the game: {e}")))?);
    let vocab = Arc::new(Vocabulary::for_game_json(&json).map_err(|e| err(&e))?);
    let vocab_len = vocab.len();
    let env = TextEnv::new(game, vocab, cfg).map_err(|e| err(&e))?;
    Ok(TextGame {
        env,
        vocab_len,
        json,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_entry_makes_an_environment_with_its_defaults() {
        let all = entries();
        assert!(all.len() > 40, "{} entries", all.len());
        assert!(all.iter().any(|e| e.family == Family::Text));
        assert!(all.iter().any(|e| e.family == Family::ForbiddenRooms));
        for e in &all {
            let env = make(&EnvSpec::new(e.id)).unwrap_or_else(|err| panic!("{}: {err}", e.id));
            assert!(
                env.action_space().cardinality().unwrap_or(0) > 0,
                "{}",
                e.id
            );
        }
    }

    #[test]
    fn each_familys_parameter_list_is_what_its_struct_accepts() {
        let keys = |v: serde_json::Value| {
            let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
            k.sort();
            k
        };
        for (family, defaults) in [
            (Family::Grid, serde_json::to_value(GridParams::default())),
            (
                Family::ForbiddenRooms,
                serde_json::to_value(ForbiddenRoomsParams::default()),
            ),
            (
                Family::Text,
                serde_json::to_value(TextGameParams::default()),
            ),
            (
                Family::FetchAttr,
                serde_json::to_value(FetchAttrParams::default()),
            ),
        ] {
            let mut listed: Vec<String> = family.params().iter().map(|s| s.to_string()).collect();
            listed.sort();
            assert_eq!(listed, keys(defaults.unwrap()), "{family:?}");
        }
    }

    #[test]
    fn aliases_prefixes_and_typos() {
        assert_eq!(lookup("forbidden-rooms").unwrap().id, FORBIDDEN_ROOMS);
        assert_eq!(lookup("text").unwrap().id, TEXT_WORLD);
        assert_eq!(
            lookup("DoorKey-8x8-v0").unwrap().id,
            "MiniGrid-DoorKey-8x8-v0"
        );
        let e = lookup("MiniGrid-DoorKey-8x9-v0").unwrap_err().to_string();
        assert!(
            e.contains("MiniGrid-DoorKey-8x8-v0") && e.contains("agir envs"),
            "{e}"
        );
    }

    #[test]
    fn parameters_change_the_environment_and_typos_are_refused() {
        let spec = EnvSpec::new("MiniGrid-Empty-5x5-v0").with("rewardless", true);
        assert!(matches!(make(&spec).unwrap(), AnyEnv::Rewardless(_)));
        let spec = EnvSpec::new("MiniGrid-Empty-5x5-v0").with("view_size", 5);
        assert_eq!(
            make(&spec).unwrap().observation_space().shape,
            vec![5, 5, 3]
        );
        let spec = EnvSpec::new(FORBIDDEN_ROOMS).with("zones", 2);
        assert_eq!(make(&spec).unwrap().action_space().cardinality(), Some(6));
        let bad = EnvSpec::new("MiniGrid-Empty-5x5-v0").with("reward_less", true);
        let e = make(&bad).err().unwrap().to_string();
        assert!(e.contains("reward_less") && e.contains("rewardless"), "{e}");
        let bad = EnvSpec::new(FORBIDDEN_ROOMS).with("size", "big");
        assert!(make(&bad).is_err());
        let fetch = EnvSpec::new("fetch-attr").with("split", "test");
        let AnyEnv::FetchAttr(f) = make(&fetch).unwrap() else {
            panic!("not a FetchAttr room")
        };
        assert_eq!(f.pool().len(), 60);
        assert_eq!(f.observation_space().part("mission").unwrap().len(), 10);
        let bad = EnvSpec::new("MiniGrid-FetchAttr-6x6-N6-v0").with("split", "held-out");
        let e = make(&bad).err().unwrap().to_string();
        assert!(e.contains("train, test or all"), "{e}");
        let bad = EnvSpec::new(TEXT_WORLD).with("actions", "all");
        let e = make(&bad).err().unwrap().to_string();
        assert!(e.contains("verb-object"), "{e}");
    }

    #[test]
    fn a_spec_reads_from_json_like_python_keyword_arguments() {
        let spec: EnvSpec =
            serde_json::from_str(r#"{"id": "KeyCorridorS3R1-v0", "params": {"rewardless": true}}"#)
                .unwrap();
        assert!(matches!(make(&spec).unwrap(), AnyEnv::Rewardless(_)));
    }
}
