//! `agir conformance minigrid` and `agir conformance textworld`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use agir_grid::conformance::{load, parse, replay, shipped, Trace, TraceError};
use anyhow::Result;

/// The trace files named on the command line, folders expanded to their `*.json.gz` / `*.json`
/// files (sorted).
fn expand(paths: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() {
            let mut files: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(|e| anyhow::anyhow!("cannot read the folder {}: {e}", p.display()))?
                .flatten()
                .map(|e| e.path())
                .filter(|f| {
                    let n = f.to_string_lossy();
                    n.ends_with(".json.gz") || (n.ends_with(".json") && !n.ends_with("index.json"))
                })
                .collect();
            files.sort();
            out.extend(files);
        } else {
            out.push(p.clone());
        }
    }
    Ok(out)
}

fn report(name: &str, trace: Result<Trace, TraceError>) -> bool {
    match trace {
        Err(e) => {
            println!("ERROR {name}: {e}");
            false
        }
        Ok(trace) => {
            let r = replay(&trace);
            match r.difference {
                None => {
                    println!(
                        "PASS  {name} ({}: {} episodes, {} steps)",
                        r.env_id, r.episodes, r.steps
                    );
                    true
                }
                Some(d) => {
                    println!("FAIL  {name} ({}): first difference at {d}", r.env_id);
                    false
                }
            }
        }
    }
}

/// Replays MiniGrid traces; exit status 1 if any file fails or cannot be read.
pub fn minigrid(paths: &[PathBuf]) -> Result<ExitCode> {
    let (mut passed, mut failed) = (0usize, 0usize);
    let mut tally = |ok: bool| if ok { passed += 1 } else { failed += 1 };
    if paths.is_empty() {
        println!("replaying the traces shipped with agir (recorded from minigrid 3.2.0)");
        for (name, bytes) in shipped() {
            tally(report(name, parse(bytes, name)));
        }
    } else {
        let files = expand(paths)?;
        if files.is_empty() {
            anyhow::bail!("no trace files found in {paths:?}: give *.json.gz trace files or folders holding them");
        }
        for f in &files {
            tally(report(&display(f), load(f)));
        }
    }
    println!("{passed} passed, {failed} failed");
    Ok(if failed == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn display(p: &Path) -> String {
    p.display().to_string()
}

/// The games named on the command line: folders expanded to their `*.game.json` (sorted), trace
/// files mapped to the game beside them.
fn expand_textworld(paths: &[PathBuf]) -> Vec<Result<PathBuf, String>> {
    let mut out = Vec::new();
    for p in paths {
        let n = p.to_string_lossy().to_string();
        if p.is_dir() {
            match agir_text::conformance::games_in(p) {
                Ok(files) => out.extend(files.into_iter().map(Ok)),
                Err(e) => out.push(Err(format!("ERROR {n}: cannot read the folder: {e}"))),
            }
        } else if n.ends_with(".game.json") {
            out.push(Ok(p.clone()));
        } else if let Some(stem) = n.strip_suffix(".trace.jsonl") {
            out.push(Ok(PathBuf::from(format!("{stem}.game.json"))));
        } else if !p.exists() {
            out.push(Err(format!(
                "ERROR {n}: cannot read it: no such file or folder"
            )));
        } else {
            out.push(Err(format!(
                "ERROR {n}: not a TextWorld game or trace: give X.game.json (with X.trace.jsonl beside it), X.trace.jsonl or a folder of them"
            )));
        }
    }
    out
}

/// Two long texts cut to the part where they first differ (with some context before it).
fn clip_pair(expected: &str, got: &str) -> (String, String) {
    const MAX: usize = 160;
    const BEFORE: usize = 40;
    let (a, b): (Vec<char>, Vec<char>) = (expected.chars().collect(), got.chars().collect());
    let first = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let start = first.saturating_sub(BEFORE);
    let cut = |v: &[char]| {
        let end = (start + MAX).min(v.len());
        let mut s = String::new();
        if start > 0 {
            s.push_str("...");
        }
        s.extend(&v[start.min(v.len())..end]);
        if end < v.len() {
            s.push_str("...");
        }
        s
    };
    (cut(&a), cut(&b))
}

fn textworld_report(
    name: &str,
    case: Result<agir_text::conformance::Case, agir_text::conformance::TraceError>,
) -> bool {
    let case = match case {
        Ok(c) => c,
        Err(e) => {
            println!("ERROR {name}: {e}");
            return false;
        }
    };
    let r = agir_text::conformance::replay(&case);
    let summary = |m: &std::collections::BTreeMap<&str, agir_text::conformance::FieldDiffs>| {
        m.iter()
            .map(|(f, d)| format!("{f} {}", d.count))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let text = if r.text.is_empty() {
        "text exact".to_string()
    } else {
        format!("text differences: {}", summary(&r.text))
    };
    let ok = r.passed();
    if ok {
        println!(
            "PASS  {name} ({} steps, {} probes; {text})",
            r.steps, r.probes
        );
    } else {
        println!(
            "FAIL  {name} ({} steps, {} probes): logic differences: {}; {text}",
            r.steps,
            r.probes,
            summary(&r.logic)
        );
    }
    for d in r.logic.values().chain(r.text.values()) {
        for e in &d.examples {
            let (expected, got) = clip_pair(&e.expected, &e.got);
            println!(
                "      {} at {}: expected {expected}, got {got}",
                e.field, e.at
            );
        }
    }
    ok
}

/// Replays TextWorld traces; exit status 1 on any logic difference (facts, admissible commands,
/// score, won, ...) or a file that cannot be read. Text differences are counted and shown.
pub fn textworld(paths: &[PathBuf]) -> Result<ExitCode> {
    use agir_text::conformance::{case_from, load, shipped};
    let (mut passed, mut failed) = (0usize, 0usize);
    let mut tally = |ok: bool| if ok { passed += 1 } else { failed += 1 };
    if paths.is_empty() {
        println!("replaying the traces shipped with agir (recorded from textworld 1.7.0)");
        for (name, game, trace, probes) in shipped() {
            tally(textworld_report(
                name,
                case_from(name, game, trace, Some(probes)),
            ));
        }
    } else {
        let games = expand_textworld(paths);
        if games.is_empty() {
            anyhow::bail!("no *.game.json files found in {paths:?}: give folders of recorded traces, X.game.json or X.trace.jsonl files");
        }
        for g in games {
            match g {
                Ok(path) => tally(textworld_report(&display(&path), load(&path))),
                Err(line) => {
                    println!("{line}");
                    tally(false);
                }
            }
        }
    }
    println!("{passed} passed, {failed} failed");
    Ok(if failed == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
