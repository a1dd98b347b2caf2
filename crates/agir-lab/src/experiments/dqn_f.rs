//! `agir repro dqn-f-grid` and `agir repro dqn-f-text`: DQN and DQN-F with the same seeds on
//! ForbiddenRooms (thesis Fig. 2.8 and 2.10) or on a generated text game (Fig. 2.9), the summary
//! and the figures. The runs are the presets `dqn-KIND` and `dqn-f-KIND` at the asked scale
//! (their `[scale.smoke]` tables; paper: the presets as they are).

use std::path::{Path, PathBuf};

use agir_learn::dqn::{DqnConfig, TrainOutcome};
use agir_learn::progress::ProgressMode;

use super::{Experiment, RunSpec};
use crate::error::LabError;
use crate::plot::{self, BarGroup, Colour, Panel, Series};
use crate::presets;
use crate::summary::Summary;
use crate::RunConfig;

/// The methods compared: summary key and label.
const METHODS: [(&str, &str); 2] = [("dqn", "DQN"), ("dqn_f", "DQN-F")];

/// Where DQN vs DQN-F is compared.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Setting {
    /// ForbiddenRooms (Fig. 2.8 and 2.10).
    Grid,
    /// A generated text game (Fig. 2.9).
    Text,
}

impl Setting {
    /// The experiment's name (`agir repro NAME`).
    pub fn name(self) -> &'static str {
        match self {
            Setting::Grid => "dqn-f-grid",
            Setting::Text => "dqn-f-text",
        }
    }

    fn presets(self) -> [&'static str; 2] {
        match self {
            Setting::Grid => ["dqn-grid", "dqn-f-grid"],
            Setting::Text => ["dqn-text", "dqn-f-text"],
        }
    }

    fn curves(self) -> &'static str {
        match self {
            Setting::Grid => "fig-2.8.png",
            Setting::Text => "fig-2.9.png",
        }
    }
}

/// DQN vs DQN-F, as asked on the command line.
#[derive(Clone, Debug)]
pub struct DqnF {
    /// Grid or text.
    pub setting: Setting,
    /// `smoke` or `paper`.
    pub scale: String,
    /// Seeds `0..seeds`.
    pub seeds: u64,
    /// The output directory.
    pub out: PathBuf,
    /// The command line, for the summary.
    pub command: String,
}

impl Experiment for DqnF {
    type Config = DqnConfig;
    type Outcome = TrainOutcome;

    fn runs(&self) -> Result<Vec<RunSpec<DqnConfig>>, LabError> {
        let seeds = super::seeds(self.seeds)?;
        let mut runs = Vec::new();
        for (m, ((key, _), preset)) in METHODS.iter().zip(self.setting.presets()).enumerate() {
            let text = presets::shipped_at(preset, Some(&self.scale), &[])?;
            let cfg = RunConfig::from_toml(&text)?.into_dqn()?;
            for &seed in &seeds {
                let config = DqnConfig {
                    seed,
                    ..cfg.clone()
                };
                let dir = self.out.join(key).join(format!("seed{seed}"));
                if dir.join("metrics.csv").exists() {
                    // `agir repro` has no --resume: say what it does take.
                    return Err(LabError::RunDir(format!(
                        "{} already holds this experiment's runs ({} exists): give another \
                         --out, or remove {} to run it again",
                        self.out.display(),
                        dir.display(),
                        self.out.display()
                    )));
                }
                runs.push(RunSpec {
                    method: m,
                    seed,
                    config,
                    dir,
                });
            }
        }
        Ok(runs)
    }

    fn train(&self, run: &RunSpec<DqnConfig>) -> Result<TrainOutcome, LabError> {
        let o =
            crate::algorithms::train_dqn_run(&run.config, &run.dir, ProgressMode::Plain, false)?;
        eprintln!(
            "{} seed {}: success {:.2}, forbidden/episode {:.1}",
            METHODS[run.method].0,
            run.seed,
            o.eval_success_rate(),
            o.eval_forbidden_per_episode()
        );
        Ok(o)
    }

    fn out(&self) -> &Path {
        &self.out
    }

    fn method_key(&self, method: usize) -> String {
        METHODS[method].0.to_string()
    }

    fn report(
        &self,
        runs: Vec<(RunSpec<DqnConfig>, TrainOutcome)>,
    ) -> Result<Vec<String>, LabError> {
        let frames = runs.first().map_or(0, |r| r.0.config.total_frames);
        let mut summary = Summary::new(
            self.setting.name(),
            &self.scale,
            super::seeds(self.seeds)?,
            frames,
            self.command.clone(),
        );
        for (m, (key, _)) in METHODS.iter().enumerate() {
            let of: Vec<&TrainOutcome> = runs
                .iter()
                .filter(|r| r.0.method == m)
                .map(|r| &r.1)
                .collect();
            let per =
                |f: &dyn Fn(&TrainOutcome) -> f64| of.iter().map(|o| f(o)).collect::<Vec<f64>>();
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
        let path = summary.write(self.out.join("summary.json"))?;
        let results: Vec<(usize, u64, &TrainOutcome)> =
            runs.iter().map(|r| (r.0.method, r.0.seed, &r.1)).collect();
        figures(&results, &self.out, self.setting.curves())?;
        let mut lines = vec![format!(
            "wrote {}, {}, {}",
            path.display(),
            self.out.join(self.setting.curves()).display(),
            self.out.join("fig-2.10.png").display()
        )];
        for (key, _) in METHODS {
            let m = &summary.methods[key].metrics;
            lines.push(format!(
                "{key:6} success_rate {:.3} ± {:.3}   forbidden_per_episode {:.1} ± {:.1}",
                m["success_rate"].mean,
                m["success_rate"].std,
                m["forbidden_per_episode"].mean,
                m["forbidden_per_episode"].std
            ));
        }
        Ok(lines)
    }
}

fn figures(
    results: &[(usize, u64, &TrainOutcome)],
    out: &Path,
    curves: &str,
) -> Result<(), LabError> {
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
