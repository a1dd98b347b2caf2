//! `agir repro dowham`: IMPALA with each intrinsic reward (DoWhaM, COUNT, RND, RIDE, AMIGo,
//! none) on one environment with the same seeds (thesis 3.6, Fig. 3.7), the summary and the
//! learning-curve figure.
//!
//! Every (method, seed) run lives in `OUT/METHOD/seedS` and is resumed from its checkpoint when
//! the command is run again: a stopped experiment continues where it stopped, a finished run is
//! only re-read, and a larger `--frames` extends the runs (the learning rate follows its own
//! horizon, `lr_decay_frames`, so an extended run is the run a longer budget would have made).
//! The summary and the figure are computed from the runs' `metrics.csv` and `exploration.json`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;

use agir_lab::envs::train_impala as train;
use agir_learn::impala::{Exploration, ImpalaConfig, RunOptions};
use agir_learn::metrics::read_metrics;
use agir_learn::plot::{self, Colour, Panel, Series};
use agir_learn::progress::ProgressMode;
use agir_learn::summary::Summary;
use anyhow::{bail, Context, Result};

use super::train::apply_sets;

/// The IMPALA presets shipped in `experiments/` (`impala-METHOD`), by method key, with the
/// figure label.
pub const IMPALA_PRESETS: [(&str, &str); 6] = [
    ("dowham", "DoWhaM"),
    ("count", "COUNT"),
    ("rnd", "RND"),
    ("ride", "RIDE"),
    ("amigo", "AMIGo"),
    ("none", "IMPALA"),
];

/// The text of method `method`'s IMPALA preset.
fn preset_text(method: &str) -> Option<&'static str> {
    IMPALA_PRESETS
        .iter()
        .any(|p| p.0 == method)
        .then(|| super::train::preset_text(&format!("impala-{method}")))
}

/// The figure label of a method key (`dowham` -> `DoWhaM`); unknown keys stand for themselves.
pub fn label(method: &str) -> &str {
    IMPALA_PRESETS
        .iter()
        .find(|p| p.0 == method)
        .map_or(method, |p| p.1)
}

/// A return reaches the threshold when it is at least this share of the best final return.
const THRESHOLD: f64 = 0.9;

/// Frames of the smoke scale (minutes for all methods on two cores).
const SMOKE_FRAMES: u64 = 40_000;

/// Paper-scale budgets by environment: what RIDE and COUNT need to reach their plateau in the
/// RIDE paper's Fig. 3 (prior-art table B2), rounded up; other environments take the presets'
/// 10 M frames.
const PAPER_FRAMES: [(&str, u64); 5] = [
    ("MiniGrid-MultiRoom-N7-S4-v0", 10_000_000),
    ("MiniGrid-MultiRoom-N12-S10-v0", 30_000_000),
    ("MiniGrid-KeyCorridorS3R3-v0", 20_000_000),
    ("MiniGrid-KeyCorridorS4R3-v0", 30_000_000),
    ("MiniGrid-ObstructedMaze-2Dlh-v0", 40_000_000),
];

/// What `agir repro dowham` was asked for.
pub struct Request<'a> {
    /// The environment id.
    pub env: &'a str,
    /// Method keys, in figure order.
    pub methods: Vec<String>,
    /// `smoke` or `paper`.
    pub scale: &'a str,
    /// Seeds 0..N.
    pub seeds: u64,
    /// Frames per run (overrides the scale's).
    pub frames: Option<u64>,
    /// Train without the extrinsic reward.
    pub rewardless: bool,
    /// Extra `key=value` config overrides for every run.
    pub sets: &'a [String],
    /// Output directory.
    pub out: &'a Path,
    /// Runs trained at the same time.
    pub jobs: usize,
    /// The command line, for the summary.
    pub command: String,
}

/// Parses `--methods a,b,c`.
pub fn parse_methods(list: &str) -> Result<Vec<String>> {
    let mut out: Vec<String> = Vec::new();
    for m in list.split(',').map(str::trim).filter(|m| !m.is_empty()) {
        if !IMPALA_PRESETS.iter().any(|p| p.0 == m) {
            bail!(
                "unknown method `{m}` in --methods: choose from {}",
                IMPALA_PRESETS.map(|p| p.0).join(",")
            );
        }
        if !out.iter().any(|o| o == m) {
            out.push(m.to_string());
        }
    }
    if out.is_empty() {
        bail!("--methods is empty: give e.g. --methods dowham,count,rnd,ride,amigo,none");
    }
    Ok(out)
}

/// The config of one run.
pub fn run_config(req: &Request<'_>, method: &str, seed: u64) -> Result<ImpalaConfig> {
    let text = preset_text(method).with_context(|| format!("no preset for method `{method}`"))?;
    let frames = match (req.frames, req.scale) {
        (Some(f), _) => f,
        (None, "smoke") => SMOKE_FRAMES,
        (None, "paper") => PAPER_FRAMES
            .iter()
            .find(|p| p.0 == req.env)
            .map_or(10_000_000, |p| p.1),
        (None, s) => bail!("unknown --scale `{s}`: use smoke or paper"),
    };
    if frames == 0 {
        bail!("--frames must be at least 1");
    }
    let mut sets = vec![
        format!("env=\"{}\"", req.env),
        format!("seed={seed}"),
        format!("total_frames={frames}"),
        format!("rewardless={}", req.rewardless),
        // About 100 points per curve, and at least 5 checkpoints per run.
        format!("log_every={}", (frames / 100).clamp(1000, 100_000)),
        format!("checkpoint_every={}", (frames / 5).clamp(10_000, 1_000_000)),
    ];
    sets.extend(req.sets.iter().cloned());
    let text = apply_sets(text, &sets)?;
    Ok(agir_lab::RunConfig::from_toml(&text)?.into_impala()?)
}

/// Refuses to resume a directory that holds another run (other environment, method, seed or
/// settings); the budget and the logging cadence may differ.
fn check_same_run(dir: &Path, cfg: &ImpalaConfig) -> Result<()> {
    let path = dir.join("config.toml");
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Ok(());
    };
    let old = ImpalaConfig::from_toml(&text)
        .map_err(|e| anyhow::anyhow!("{} is not a valid IMPALA config: {e}", path.display()))?;
    let norm = |c: &ImpalaConfig| ImpalaConfig {
        total_frames: 0,
        log_every: 1,
        checkpoint_every: 0,
        ..c.clone()
    };
    if norm(&old) != norm(cfg) {
        bail!(
            "{} holds a different run (its config.toml differs in more than total_frames, \
             log_every or checkpoint_every): choose another --out or remove it",
            dir.display()
        );
    }
    Ok(())
}

/// One run's curves and records, read back from its directory.
struct RunResult {
    method: usize,
    frames: Vec<f64>,
    returns: Vec<f64>,
    solved: Vec<f64>,
    sps: f64,
    policy_lag: f64,
    exploration: Exploration,
}

fn read_run(method: usize, dir: &Path) -> Result<RunResult> {
    let table = read_metrics(dir).with_context(|| format!("reading {}", dir.display()))?;
    let (frames, returns) = table
        .xy("frames", "charts/episodic_return")
        .context("metrics.csv has no frames / charts/episodic_return columns")?;
    let (_, solved) = table
        .xy("frames", "charts/task_solved_rate")
        .context("metrics.csv has no charts/task_solved_rate column")?;
    let sps = table
        .column("charts/SPS")
        .and_then(|c| c.into_iter().flatten().next_back())
        .unwrap_or(0.0);
    let lags: Vec<f64> = table
        .column("charts/policy_lag")
        .map(|c| c.into_iter().flatten().collect())
        .unwrap_or_default();
    let policy_lag = lags.iter().sum::<f64>() / lags.len().max(1) as f64;
    let exploration = Exploration::read(dir).map_err(|e| anyhow::anyhow!(e))?;
    Ok(RunResult {
        policy_lag,
        method,
        frames,
        returns,
        solved,
        sps,
        exploration,
    })
}

/// The first frame count at which `returns` reaches `target` (a censored value, the run's last
/// frame count, when it never does), and whether it did.
fn frames_to_reach(frames: &[f64], returns: &[f64], target: f64) -> (f64, bool) {
    match frames.iter().zip(returns).find(|(_, &r)| r >= target) {
        Some((&f, _)) => (f, true),
        None => (frames.last().copied().unwrap_or(0.0), false),
    }
}

/// Runs (or resumes) every (method, seed) and writes the summary and the figure.
pub fn run(req: &Request<'_>) -> Result<ExitCode> {
    if req.seeds == 0 {
        bail!("--seeds must be at least 1");
    }
    agir_grid::envs::lookup(req.env).map_err(|e| anyhow::anyhow!("--env: {e}"))?;
    let mut work: Vec<(usize, u64, ImpalaConfig, PathBuf)> = Vec::new();
    for (m, method) in req.methods.iter().enumerate() {
        for seed in 0..req.seeds {
            let cfg = run_config(req, method, seed)?;
            let dir = req.out.join(method).join(format!("seed{seed}"));
            check_same_run(&dir, &cfg)?;
            work.push((m, seed, cfg, dir));
        }
    }
    let frames = work[0].2.total_frames;
    let dirs: Vec<(usize, PathBuf)> = work.iter().map(|w| (w.0, w.3.clone())).collect();
    let queue = Mutex::new(work.into_iter());
    let errors: Mutex<Vec<String>> = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..req.jobs.max(1) {
            s.spawn(|| loop {
                let Some((m, seed, cfg, dir)) = queue.lock().map(|mut q| q.next()).ok().flatten()
                else {
                    return;
                };
                let opts = RunOptions {
                    run_dir: Some(&dir),
                    progress: ProgressMode::Plain,
                    resume: true,
                };
                match train(&cfg, opts) {
                    Ok(o) => eprintln!(
                        "{} seed {seed}: {} frames, last-100 return {:.3}, {:.0} frames/s",
                        req.methods[m],
                        o.frames,
                        o.recent_return(100),
                        o.sps
                    ),
                    Err(e) => errors
                        .lock()
                        .unwrap()
                        .push(format!("{} seed {seed}: {e}", req.methods[m])),
                }
            });
        }
    });
    let errors = errors.into_inner().unwrap();
    if !errors.is_empty() {
        bail!("runs failed:\n{}", errors.join("\n"));
    }
    let results = dirs
        .iter()
        .map(|(m, d)| read_run(*m, d))
        .collect::<Result<Vec<_>>>()?;
    let summary = summarise(req, &results, frames)?;
    let path = summary.write(req.out.join("summary.json"))?;
    figure(req, &results)?;
    println!(
        "wrote {} and {}",
        path.display(),
        req.out.join("learning-curves.png").display()
    );
    for method in &req.methods {
        let m = &summary.methods[method].metrics;
        println!(
            "{method:7} final return {:.3} ± {:.3}   frames to {THRESHOLD} x best {:.0} \
             (reached {:.0}%)   task solved {:.2}%",
            m["final_return"].mean,
            m["final_return"].std,
            m["frames_to_threshold"].mean,
            100.0 * m["reached_threshold"].mean,
            100.0 * m["task_solved_share"].mean,
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn summarise(req: &Request<'_>, results: &[RunResult], frames: u64) -> Result<Summary> {
    let mut summary = Summary::new(
        "dowham",
        req.scale,
        (0..req.seeds).collect(),
        frames,
        req.command.clone(),
    );
    let final_of = |r: &RunResult| r.returns.last().copied().unwrap_or(0.0);
    let mean_final = |m: usize| {
        let v: Vec<f64> = results
            .iter()
            .filter(|r| r.method == m)
            .map(final_of)
            .collect();
        v.iter().sum::<f64>() / v.len().max(1) as f64
    };
    let best = (0..req.methods.len())
        .map(mean_final)
        .fold(0.0f64, f64::max);
    for (m, method) in req.methods.iter().enumerate() {
        let runs: Vec<&RunResult> = results.iter().filter(|r| r.method == m).collect();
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
            "final_task_solved_rate",
            &per(&|r| r.solved.last().copied().unwrap_or(0.0)),
        )?;
        summary.insert_per_seed(
            method,
            "task_solved_share",
            &per(&|r| r.exploration.task_solved_share()),
        )?;
        summary.insert_per_seed(method, "episodes", &per(&|r| r.exploration.episodes as f64))?;
        summary.insert_per_seed(method, "frames", &per(&|r| r.exploration.frames as f64))?;
        summary.insert_per_seed(method, "frames_per_sec", &per(&|r| r.sps))?;
        summary.insert_per_seed(method, "policy_lag", &per(&|r| r.policy_lag))?;
    }
    Ok(summary)
}

fn figure(req: &Request<'_>, results: &[RunResult]) -> Result<()> {
    let frames = results
        .iter()
        .filter_map(|r| r.frames.last().copied())
        .fold(1.0f64, f64::max);
    let grid = plot::linspace(0.0, frames, 80);
    let series = |pick: &dyn Fn(&RunResult) -> &[f64]| -> Vec<Series> {
        req.methods
            .iter()
            .enumerate()
            .map(|(m, method)| {
                let runs: Vec<(Vec<f64>, Vec<f64>)> = results
                    .iter()
                    .filter(|r| r.method == m)
                    .map(|r| (r.frames.clone(), pick(r).to_vec()))
                    .collect();
                Series::from_seeds(label(method).to_string(), &runs, &grid, Colour::palette(m))
            })
            .collect()
    };
    let rewardless = if req.rewardless { " (rewardless)" } else { "" };
    let panels = [
        Panel::curves(
            format!("{}{rewardless}: return", req.env),
            "frames",
            "mean return, last 100 episodes",
            series(&|r| &r.returns),
        ),
        Panel::curves(
            format!("{}{rewardless}: task solved", req.env),
            "frames",
            "share of the last 100 episodes",
            series(&|r| &r.solved),
        )
        .with_y_range(0.0, 1.0),
    ];
    plot::panels(req.out.join("learning-curves.png"), &panels)?;
    Ok(())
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
    fn frames_to_reach_is_censored_at_the_budget() {
        let f = [10.0, 20.0, 30.0];
        assert_eq!(frames_to_reach(&f, &[0.1, 0.5, 0.9], 0.45), (20.0, true));
        assert_eq!(frames_to_reach(&f, &[0.1, 0.2, 0.3], 0.45), (30.0, false));
    }

    #[test]
    fn every_preset_resolves_for_every_scale_and_environment() {
        for (method, _) in IMPALA_PRESETS {
            for scale in ["smoke", "paper"] {
                let req = Request {
                    env: "MiniGrid-KeyCorridorS3R3-v0",
                    methods: vec![method.into()],
                    scale,
                    seeds: 1,
                    frames: None,
                    rewardless: true,
                    sets: &[],
                    out: Path::new("unused"),
                    jobs: 1,
                    command: String::new(),
                };
                let cfg = run_config(&req, method, 3).unwrap();
                assert_eq!(cfg.env, "MiniGrid-KeyCorridorS3R3-v0");
                assert_eq!((cfg.seed, cfg.rewardless), (3, true));
                assert_eq!(cfg.intrinsic.name(), method);
                let want = if scale == "smoke" {
                    SMOKE_FRAMES
                } else {
                    20_000_000
                };
                assert_eq!(cfg.total_frames, want);
            }
        }
    }
}
