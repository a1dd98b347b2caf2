//! Replays the TextWorld traces shipped in `conformance/textworld/`.

use agir_text::conformance::{case_from, replay, shipped};

/// Prints a replay's differences per field, with the examples the report kept.
fn show_differences(r: &agir_text::conformance::Report) {
    for (f, d) in r.logic.iter().chain(r.text.iter()) {
        println!("  {f}: {}", d.count);
        for e in &d.examples {
            println!("    {}: expected {} got {}", e.at, e.expected, e.got);
        }
    }
}

#[test]
fn shipped_traces_replay_with_equal_logic() {
    let mut text_total = 0;
    for (name, game, trace, probes) in shipped() {
        let case = case_from(name, game, trace, Some(probes)).unwrap();
        let r = replay(&case);
        println!(
            "{name}: {} steps, {} probes, {} logic diffs, {} text diffs",
            r.steps,
            r.probes,
            r.logic_count(),
            r.text_count()
        );
        show_differences(&r);
        assert_eq!(r.steps, 60);
        assert_eq!(
            r.probes,
            59 * case.probes.as_ref().unwrap().probe_commands.len()
        );
        assert!(r.passed(), "{name}: logic differences");
        text_total += r.text_count();
    }
    println!("text differences: {text_total}");
}

/// What `agir conformance textworld DIR` does with every `*.game.json` of a folder: load the
/// case, replay it if it loads, report an error for it if not, and go on with the next file.
#[test]
fn a_game_without_the_players_room_is_reported_and_the_other_files_still_replay() {
    use agir_text::conformance::{load, TraceError};
    use agir_text::GameError;

    let dir = std::env::temp_dir().join(format!("agir-conformance-bad-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (_, g1, trace, probes) = shipped()[0];
    let mut bad: serde_json::Value = serde_json::from_str(g1).unwrap();
    bad["world"] = serde_json::json!([]);
    // `a` sorts first: a file that stopped the run would hide `g1`.
    std::fs::write(dir.join("a.game.json"), bad.to_string()).unwrap();
    std::fs::write(dir.join("a.trace.jsonl"), trace).unwrap();
    std::fs::write(dir.join("g1.game.json"), g1).unwrap();
    std::fs::write(dir.join("g1.trace.jsonl"), trace).unwrap();
    std::fs::write(dir.join("g1.probes.json.gz"), probes).unwrap();

    let games = agir_text::conformance::games_in(&dir).unwrap();
    let results: Vec<_> = games.iter().map(|g| load(g).map(|c| replay(&c))).collect();
    let _ = std::fs::remove_dir_all(&dir);

    assert_eq!(results.len(), 2);
    match &results[0] {
        Err(TraceError::Game { path, source }) => {
            assert!(path.ends_with("a.game.json"), "{path}");
            assert!(matches!(source, GameError::NoPlayerRoom { .. }), "{source}");
            let shown = results[0].as_ref().unwrap_err().to_string();
            assert!(
                shown.contains("a.game.json") && shown.contains("at(P, r)"),
                "{shown}"
            );
        }
        other => panic!("the bad game should be an error, got {other:?}"),
    }
    let report = results[1].as_ref().expect("g1 loads");
    assert!(report.passed() && report.steps == 60);
}

/// The games of other shapes than the thesis' (`conformance/textworld-wide/`, listed with their
/// tw-make commands in CONFORMANCE.md): larger worlds, parallel quests, quest breadth, a
/// one-room world, coin collectors of 30 and 100 rooms, tw-simple and tw-treasure_hunter won
/// and lost. Every logic field of every step and probe is equal, except one probe of par-1
/// (names sharing words: `chest` / `formless chest`), made right after Inform asked "Which do
/// you mean ...?", which Inform reads as the answer to its question (CONFORMANCE.md, known
/// deviation 2); no more than that may differ.
#[test]
fn wider_games_replay_with_equal_logic() {
    use agir_text::conformance::load;
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("conformance/textworld-wide");
    let games = agir_text::conformance::games_in(&dir).unwrap();
    assert!(games.len() >= 14, "{} games", games.len());
    // par-1: one probe right after Inform asked "Which do you mean ...?", which Inform reads
    // as the answer to that question (CONFORMANCE.md, deviation 2).
    let known: &[(&str, usize)] = &[("par-1", 1)];
    for g in &games {
        let case = load(g).unwrap_or_else(|e| panic!("{e}"));
        let r = replay(&case);
        let logic: Vec<_> = r.logic.iter().map(|(f, d)| (*f, d.count)).collect();
        println!(
            "{}: {} steps, {} probes, logic {logic:?}, {} text",
            case.name,
            r.steps,
            r.probes,
            r.text_count()
        );
        match known.iter().find(|k| k.0 == case.name) {
            Some((_, most)) => {
                assert!(
                    logic
                        .iter()
                        .all(|(f, n)| *f == "probe logic_action" && n <= most),
                    "{}: {logic:?}",
                    case.name
                );
            }
            None => assert!(r.passed(), "{}: logic differences {logic:?}", case.name),
        }
    }
}

/// The cooking games (`conformance/textworld-cooking/`, tw-cooking with their commands in
/// CONFORMANCE.md): the recipe read from the cookbook, cutting with the knife, cooking on the
/// stove and in the oven, burning, preparing and eating the meal, and losing by eating an
/// ingredient. Every logic field of every step is equal.
#[test]
fn cooking_games_replay_with_equal_logic() {
    use agir_text::conformance::load;
    let dir =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("conformance/textworld-cooking");
    let games = agir_text::conformance::games_in(&dir).unwrap();
    assert!(games.len() >= 3, "{} games", games.len());
    let mut failed = Vec::new();
    for g in &games {
        let case = load(g).unwrap_or_else(|e| panic!("{e}"));
        let r = replay(&case);
        println!(
            "{}: {} steps, {} probes, {} logic, {} text",
            case.name,
            r.steps,
            r.probes,
            r.logic_count(),
            r.text_count()
        );
        show_differences(&r);
        if !r.passed() {
            failed.push(case.name.clone());
        }
    }
    assert!(failed.is_empty(), "logic differences in {failed:?}");
}

/// A cooking game's vocabulary knows every word its texts print (the cooking messages
/// included): no recorded feedback, description or inventory after the opening banner, and no
/// probe's answer, tokenizes to an unknown word.
#[test]
fn a_cooking_games_vocabulary_covers_its_texts() {
    use agir_text::Vocabulary;
    let dir =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("conformance/textworld-cooking");
    let mut missing = std::collections::BTreeSet::new();
    for g in agir_text::conformance::games_in(&dir).unwrap() {
        let json = std::fs::read_to_string(&g).unwrap();
        let v = Vocabulary::for_game_json(&json).unwrap();
        let case = agir_text::conformance::load(&g).unwrap();
        let probed = case.probes.iter().flat_map(|p| p.strings.iter());
        let traced = case
            .trace
            .iter()
            .skip(1)
            .flat_map(|l| [&l.feedback, &l.description, &l.inventory]);
        for text in traced.chain(probed) {
            {
                for w in text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '\'')) {
                    if !w.is_empty() && v.id(&w.to_lowercase()) == Vocabulary::UNK {
                        missing.insert(w.to_lowercase());
                    }
                }
            }
        }
    }
    assert!(missing.is_empty(), "unknown words: {missing:?}");
}
