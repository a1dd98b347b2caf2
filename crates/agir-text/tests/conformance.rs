//! Replays the TextWorld traces shipped in `conformance/textworld/`.

use agir_text::conformance::{case_from, replay, shipped};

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
        for (f, d) in r.logic.iter().chain(r.text.iter()) {
            println!("  {f}: {}", d.count);
            for e in &d.examples {
                println!("    {}: expected {} got {}", e.at, e.expected, e.got);
            }
        }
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
