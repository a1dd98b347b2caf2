//! `agir repro dqn-f-grid` and `agir repro dqn-f-text`: DQN and DQN-F with the same seeds on
//! ForbiddenRooms (thesis Fig. 2.8 and 2.10) or on a generated text game (Fig. 2.9), the summary
//! and the figures.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;

use agir_learn::dqn::{DqnConfig, TrainOutcome};
use agir_learn::plot::{self, BarGroup, Colour, Panel, Series};
use agir_learn::progress::ProgressMode;
use agir_learn::summary::Summary;
use anyhow::{bail, Result};

use super::train::{preset_text, resolve};

/// The methods compared: summary key and label.
const METHODS: [(&str, &str); 2] = [("dqn", "DQN"), ("dqn_f", "DQN-F")];

/// One DQN-vs-DQN-F experiment.
pub struct Experiment {
    /// Its name (`agir repro NAME`).
    pub name: &'static str,
    /// The presets of DQN and DQN-F.
    pub presets: [&'static str; 2],
    /// The smoke scale's overrides (paper: the presets as they are).
    pub smoke: &'static [&'static str],
    /// The file of the learning-curve figure.
    pub curves: &'static str,
}

/// DQN vs DQN-F on ForbiddenRooms (thesis Fig. 2.8 and 2.10).
pub const DQN_F_GRID: Experiment = Experiment {
    name: "dqn-f-grid",
    presets: ["dqn-grid", "dqn-f-grid"],
    // Minutes on 2 cores, enough for the frontier loss to separate the methods.
    smoke: &[
        "total_frames=6000",
        "eps_decay_frames=3000",
        "learning_starts=500",
        "eval_episodes=20",
        "log_every=500",
    ],
    curves: "fig-2.8.png",
};

/// DQN vs DQN-F on a generated text game (thesis Fig. 2.9).
pub const DQN_F_TEXT: Experiment = Experiment {
    name: "dqn-f-text",
    presets: ["dqn-text", "dqn-f-text"],
    smoke: &[
        "total_frames=3000",
        "eps_decay_frames=1500",
        "learning_starts=300",
        "eval_episodes=5",
        "log_every=250",
    ],
    curves: "fig-2.9.png",
};

/// Overrides of each scale. Paper: the presets as they are (the authors' budget).
fn scale_overrides(exp: &Experiment, scale: &str) -> Result<Vec<String>> {
    Ok(match scale {
        "paper" => vec![],
        "smoke" => exp.smoke.iter().map(|s| s.to_string()).collect(),
        s => bail!("unknown --scale `{s}`: use smoke or paper"),
    })
}

/// Runs the experiment; `jobs` runs train at once.
pub fn run(
    exp: &Experiment,
    scale: &str,
    seeds: u64,
    out: &Path,
    jobs: usize,
    command: String,
) -> Result<ExitCode> {
    if seeds == 0 {
        bail!("--seeds must be at least 1");
    }
    let sets = scale_overrides(exp, scale)?;
    let mut work: Vec<(usize, u64, DqnConfig, PathBuf)> = Vec::new();
    for (m, ((key, _), preset)) in METHODS.iter().zip(exp.presets).enumerate() {
        let text = preset_text(preset);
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
                match agir_lab::algorithms::train_dqn_run(&cfg, &dir, ProgressMode::Plain, false) {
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
    let mut summary = Summary::new(exp.name, scale, (0..seeds).collect(), frames, command);
    for (m, (key, _)) in METHODS.iter().enumerate() {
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
    figures(&results, out, exp.curves)?;
    println!(
        "wrote {}, {}, {}",
        path.display(),
        out.join(exp.curves).display(),
        out.join("fig-2.10.png").display()
    );
    for (key, _) in METHODS {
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

fn figures(results: &[(usize, u64, TrainOutcome)], out: &Path, curves: &str) -> Result<()> {
    let frames = results.iter().map(|r| r.2.frames).max().unwrap_or(1) as f64;
    let grid = plot::linspace(0.0, frames, 60);
    let series = |pick: &dyn Fn(&agir_learn::dqn::CurvePoint) -> f64| -> Vec<Series> {
        METHODS
            .iter()
            .enumerate()
            .map(|(m, (_, label))| {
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
        out.join(curves),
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
    for (m, (_, label)) in METHODS.iter().enumerate() {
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
