//! The parameters of each family of environments, with their defaults. Unknown names are
//! refused, so a typo in a preset or a Python call is an error, not a silent default.

use serde::{Deserialize, Serialize};

/// Every MiniGrid level (`MiniGrid-...` ids).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GridParams {
    /// No external reward: success pays 0 and ends nothing (thesis 3.6.2).
    pub rewardless: bool,
    /// Side of the egocentric view (odd, at least 3; MiniGrid's 7).
    pub view_size: usize,
}

impl Default for GridParams {
    fn default() -> Self {
        GridParams {
            rewardless: false,
            view_size: 7,
        }
    }
}

/// The ForbiddenRooms maze of DQN-F (thesis 2.5.1).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ForbiddenRoomsParams {
    /// Side of the room, walls included.
    pub size: usize,
    /// Room types k: the action space has 3 k actions.
    pub zones: usize,
    /// Stacked frames.
    pub frames: usize,
    /// Steps per episode, rejected ones included.
    pub max_steps: u32,
}

impl Default for ForbiddenRoomsParams {
    fn default() -> Self {
        ForbiddenRoomsParams {
            size: 7,
            zones: 5,
            frames: 3,
            max_steps: 200,
        }
    }
}

/// A TextWorld game (thesis 2.5.2): a game file, or one generated from the values below, and
/// how it is presented to the agent.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TextGameParams {
    /// A TextWorld game JSON to play; empty: a game generated from the values below.
    pub game: String,
    /// Generated game: rooms.
    pub world_size: usize,
    /// Generated game: objects (containers, supporters, keys, food, portable objects).
    pub nb_objects: usize,
    /// Generated game: quest length.
    pub quest_length: usize,
    /// Generated game: the generator's seed.
    pub game_seed: u64,
    /// Generated game: only quests whose walkthrough uses verb-object commands.
    pub one_object_quest: bool,
    /// `verb-object` (every verb x object and the four directions) or `templates` (every
    /// command template instantiated).
    pub actions: String,
    /// `intermediate` (TextWorld's intermediate reward) or `score` (the score delta).
    pub reward: String,
    /// Tokens kept of each text (feedback, description, inventory).
    pub tokens: usize,
    /// Steps per episode.
    pub max_steps: u32,
}

impl Default for TextGameParams {
    fn default() -> Self {
        TextGameParams {
            game: String::new(),
            world_size: 3,
            nb_objects: 7,
            quest_length: 4,
            game_seed: 1,
            one_object_quest: true,
            actions: "verb-object".into(),
            reward: "intermediate".into(),
            tokens: 64,
            max_steps: 100,
        }
    }
}

/// FetchAttr, HIGhER's room (thesis 4.6.1): which objects episodes draw, the order of a
/// description's adjectives, and the step limit. The room's size and object count are the id's.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FetchAttrParams {
    /// `train` (the 240 training objects), `test` (the 60 held-out ones) or `all` (300).
    pub split: String,
    /// `shuffled` (colour, size, shade in a random order, the noun last: the thesis) or
    /// `fixed` (`colour type shade size`: the later code).
    pub attribute_order: String,
    /// Steps before the episode is cut.
    pub max_steps: u32,
}

impl Default for FetchAttrParams {
    fn default() -> Self {
        FetchAttrParams {
            split: "train".into(),
            attribute_order: "shuffled".into(),
            max_steps: 40,
        }
    }
}
