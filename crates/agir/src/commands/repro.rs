//! `agir repro dqn-f-grid`: DQN and DQN-F on ForbiddenRooms with the same seeds, the summary
//! and the thesis' Fig. 2.8 and 2.10.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;

use agir_learn::dqn::{DqnConfig, TrainOutcome};
use agir_learn::plot::{self, BarGroup, Colour, Panel, Series};
use agir_learn::progress::ProgressMode;
use agir_learn::summary::Summary;
use anyhow::{bail, Result};

use super::train::{resolve, run_into, PRESETS};

/// The methods compared, with their preset.
const METHODS: [(&str, &str, &str); 2] =
    [("dqn", "dqn-grid", "DQN"), ("dqn_f", "dqn-f-grid", "DQN-F")];

/// Overrides of each scale. Paper: the presets as they are (the authors' budget).
fn scale_overrides(scale: &str) -> Result<Vec<String>> {
    Ok(match scale {
        "paper" => vec![],
        // Minutes on 2 cores, enough for the frontier loss to separate the methods.
        "smoke" => [
            "total_frames=6000",
            "eps_decay_frames=3000",
            "learning_starts=500",
            "eval_episodes=20",
            "log_every=500",
        ]
        .map(String::from)
        .to_vec(),
        s => bail!("unknown --scale `{s}`: use smoke or paper"),
    })
}

/// Runs the experiment; `jobs` runs train at once.
pub fn dqn_f_grid(
    scale: &str,
    seeds: u64,
    out: &Path,
    jobs: usize,
    command: String,
) -> Result<ExitCode> {
    if seeds == 0 {
        bail!("--seeds must be at least 1");
    }
    let sets = scale_overrides(scale)?;
    let mut work: Vec<(usize, u64, DqnConfig, PathBuf)> = Vec::new();
    for (m, (key, preset, _)) in METHODS.iter().enumerate() {
        let text = PRESETS
            .iter()
            .find(|p| p.0 == *preset)
            .map(|p| p.1)
            .unwrap_or_default();
        for seed in 0..seeds {
            let mut cfg = resolve(text, &sets)?;
            cfg.seed = seed;
            work.push((m, seed, cfg, out.join(key).join(format!("seed{seed}"))));
        }
    }
    let frames = work[0].2.total_frames;
    let results: Mutex<Vec<(usize, u64, TrainOutcome)>> = Mutex::new(Vec::new());
    let queue = Mutex::new(work.into_iter());
    let errors: Mutex<Vec<String>> = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..jobs.max(1) {
            s.spawn(|| loop {
                let Some((m, seed, cfg, dir)) = queue.lock().map(|mut q| q.next()).ok().flatten()
                else {
                    return;
                };
                match run_into(&cfg, &dir, ProgressMode::Plain) {
                    Ok(o) => {
                        eprintln!(
                            "{} seed {seed}: success {:.2}, forbidden/episode {:.1}",
                            METHODS[m].0,
                            o.eval_success_rate(),
                            o.eval_forbidden_per_episode()
                        );
                        results.lock().unwrap().push((m, seed, o));
                    }
                    Err(e) => errors
                        .lock()
                        .unwrap()
                        .push(format!("{} seed {seed}: {e:#}", METHODS[m].0)),
                }
            });
        }
    });
    let errors = errors.into_inner().unwrap();
    if !errors.is_empty() {
        bail!("runs failed:\n{}", errors.join("\n"));
    }
    let mut results = results.into_inner().unwrap();
    results.sort_by_key(|r| (r.0, r.1));
    let mut summary = Summary::new("dqn-f-grid", scale, (0..seeds).collect(), frames, command);
    for (m, (key, _, _)) in METHODS.iter().enumerate() {
        let runs: Vec<&TrainOutcome> = results.iter().filter(|r| r.0 == m).map(|r| &r.2).collect();
        let per =
            |f: &dyn Fn(&TrainOutcome) -> f64| runs.iter().map(|o| f(o)).collect::<Vec<f64>>();
        summary.insert_per_seed(key, "success_rate", &per(&|o| o.eval_success_rate()))?;
        summary.insert_per_seed(
            key,
            "forbidden_per_episode",
            &per(&|o| o.eval_forbidden_per_episode()),
        )?;
        let last = |o: &TrainOutcome| o.curve.last().copied().unwrap_or_default();
        summary.insert_per_seed(key, "train_success_rate", &per(&|o| last(o).success_rate))?;
        summary.insert_per_seed(
            key,
            "train_forbidden_per_episode",
            &per(&|o| last(o).forbidden_per_episode),
        )?;
        summary.insert_per_seed(key, "frames_per_sec", &per(&|o| o.sps))?;
    }
    let path = summary.write(out.join("summary.json"))?;
    figures(&results, out)?;
    println!(
        "wrote {}, {}, {}",
        path.display(),
        out.join("fig-2.8.png").display(),
        out.join("fig-2.10.png").display()
    );
    for (key, _, _) in METHODS {
        let m = &summary.methods[key].metrics;
        println!(
            "{key:6} success_rate {:.3} ± {:.3}   forbidden_per_episode {:.1} ± {:.1}",
            m["success_rate"].mean,
            m["success_rate"].std,
            m["forbidden_per_episode"].mean,
            m["forbidden_per_episode"].std
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn figures(results: &[(usize, u64, TrainOutcome)], out: &Path) -> Result<()> {
    let frames = results.iter().map(|r| r.2.frames).max().unwrap_or(1) as f64;
    let grid = plot::linspace(0.0, frames, 60);
    let series = |pick: &dyn Fn(&agir_learn::dqn::CurvePoint) -> f64| -> Vec<Series> {
        METHODS
            .iter()
            .enumerate()
            .map(|(m, (_, _, label))| {
                let runs: Vec<(Vec<f64>, Vec<f64>)> = results
                    .iter()
                    .filter(|r| r.0 == m)
                    .map(|r| {
                        (
                            r.2.curve.iter().map(|p| p.frames as f64).collect(),
                            r.2.curve.iter().map(pick).collect(),
                        )
                    })
                    .collect();
                Series::from_seeds(label.to_string(), &runs, &grid, Colour::palette(m))
            })
            .collect()
    };
    plot::panels(
        out.join("fig-2.8.png"),
        &[
            Panel::curves(
                "Forbidden actions per episode",
                "frames",
                "forbidden actions",
                series(&|p| p.forbidden_per_episode),
            ),
            Panel::curves(
                "Success rate",
                "frames",
                "success rate",
                series(&|p| p.success_rate),
            )
            .with_y_range(0.0, 1.0),
        ],
    )?;
    // Fig. 2.10: Q-values of all actions in the probe state, early and late, seed 0.
    let mut panels = Vec::new();
    for (m, (_, _, label)) in METHODS.iter().enumerate() {
        let Some(run) = results.iter().find(|r| r.0 == m) else {
            continue;
        };
        for (when, snap) in ["early", "late"].iter().zip(&run.2.snapshots) {
            let categories: Vec<String> = (0..snap.q.len()).map(|a| format!("{a}")).collect();
            let colours = snap
                .valid
                .iter()
                .map(|&v| if v { Colour::VALID } else { Colour::REJECTED })
                .collect();
            let group = BarGroup::new(
                "Q",
                snap.q.iter().map(|&q| f64::from(q)).collect(),
                Colour::VALID,
            )
            .with_bar_colours(colours);
            panels.push(
                Panel::bars(
                    format!("{label}, {when} ({} frames)", snap.frames),
                    "Q-value",
                    categories,
                    vec![group],
                )
                .with_x_label("action")
                .with_legend(vec![
                    ("valid".into(), Colour::VALID),
                    ("rejected".into(), Colour::REJECTED),
                ]),
            );
        }
    }
    plot::panels(out.join("fig-2.10.png"), &panels)?;
    Ok(())
}
