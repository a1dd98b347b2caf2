//! Every shipped MiniGrid trace replays with every field equal.

use agir_grid::conformance::{parse, replay, shipped};

#[test]
fn every_shipped_trace_replays_exactly() {
    let files = shipped();
    assert_eq!(files.len(), 60, "the 60 shipped traces are embedded");
    let mut failures = Vec::new();
    let mut steps = 0;
    for (name, bytes) in files {
        let trace = parse(bytes, name).expect("shipped traces parse");
        let r = replay(&trace);
        steps += r.steps;
        if let Some(d) = r.difference {
            failures.push(format!("{name}: {d}"));
        }
    }
    assert!(
        failures.is_empty(),
        "{} traces differ:\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert!(steps >= 18_000, "replayed {steps} steps");
}
