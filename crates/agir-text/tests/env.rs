//! A text game as an RL environment: the thesis' 46-action space, rejection feedback, the
//! admissible-command mask and token observations.

use std::sync::Arc;

use agir_core::{Env, EnvExt};
use agir_text::{Game, TextEnv, TextEnvConfig, Vocabulary};

const G1: &str = include_str!("../conformance/textworld/g1.game.json");
const G1_META: &str = include_str!("../conformance/textworld/g1.meta.json");
const G2: &str = include_str!("../conformance/textworld/g2.game.json");
const G2_META: &str = include_str!("../conformance/textworld/g2.meta.json");

fn env(json: &str, cfg: TextEnvConfig) -> TextEnv {
    let game = Arc::new(Game::from_json_str(json).unwrap());
    let vocab = Arc::new(Vocabulary::for_game_json(json).unwrap());
    TextEnv::new(game, vocab, cfg).unwrap()
}

fn index(e: &TextEnv, command: &str) -> u32 {
    e.commands().iter().position(|c| c == command).unwrap() as u32
}

#[test]
fn verb_object_space_is_textworlds_46_in_order() {
    for (json, meta) in [(G1, G1_META), (G2, G2_META)] {
        let e = env(json, TextEnvConfig::default());
        let meta: serde_json::Value = serde_json::from_str(meta).unwrap();
        let want: Vec<String> = serde_json::from_value(meta["action_space_46"].clone()).unwrap();
        assert_eq!(e.commands(), want.as_slice());
        assert_eq!(e.action_space(), agir_core::ActionSpace::Discrete { n: 46 });
    }
}

#[test]
fn the_walkthrough_wins_with_verb_object_commands_and_nothing_is_rejected() {
    let mut e = env(G1, TextEnvConfig::default());
    let mut obs = e.reset_owned(0);
    // g1's walkthrough ends `take fly larva from locker`; the game accepts `take fly larva`.
    let plan = ["go south", "go east", "open locker", "take fly larva"];
    let mut total = 0.0;
    for (i, c) in plan.iter().enumerate() {
        let st = e.step(&index(&e, c), &mut obs).unwrap();
        assert!(!st.feedback.rejected, "{c}: {}", e.last_feedback());
        assert!(st.feedback.effective, "{c} changes the state");
        total += st.reward;
        assert_eq!(st.terminated, i == plan.len() - 1, "{c}");
    }
    assert!(e.session().won());
    assert_eq!(
        total, 4.0,
        "each step shortened the winning policy, the last won"
    );
}

#[test]
fn refused_commands_are_rejected_and_change_nothing() {
    let mut e = env(G1, TextEnvConfig::default());
    let mut obs = e.reset_owned(0);
    let facts = e.session().facts();
    for c in [
        "eat locker",
        "open key",
        "take chest",
        "go west",
        "drop worm",
    ] {
        let st = e.step(&index(&e, c), &mut obs).unwrap();
        assert!(st.feedback.rejected, "{c}: {}", e.last_feedback());
        assert!(!st.feedback.effective, "{c}");
        assert!(e.admissible_unchanged(), "{c}");
        assert_eq!(st.reward, 0.0);
        assert_eq!(e.session().facts(), facts);
    }
    // Looking at something visible is not refused, though it changes nothing: the authors'
    // admissible-unchanged signal flags it, `rejected` does not.
    let st = e.step(&index(&e, "examine chest"), &mut obs).unwrap();
    assert!(!st.feedback.rejected && !st.feedback.effective);
    assert!(e.admissible_unchanged());
}

#[test]
fn the_mask_is_the_admissible_commands_of_the_action_list() {
    let mut e = env(G1, TextEnvConfig::default());
    let mut obs = e.reset_owned(0);
    let mut mask = vec![false; 46];
    assert!(e.action_mask(&mut mask));
    let admissible = e.session().admissible_commands();
    for (c, &m) in e.commands().iter().zip(&mask) {
        assert_eq!(m, admissible.contains(c), "{c}");
    }
    assert!(mask.iter().any(|&m| m));
    // The mask follows the state.
    e.step(&index(&e, "go south"), &mut obs).unwrap();
    let before = mask.clone();
    e.action_mask(&mut mask);
    assert_ne!(before, mask);
}

#[test]
fn observations_are_the_three_texts_tokenized() {
    let cfg = TextEnvConfig {
        tokens: 12,
        ..TextEnvConfig::default()
    };
    let mut e = env(G1, cfg);
    assert_eq!(e.observation_space().shape, vec![3, 12]);
    let mut obs = e.reset_owned(0);
    let first = obs.clone();
    let v = e.vocabulary().clone();
    let words = |ids: &[u32]| -> Vec<String> {
        ids.iter()
            .filter(|&&i| i != 0)
            .map(|&i| v.word(i as u16).unwrap().to_string())
            .collect()
    };
    assert_eq!(words(&obs[12..15]), ["cookhouse", "you", "are"]);
    assert_eq!(
        words(&obs[24..]),
        ["you", "are", "carrying", "a", "passkey"]
    );
    e.step(&index(&e, "eat locker"), &mut obs).unwrap();
    assert_eq!(
        words(&obs[..12]),
        ["you", "can't", "see", "any", "such", "thing"]
    );
    assert!(obs[..12].iter().all(|&i| i != u32::from(Vocabulary::UNK)));
    // Resets start the same game.
    e.step(&index(&e, "go south"), &mut obs).unwrap();
    e.reset(7, &mut obs);
    assert_eq!(obs, first);
}

#[test]
fn an_episode_is_cut_at_max_steps_and_bad_actions_are_errors() {
    let cfg = TextEnvConfig {
        max_steps: 3,
        ..TextEnvConfig::default()
    };
    let mut e = env(G1, cfg);
    let mut obs = e.reset_owned(0);
    let look = index(&e, "examine chest");
    assert!(!e.step(&look, &mut obs).unwrap().truncated);
    assert!(!e.step(&look, &mut obs).unwrap().truncated);
    assert!(e.step(&look, &mut obs).unwrap().truncated);
    assert!(e.step(&46, &mut obs).is_err());
    assert!(TextEnv::new(
        e.game().clone(),
        e.vocabulary().clone(),
        TextEnvConfig {
            tokens: 0,
            ..TextEnvConfig::default()
        }
    )
    .is_err());
}

#[test]
fn the_template_space_holds_two_object_commands() {
    let e = env(
        G2,
        TextEnvConfig {
            actions: agir_text::ActionSet::Templates,
            ..TextEnvConfig::default()
        },
    );
    let meta: serde_json::Value = serde_json::from_str(G2_META).unwrap();
    let want: Vec<String> =
        serde_json::from_value(meta["possible_admissible_commands"].clone()).unwrap();
    assert_eq!(e.commands(), want.as_slice());
    assert!(e.commands().iter().any(|c| c.starts_with("unlock ")));
}
