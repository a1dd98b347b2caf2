//! `agir conformance minigrid`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use agir_grid::conformance::{load, parse, replay, shipped, Trace, TraceError};
use anyhow::Result;

/// The trace files named on the command line, folders expanded to their `*.json.gz` / `*.json`
/// files (sorted).
fn expand(paths: &[PathBuf]) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() {
            let mut files: Vec<PathBuf> = std::fs::read_dir(p)
                .into_iter()
                .flatten()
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
    out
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
        let files = expand(paths);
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
