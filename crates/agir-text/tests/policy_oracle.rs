//! The winning policy against TextWorld's own: `conformance/textworld/policy-walks.jsonl.gz`
//! holds, for the shipped games, recorded games of other shapes (`conformance/textworld-wide/`),
//! tw-make's challenge games (`conformance/textworld-policy/`: tw-simple, tw-treasure_hunter,
//! tw-coin_collector up to 100 rooms), the walkthroughs of the cooking games
//! (`conformance/textworld-cooking/`: random walks there would diverge, as the oracle plays the
//! logic alone and Inform refuses some admissible commands such as an early `prepare meal`)
//! and games of agir-text's generator (parallel quests and broad quests included), TextWorld
//! 1.7.0's `policy_commands` at the start and
//! after every action of random walks and of the walkthrough (written by
//! `scripts/textworld_policy_oracle.py`, TextWorld's `GameProgression` alone). The session
//! plays the same commands and must give the same policy, in the same order, at every step.

use std::io::Read;
use std::path::Path;
use std::sync::Arc;

use agir_text::conformance::shipped;
use agir_text::generate::{generate_game, GenerateConfig};
use agir_text::{Game, Session};

const WALKS: &[u8] = include_bytes!("../conformance/textworld/policy-walks.jsonl.gz");

/// The game a walk names: a shipped one (`g1`), a recorded one of `textworld-wide/`
/// (`par-1`), of `textworld-policy/` or `textworld-cooking/`, or a generated one (`gen-W-N-L-SEED[-doors][-pQUESTS][-bBREADTH]`).
fn game(name: &str) -> Game {
    if let Some(cfg) = name.strip_prefix("gen-") {
        let parts: Vec<&str> = cfg.split('-').collect();
        let num = |i: usize| parts[i].parse::<usize>().unwrap();
        let flag = |p: &str| {
            parts[4..]
                .iter()
                .find_map(|x| x.strip_prefix(p)?.parse().ok())
        };
        let cfg = GenerateConfig {
            world_size: num(0),
            nb_objects: num(1),
            quest_length: num(2),
            seed: num(3) as u64,
            one_object_quest: false,
            doors: parts[4..].contains(&"doors"),
            parallel_quests: flag("p").unwrap_or(1),
            quest_breadth: flag("b").unwrap_or(1),
        };
        return generate_game(&cfg).unwrap().1;
    }
    if let Some((_, json, _, _)) = shipped().into_iter().find(|s| s.0 == name) {
        return Game::from_json_str(json).unwrap();
    }
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("conformance");
    let path = ["textworld-wide", "textworld-policy", "textworld-cooking"]
        .iter()
        .map(|d| dir.join(d).join(format!("{name}.game.json")))
        .find(|p| p.exists())
        .unwrap_or_else(|| panic!("no game `{name}` in conformance/textworld-wide or -policy"));
    Game::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn the_policy_is_textworlds_at_every_step_of_every_walk() {
    let mut text = String::new();
    flate2::read::GzDecoder::new(WALKS)
        .read_to_string(&mut text)
        .unwrap();
    let (mut walks, mut steps, mut games) = (0, 0, std::collections::HashSet::new());
    let mut cache: std::collections::HashMap<String, Arc<Game>> = Default::default();
    for line in text.lines() {
        let w: serde_json::Value = serde_json::from_str(line).unwrap();
        let name = w["game"].as_str().unwrap();
        let g = cache
            .entry(name.to_string())
            .or_insert_with(|| Arc::new(game(name)))
            .clone();
        games.insert(name.to_string());
        let policy = |v: &serde_json::Value| -> Vec<String> {
            match v.as_array() {
                Some(a) => a.iter().map(|c| c.as_str().unwrap().to_string()).collect(),
                None => Vec::new(),
            }
        };
        let mut s = Session::new(g);
        s.reset();
        let at = format!("{name} walk {}", w["walk"]);
        assert_eq!(
            s.policy_commands(),
            policy(&w["policy0"]),
            "{at}: at the start"
        );
        for (i, st) in w["steps"].as_array().unwrap().iter().enumerate() {
            let cmd = st["command"].as_str().unwrap();
            let out = s.step(cmd);
            assert!(
                out.logic_action.is_some(),
                "{at} step {i}: `{cmd}` did nothing"
            );
            assert_eq!(
                s.policy_commands(),
                policy(&st["policy"]),
                "{at} step {i}: after `{cmd}`"
            );
            steps += 1;
        }
        walks += 1;
    }
    println!("{walks} walks, {steps} steps over {} games", games.len());
    assert!(
        walks >= 100 && games.len() >= 30,
        "{walks} walks, {} games",
        games.len()
    );
}
