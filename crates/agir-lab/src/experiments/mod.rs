//! The experiments of `agir repro`: each a set of runs (methods x seeds), built from presets at a
//! scale, trained (several at once with `--jobs`), then summarised into `OUT/summary.json`
//! (MISSION.md's shared shape) and drawn as the thesis' figures.
//!
//! An experiment is one [`Experiment`] implementation in a file of its own: [`dqn_f`] (thesis
//! Fig. 2.8-2.10, on the grid and on text) and [`dowham`] (Fig. 3.7). [`run`] is the scheduler
//! they share.

pub mod dowham;
pub mod dqn_f;
pub mod higher;
pub mod higher_generator;
pub mod isr;
pub mod status;
pub mod sweep;

use std::path::PathBuf;
use std::sync::Mutex;

use crate::error::LabError;

/// One run of an experiment.
#[derive(Clone, Debug)]
pub struct RunSpec<C> {
    /// Index of the method, in the experiment's method order.
    pub method: usize,
    /// The run seed.
    pub seed: u64,
    /// The run's resolved config.
    pub config: C,
    /// Its run directory (`OUT/METHOD/seedS`).
    pub dir: PathBuf,
}

/// An experiment of `agir repro`.
pub trait Experiment: Sync {
    /// A run's config.
    type Config: Send + Sync;
    /// What a finished run hands to the report.
    type Outcome: Send;

    /// Every run, built and checked before any trains (so a bad option fails at once).
    fn runs(&self) -> Result<Vec<RunSpec<Self::Config>>, LabError>;

    /// Trains (or resumes) one run into its directory.
    fn train(&self, run: &RunSpec<Self::Config>) -> Result<Self::Outcome, LabError>;

    /// The output directory (locked while the experiment runs).
    fn out(&self) -> &std::path::Path;

    /// The method key of a run, for messages.
    fn method_key(&self, method: usize) -> String;

    /// Writes the summary and the figures from every finished run (in run order) and returns
    /// the lines to print.
    fn report(
        &self,
        runs: Vec<(RunSpec<Self::Config>, Self::Outcome)>,
    ) -> Result<Vec<String>, LabError>;
}

/// A finished run: its index in run order, its spec and its outcome.
type Finished<X> = (
    usize,
    RunSpec<<X as Experiment>::Config>,
    <X as Experiment>::Outcome,
);

/// Trains every run of `exp`, `jobs` at a time, then writes its report. Runs that fail are
/// all reported together, after the others have finished.
pub fn run<X: Experiment>(exp: &X, jobs: usize) -> Result<Vec<String>, LabError> {
    if jobs == 0 {
        return Err(LabError::Config(
            "--jobs must be at least 1 (runs trained at the same time)".into(),
        ));
    }
    // Every run is built and checked first: a bad option creates no directory.
    let specs = exp.runs()?;
    let _lock = crate::run_dir::DirLock::acquire(exp.out())?;
    let n = specs.len();
    let queue = Mutex::new(specs.into_iter().enumerate());
    let done: Mutex<Vec<Finished<X>>> = Mutex::new(Vec::new());
    let errors: Mutex<Vec<String>> = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..jobs.min(n.max(1)) {
            s.spawn(|| loop {
                let next = queue.lock().map(|mut q| q.next()).ok().flatten();
                let Some((i, spec)) = next else {
                    return;
                };
                match exp.train(&spec) {
                    Ok(o) => done
                        .lock()
                        .unwrap_or_else(|e| e.into_inner())
                        .push((i, spec, o)),
                    Err(e) => errors
                        .lock()
                        .unwrap_or_else(|e| e.into_inner())
                        .push(format!(
                            "{} seed {}: {e}",
                            exp.method_key(spec.method),
                            spec.seed
                        )),
                }
            });
        }
    });
    let errors = errors.into_inner().unwrap_or_else(|e| e.into_inner());
    if !errors.is_empty() {
        return Err(LabError::Run(format!(
            "runs failed:\n{}",
            errors.join("\n")
        )));
    }
    let mut done = done.into_inner().unwrap_or_else(|e| e.into_inner());
    done.sort_by_key(|d| d.0);
    exp.report(done.into_iter().map(|(_, s, o)| (s, o)).collect())
}

/// Refuses to resume `dir` when its `config.toml` holds another run: `parse` reads it, and the
/// saved and the asked config must agree once `budget_free` has reset what may change between
/// resumes (the budget and the logging cadence). No saved config: a new run.
pub fn check_same_run<C: PartialEq>(
    dir: &std::path::Path,
    cfg: &C,
    parse: impl Fn(&str) -> Result<C, agir_learn::config::ConfigError>,
    budget_free: impl Fn(&C) -> C,
) -> Result<(), LabError> {
    let path = dir.join("config.toml");
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Ok(());
    };
    let old = parse(&text)
        .map_err(|e| LabError::RunDir(format!("{} is not a valid config: {e}", path.display())))?;
    if budget_free(&old) != budget_free(cfg) {
        return Err(LabError::RunDir(format!(
            "{} holds a different run (its config.toml differs in more than total_frames, \
             log_every or checkpoint_every): choose another --out or remove it",
            dir.display()
        )));
    }
    Ok(())
}

/// The most seeds an experiment runs per method (the thesis uses 5 to 9).
pub const MAX_SEEDS: u64 = 1000;

/// Checks a seed count and returns the seeds `0..n`.
pub fn seeds(n: u64) -> Result<Vec<u64>, LabError> {
    if n == 0 || n > MAX_SEEDS {
        return Err(LabError::Config(format!(
            "--seeds must be from 1 to {MAX_SEEDS} (seeds 0..N per method), got {n}"
        )));
    }
    Ok((0..n).collect())
}

/// Refuses `--set` values for keys the experiment sets itself for every run (`owned`: each key
/// with the option that sets it), which would otherwise silently override every run's seed,
/// environment or method.
pub fn refuse_owned_sets(sets: &[String], owned: &[(&str, &str)]) -> Result<(), LabError> {
    for set in sets {
        let key = set.split('=').next().unwrap_or_default().trim();
        if let Some((_, option)) = owned.iter().find(|(k, _)| *k == key) {
            return Err(LabError::Config(format!(
                "--set {set}: the experiment sets `{key}` for each of its runs; use {option} instead"
            )));
        }
    }
    Ok(())
}
