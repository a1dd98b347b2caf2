//! `agir repro dowham`: IMPALA with each intrinsic reward (DoWhaM, COUNT, RND, RIDE, AMIGo,
//! none) on one environment with the same seeds (thesis 3.6, Fig. 3.7), the summary and the
//! learning-curve figure.
//!
//! Every (method, seed) run lives in `OUT/METHOD/seedS` and is resumed from its checkpoint when
//! the command is run again: a stopped experiment continues where it stopped, a finished run is
//! only re-read, and a larger `--frames` extends the runs (the learning rate follows its own
//! horizon, `lr_decay_frames`, so an extended run is the run a longer budget would have made).
//! The summary and the figure are computed from the runs' `metrics.csv` and `exploration.json`.
//!
//! `--archive DIR` copies those records of every finished run, with its config and without its
//! checkpoint, to `DIR/METHOD/seedS` (marked by `archived.json`): a directory small enough to
//! keep beside the results it backs. An experiment directory holding archived runs reads them
//! back as finished runs (an archived run cannot be extended: it has no checkpoint).

use std::path::{Path, PathBuf};

use agir_learn::impala::{Exploration, ImpalaConfig, RunOptions};
use agir_learn::metrics::read_metrics;
use agir_learn::progress::ProgressMode;

use super::{Experiment, RunSpec};
use crate::error::LabError;
use crate::plot::{self, Colour, Panel, Series};
use crate::presets;
use crate::summary::Summary;
use crate::RunConfig;

/// The IMPALA presets shipped in `experiments/` (`impala-METHOD`), by method key, with the
/// figure label.
pub const METHODS: [(&str, &str); 6] = [
    ("dowham", "DoWhaM"),
    ("count", "COUNT"),
    ("rnd", "RND"),
    ("ride", "RIDE"),
    ("amigo", "AMIGo"),
    ("none", "IMPALA"),
];

/// The figure label of a method key (`dowham` -> `DoWhaM`); unknown keys stand for themselves.
pub fn label(method: &str) -> &str {
    METHODS
        .iter()
        .find(|p| p.0 == method)
        .map_or(method, |p| p.1)
}

/// The environment `agir repro dowham` trains on by default.
pub const DEFAULT_ENV: &str = "MiniGrid-MultiRoom-N7-S4-v0";

/// The methods `agir repro dowham` compares by default, in figure order.
pub const DEFAULT_METHODS: &str = "dowham,count,rnd,ride,amigo,none";

/// A return reaches the threshold when it is at least this share of the best final return.
pub const THRESHOLD: f64 = 0.9;

/// The paper scale's budgets: the frames of the reference runs on each environment (RIDE
/// Fig. 3 and the DoWhaM runs, prior-art B2); other environments get 10 M frames.
pub const PAPER_FRAMES: [(&str, u64); 5] = [
    ("MiniGrid-MultiRoom-N7-S4-v0", 10_000_000),
    ("MiniGrid-MultiRoom-N12-S10-v0", 30_000_000),
    ("MiniGrid-KeyCorridorS3R3-v0", 20_000_000),
    ("MiniGrid-KeyCorridorS4R3-v0", 30_000_000),
    ("MiniGrid-ObstructedMaze-2Dlh-v0", 40_000_000),
];

/// The file that marks a run directory as an archived record ([`Dowham::archive`]).
pub const ARCHIVED_FILE: &str = "archived.json";

/// The files of a run an archive keeps: what the summary, the figure and the same-config check
/// read.
pub const ARCHIVED_PARTS: [&str; 3] = ["config.toml", "metrics.csv", "exploration.json"];

/// What `archived.json` says.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
struct Archived {
    /// Frames the run trained.
    frames: u64,
    /// The files kept.
    kept: Vec<String>,
    /// Why there is no checkpoint.
    note: String,
}

/// What `agir repro dowham` was asked for.
#[derive(Clone, Debug)]
pub struct Dowham {
    /// The environment id.
    pub env: String,
    /// Method keys, in figure order.
    pub methods: Vec<String>,
    /// `smoke` or `paper`.
    pub scale: String,
    /// Seeds 0..N.
    pub seeds: u64,
    /// Frames per run (overrides the scale's).
    pub frames: Option<u64>,
    /// Train without the extrinsic reward.
    pub rewardless: bool,
    /// Extra `key=value` config overrides for every run.
    pub sets: Vec<String>,
    /// Output directory.
    pub out: PathBuf,
    /// The command line, for the summary.
    pub command: String,
}

/// Parses `--methods a,b,c`.
pub fn parse_methods(list: &str) -> Result<Vec<String>, LabError> {
    let mut out: Vec<String> = Vec::new();
    for m in list.split(',').map(str::trim).filter(|m| !m.is_empty()) {
        if !METHODS.iter().any(|p| p.0 == m) {
            return Err(LabError::Config(format!(
                "unknown method `{m}` in --methods: choose from {}",
                METHODS.map(|p| p.0).join(",")
            )));
        }
        if !out.iter().any(|o| o == m) {
            out.push(m.to_string());
        }
    }
    if out.is_empty() {
        return Err(LabError::Config(
            "--methods is empty: give e.g. --methods dowham,count,rnd,ride,amigo,none".into(),
        ));
    }
    Ok(out)
}

impl Dowham {
    /// Where this experiment stands in its output directory, run by run (see
    /// [`super::status`]): read while it trains, without locking or writing anything.
    pub fn status(&self) -> Result<Vec<String>, LabError> {
        let runs = self.runs()?;
        let status: Vec<super::status::RunStatus> = runs
            .iter()
            .map(|r| {
                super::status::RunStatus::read(
                    &self.method_key(r.method),
                    r.seed,
                    &r.dir,
                    r.config.total_frames,
                )
            })
            .collect();
        Ok(super::status::report(&self.out, &status))
    }

    /// Copies the record of every finished run ([`ARCHIVED_PARTS`], not the checkpoint) to
    /// `dest/METHOD/seedS`, each file atomically, with [`ARCHIVED_FILE`]; runs not finished are
    /// left out. Trains nothing and writes nothing in the experiment's own directory. One line
    /// per run.
    pub fn archive(&self, dest: &Path) -> Result<Vec<String>, LabError> {
        let same = |a: &Path, b: &Path| match (a.canonicalize(), b.canonicalize()) {
            (Ok(a), Ok(b)) => a == b,
            _ => a == b,
        };
        if same(dest, &self.out) {
            return Err(LabError::Config(format!(
                "--archive {}: that is the experiment's own directory; give another one",
                dest.display()
            )));
        }
        let mut lines = Vec::new();
        for r in self.runs()? {
            let key = self.method_key(r.method);
            let st = super::status::RunStatus::read(&key, r.seed, &r.dir, r.config.total_frames);
            if !st.done() {
                lines.push(format!(
                    "{key} seed {}: not finished ({} of {} frames), not archived",
                    r.seed, st.frames, r.config.total_frames
                ));
                continue;
            }
            let to = dest.join(&key).join(format!("seed{}", r.seed));
            std::fs::create_dir_all(&to).map_err(|e| LabError::io(&to, e))?;
            for part in ARCHIVED_PARTS {
                let from = r.dir.join(part);
                let bytes = std::fs::read(&from).map_err(|e| LabError::io(&from, e))?;
                crate::run_dir::write_atomic(&to.join(part), &bytes)?;
            }
            let record = Archived {
                frames: st.frames,
                kept: ARCHIVED_PARTS.map(String::from).to_vec(),
                note: format!(
                    "archived from {} by `agir repro dowham --archive`; the checkpoint was not \
                     kept, so the run is read back, not resumed or extended",
                    r.dir.display()
                ),
            };
            let json = serde_json::to_value(&record)
                .map_err(|e| LabError::Run(format!("archived.json: {e}")))?;
            crate::run_dir::write_json(&to.join(ARCHIVED_FILE), &json)?;
            lines.push(format!(
                "{key} seed {}: archived to {} ({} frames)",
                r.seed,
                to.display(),
                st.frames
            ));
        }
        Ok(lines)
    }

    /// The config of one run.
    pub fn run_config(&self, method: &str, seed: u64) -> Result<ImpalaConfig, LabError> {
        if !METHODS.iter().any(|p| p.0 == method) {
            return Err(LabError::Config(format!("no preset for method `{method}`")));
        }
        super::refuse_owned_sets(
            &self.sets,
            &[
                ("seed", "--seeds"),
                ("env", "--env"),
                ("rewardless", "--rewardless"),
                ("total_frames", "--frames"),
                ("intrinsic.method", "--methods"),
            ],
        )?;
        let preset = format!("impala-{method}");
        let frames = match (self.frames, self.scale.as_str()) {
            (Some(0), _) => return Err(LabError::Config("--frames must be at least 1".into())),
            (Some(f), _) => Some(f),
            (None, "paper") => Some(
                PAPER_FRAMES
                    .iter()
                    .find(|p| p.0 == self.env)
                    .map_or(10_000_000, |p| p.1),
            ),
            (None, _) => None,
        };
        let mut sets = vec![
            format!("env=\"{}\"", self.env),
            format!("seed={seed}"),
            format!("rewardless={}", self.rewardless),
        ];
        if let Some(f) = frames {
            sets.push(format!("total_frames={f}"));
        }
        let scaled = presets::shipped_at(&preset, Some(&self.scale), &sets)?;
        let frames = RunConfig::from_toml(&scaled)?.into_impala()?.total_frames;
        // About 100 points per curve, and at least 5 checkpoints per run.
        sets.push(format!("log_every={}", (frames / 100).clamp(1000, 100_000)));
        sets.push(format!(
            "checkpoint_every={}",
            (frames / 5).clamp(10_000, 1_000_000)
        ));
        sets.extend(self.sets.iter().cloned());
        let text = presets::shipped_at(&preset, Some(&self.scale), &sets)?;
        RunConfig::from_toml(&text)?.into_impala()
    }
}

/// Refuses to resume a directory that holds another run (the budget and the logging cadence
/// may differ).
fn check_same_run(dir: &Path, cfg: &ImpalaConfig) -> Result<(), LabError> {
    super::check_same_run(dir, cfg, ImpalaConfig::from_toml, |c| ImpalaConfig {
        total_frames: 0,
        log_every: 1,
        checkpoint_every: 0,
        ..c.clone()
    })
}

/// One run's curves and records, read back from its directory.
pub struct RunResult {
    frames: Vec<f64>,
    returns: Vec<f64>,
    solved: Vec<f64>,
    sps: f64,
    policy_lag: f64,
    exploration: Exploration,
}

fn read_run(dir: &Path) -> Result<RunResult, LabError> {
    let table = read_metrics(dir)?;
    let missing = |what: &str| {
        LabError::RunDir(format!(
            "{}: metrics.csv has no {what} column",
            dir.display()
        ))
    };
    let (frames, returns) = table
        .xy("frames", "charts/episodic_return")
        .ok_or_else(|| missing("frames / charts/episodic_return"))?;
    let (_, solved) = table
        .xy("frames", "charts/task_solved_rate")
        .ok_or_else(|| missing("charts/task_solved_rate"))?;
    let sps = table
        .column("charts/SPS")
        .and_then(|c| c.into_iter().flatten().next_back())
        .unwrap_or(0.0);
    let lags: Vec<f64> = table
        .column("charts/policy_lag")
        .map(|c| c.into_iter().flatten().collect())
        .unwrap_or_default();
    let policy_lag = lags.iter().sum::<f64>() / lags.len().max(1) as f64;
    let exploration = Exploration::read(dir)?;
    Ok(RunResult {
        policy_lag,
        frames,
        returns,
        solved,
        sps,
        exploration,
    })
}

/// The first frame count at which `returns` reaches `target` (a censored value, the run's last
/// frame count, when it never does), and whether it did.
pub fn frames_to_reach(frames: &[f64], returns: &[f64], target: f64) -> (f64, bool) {
    match frames.iter().zip(returns).find(|(_, &r)| r >= target) {
        Some((&f, _)) => (f, true),
        None => (frames.last().copied().unwrap_or(0.0), false),
    }
}

/// A run's plateau, the best mean return (last 100 episodes) its curve reached, and the frames
/// at which the curve first reached `share` of it (Fig. 3.7's sample efficiency, per run);
/// censored at the budget when the run never returned anything.
pub fn frames_to_plateau_share(frames: &[f64], returns: &[f64], share: f64) -> (f64, bool) {
    let plateau = returns.iter().copied().fold(0.0f64, f64::max);
    if plateau <= 0.0 {
        return (frames.last().copied().unwrap_or(0.0), false);
    }
    frames_to_reach(frames, returns, share * plateau)
}

impl Experiment for Dowham {
    type Config = ImpalaConfig;
    type Outcome = RunResult;

    fn runs(&self) -> Result<Vec<RunSpec<ImpalaConfig>>, LabError> {
        let seeds = super::seeds(self.seeds)?;
        crate::envs::grid_env(&self.env).map_err(|e| LabError::Config(format!("--env: {e}")))?;
        let mut runs = Vec::new();
        for (m, method) in self.methods.iter().enumerate() {
            for &seed in &seeds {
                let config = self.run_config(method, seed)?;
                let dir = self.out.join(method).join(format!("seed{seed}"));
                check_same_run(&dir, &config)?;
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

    fn train(&self, run: &RunSpec<ImpalaConfig>) -> Result<RunResult, LabError> {
        if run.dir.join(ARCHIVED_FILE).exists() && !run.dir.join("checkpoint").exists() {
            let key = self.method_key(run.method);
            let st =
                super::status::RunStatus::read(&key, run.seed, &run.dir, run.config.total_frames);
            if !st.done() {
                return Err(LabError::RunDir(format!(
                    "{}: an archived run of {} frames, without its checkpoint, cannot continue \
                     to {}: remove the directory to train it again",
                    run.dir.display(),
                    st.frames,
                    run.config.total_frames
                )));
            }
            eprintln!(
                "{key} seed {}: archived run ({} frames, no checkpoint), read back",
                run.seed, st.frames
            );
            return read_run(&run.dir);
        }
        let opts = RunOptions {
            run_dir: Some(&run.dir),
            progress: ProgressMode::Plain,
            resume: true,
            stop_at: None,
        };
        let o = crate::envs::train_impala(&run.config, opts)?;
        if o.episodes.is_empty() && o.sps == 0.0 {
            // A finished run, only read back.
            eprintln!(
                "{} seed {}: already trained ({} frames)",
                self.methods[run.method], run.seed, o.frames
            );
        } else {
            eprintln!(
                "{} seed {}: {} frames, last-100 return {:.3}, {:.0} frames/s",
                self.methods[run.method],
                run.seed,
                o.frames,
                o.recent_return(100),
                o.sps
            );
        }
        read_run(&run.dir)
    }

    fn out(&self) -> &Path {
        &self.out
    }

    fn method_key(&self, method: usize) -> String {
        self.methods[method].clone()
    }

    fn report(
        &self,
        runs: Vec<(RunSpec<ImpalaConfig>, RunResult)>,
    ) -> Result<Vec<String>, LabError> {
        let frames = runs.first().map_or(0, |r| r.0.config.total_frames);
        let results: Vec<(usize, RunResult)> =
            runs.into_iter().map(|(s, r)| (s.method, r)).collect();
        let summary = self.summarise(&results, frames)?;
        let path = summary.write(self.out.join("summary.json"))?;
        self.figure(&results)?;
        let mut lines = vec![format!(
            "wrote {} and {}",
            path.display(),
            self.out.join("learning-curves.png").display()
        )];
        for method in &self.methods {
            let m = &summary.methods[method].metrics;
            lines.push(format!(
                "{method:7} final return {:.3} ± {:.3}   plateau {:.3}, its 0.5 / 0.9 at {:.0} / \
                 {:.0} frames   frames to {THRESHOLD} x best {:.0} (reached {:.0}%)   task \
                 solved {:.2}%",
                m["final_return"].mean,
                m["final_return"].std,
                m["plateau_return"].mean,
                m["frames_to_half_plateau"].mean,
                m["frames_to_90pct_plateau"].mean,
                m["frames_to_threshold"].mean,
                100.0 * m["reached_threshold"].mean,
                100.0 * m["task_solved_share"].mean,
            ));
        }
        Ok(lines)
    }
}

impl Dowham {
    fn summarise(&self, results: &[(usize, RunResult)], frames: u64) -> Result<Summary, LabError> {
        let mut summary = Summary::new(
            "dowham",
            &self.scale,
            super::seeds(self.seeds)?,
            frames,
            self.command.clone(),
        );
        let final_of = |r: &RunResult| r.returns.last().copied().unwrap_or(0.0);
        let mean_final = |m: usize| {
            let v: Vec<f64> = results
                .iter()
                .filter(|r| r.0 == m)
                .map(|r| final_of(&r.1))
                .collect();
            v.iter().sum::<f64>() / v.len().max(1) as f64
        };
        let best = (0..self.methods.len())
            .map(mean_final)
            .fold(0.0f64, f64::max);
        for (m, method) in self.methods.iter().enumerate() {
            let runs: Vec<&RunResult> = results.iter().filter(|r| r.0 == m).map(|r| &r.1).collect();
            let per = |f: &dyn Fn(&RunResult) -> f64| runs.iter().map(|r| f(r)).collect::<Vec<_>>();
            summary.insert_per_seed(method, "final_return", &per(&final_of))?;
            // With no return anywhere (rewardless runs) the threshold is out of reach.
            let target = if best > 0.0 {
                THRESHOLD * best
            } else {
                f64::INFINITY
            };
            let reach = |r: &RunResult| frames_to_reach(&r.frames, &r.returns, target);
            summary.insert_per_seed(method, "frames_to_threshold", &per(&|r| reach(r).0))?;
            summary.insert_per_seed(
                method,
                "reached_threshold",
                &per(&|r| f64::from(u8::from(reach(r).1))),
            )?;
            summary.insert_per_seed(
                method,
                "plateau_return",
                &per(&|r| r.returns.iter().copied().fold(0.0f64, f64::max)),
            )?;
            for (key, share) in [
                ("frames_to_half_plateau", 0.5),
                ("frames_to_90pct_plateau", 0.9),
            ] {
                summary.insert_per_seed(
                    method,
                    key,
                    &per(&|r| frames_to_plateau_share(&r.frames, &r.returns, share).0),
                )?;
            }
            summary.insert_per_seed(
                method,
                "final_task_solved_rate",
                &per(&|r| r.solved.last().copied().unwrap_or(0.0)),
            )?;
            summary.insert_per_seed(
                method,
                "task_solved_share",
                &per(&|r| r.exploration.task_solved_share()),
            )?;
            summary.insert_per_seed(
                method,
                "episodes",
                &per(&|r| r.exploration.episodes as f64),
            )?;
            summary.insert_per_seed(method, "frames", &per(&|r| r.exploration.frames as f64))?;
            summary.insert_per_seed(method, "frames_per_sec", &per(&|r| r.sps))?;
            summary.insert_per_seed(method, "policy_lag", &per(&|r| r.policy_lag))?;
        }
        Ok(summary)
    }

    fn figure(&self, results: &[(usize, RunResult)]) -> Result<(), LabError> {
        let frames = results
            .iter()
            .filter_map(|r| r.1.frames.last().copied())
            .fold(1.0f64, f64::max);
        let grid = plot::linspace(0.0, frames, 80);
        let series = |pick: &dyn Fn(&RunResult) -> &[f64]| -> Vec<Series> {
            self.methods
                .iter()
                .enumerate()
                .map(|(m, method)| {
                    let runs: Vec<(Vec<f64>, Vec<f64>)> = results
                        .iter()
                        .filter(|r| r.0 == m)
                        .map(|r| (r.1.frames.clone(), pick(&r.1).to_vec()))
                        .collect();
                    Series::from_seeds(label(method).to_string(), &runs, &grid, Colour::palette(m))
                })
                .collect()
        };
        let rewardless = if self.rewardless { " (rewardless)" } else { "" };
        let panels = [
            Panel::curves(
                format!("{}{rewardless}: return", self.env),
                "frames",
                "mean return, last 100 episodes",
                series(&|r| &r.returns),
            ),
            Panel::curves(
                format!("{}{rewardless}: task solved", self.env),
                "frames",
                "share of the last 100 episodes",
                series(&|r| &r.solved),
            )
            .with_y_range(0.0, 1.0),
        ];
        plot::panels(self.out.join("learning-curves.png"), &panels)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn methods_are_checked_and_deduplicated() {
        assert_eq!(
            parse_methods("dowham, count,dowham").unwrap(),
            vec!["dowham", "count"]
        );
        let e = parse_methods("dowham,icm").unwrap_err().to_string();
        assert!(e.contains("unknown method `icm`"), "{e}");
        assert!(parse_methods(",").is_err());
    }

    #[test]
    fn frames_to_a_share_of_the_plateau_are_the_runs_own() {
        let f = [10.0, 20.0, 30.0, 40.0];
        let r = [0.0, 0.3, 0.8, 0.7];
        assert_eq!(frames_to_plateau_share(&f, &r, 0.5), (30.0, true));
        assert_eq!(
            frames_to_plateau_share(&f, &[0.0, 0.5, 0.5, 1.0], 0.5),
            (20.0, true)
        );
        assert_eq!(frames_to_plateau_share(&f, &[0.0; 4], 0.5), (40.0, false));
    }

    #[test]
    fn frames_to_reach_is_censored_at_the_budget() {
        let f = [10.0, 20.0, 30.0];
        assert_eq!(frames_to_reach(&f, &[0.1, 0.5, 0.9], 0.45), (20.0, true));
        assert_eq!(frames_to_reach(&f, &[0.1, 0.2, 0.3], 0.45), (30.0, false));
    }

    #[test]
    fn every_preset_resolves_for_every_scale_and_environment() {
        for (method, _) in METHODS {
            for scale in ["smoke", "paper"] {
                let req = Dowham {
                    env: "MiniGrid-KeyCorridorS3R3-v0".into(),
                    methods: vec![method.into()],
                    scale: scale.into(),
                    seeds: 1,
                    frames: None,
                    rewardless: true,
                    sets: vec![],
                    out: PathBuf::from("unused"),
                    command: String::new(),
                };
                let cfg = req.run_config(method, 3).unwrap();
                assert_eq!(cfg.env, "MiniGrid-KeyCorridorS3R3-v0");
                assert_eq!((cfg.seed, cfg.rewardless), (3, true));
                assert_eq!(cfg.intrinsic.name(), method);
                let want = if scale == "smoke" { 40_000 } else { 20_000_000 };
                assert_eq!(cfg.total_frames, want);
                assert_eq!(cfg.log_every, (want / 100).clamp(1000, 100_000));
            }
        }
    }
}
