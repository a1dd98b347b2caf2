//! The resumable experiments of `agir repro` (`dowham`, `higher`) as lists of independent runs,
//! for schedulers outside this process: `agir.sweep` trains each run as a Ray task in a process
//! of its own, then writes the report.
//!
//! A [`Sweep`] is built from a [`SweepRequest`], the `agir repro` options by name with the
//! command line's defaults, into the same experiment value the command line builds; its
//! [`Sweep::runs`], [`Sweep::train`] and [`Sweep::report`] are that experiment's own
//! (`Experiment::runs`, `Experiment::train`, and [`super::run`] over runs that have all
//! finished, which only reads them back). So a sweep's `summary.json` and figures are the ones
//! `agir repro` writes for the same runs.

use std::path::PathBuf;

use serde::Deserialize;

use super::dowham::{self, Dowham};
use super::higher::{self, Higher};
use super::Experiment;
use crate::error::LabError;

/// What a sweep is asked for: `agir repro EXPERIMENT`'s options, by the names of its flags
/// (`--set` is `sets`), with the same defaults.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepRequest {
    /// `dowham` or `higher`.
    pub experiment: String,
    /// The scale (`smoke`, `paper`; `higher` also `cpu`).
    #[serde(default = "default_scale")]
    pub scale: String,
    /// Seeds 0..N per method.
    #[serde(default = "default_seeds")]
    pub seeds: u64,
    /// The output directory.
    #[serde(default = "default_out")]
    pub out: PathBuf,
    /// The methods (default: the experiment's).
    #[serde(default)]
    pub methods: Option<Vec<String>>,
    /// Frames per run (default: the scale's).
    #[serde(default)]
    pub frames: Option<u64>,
    /// `dowham`: the environment id.
    #[serde(default)]
    pub env: Option<String>,
    /// `dowham`: train without the extrinsic reward.
    #[serde(default)]
    pub rewardless: bool,
    /// `key=value` overrides of every run's config.
    #[serde(default)]
    pub sets: Vec<String>,
}

fn default_scale() -> String {
    "smoke".into()
}

fn default_seeds() -> u64 {
    2
}

fn default_out() -> PathBuf {
    PathBuf::from("runs/repro")
}

/// The experiments a sweep can spread: those whose runs resume and are read back when done.
pub const EXPERIMENTS: [&str; 2] = ["dowham", "higher"];

/// One run of a sweep.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SweepRun {
    /// The method key.
    pub method: String,
    /// The seed.
    pub seed: u64,
    /// Its run directory.
    pub dir: PathBuf,
}

/// An experiment of `agir repro` as a list of runs.
#[derive(Clone, Debug)]
pub enum Sweep {
    /// `agir repro dowham`.
    Dowham(Dowham),
    /// `agir repro higher`.
    Higher(Higher),
}

impl Sweep {
    /// The experiment `req` names, checked (methods, seeds, environment, every run's config):
    /// nothing is created yet. `command` is recorded in the summary.
    pub fn new(req: SweepRequest, command: String) -> Result<Sweep, LabError> {
        let sweep = match req.experiment.as_str() {
            "dowham" => {
                if let Some(m) = req.methods.iter().flatten().find(|m| m.contains(',')) {
                    return Err(LabError::Config(format!(
                        "methods: `{m}` holds a comma; give a list of method names"
                    )));
                }
                let methods = match &req.methods {
                    Some(m) => dowham::parse_methods(&m.join(","))?,
                    None => dowham::parse_methods(dowham::DEFAULT_METHODS)?,
                };
                Sweep::Dowham(Dowham {
                    env: req.env.unwrap_or_else(|| dowham::DEFAULT_ENV.to_string()),
                    methods,
                    scale: req.scale,
                    seeds: req.seeds,
                    frames: req.frames,
                    rewardless: req.rewardless,
                    sets: req.sets,
                    out: req.out,
                    command,
                })
            }
            "higher" => {
                if req.env.is_some() || req.rewardless {
                    return Err(LabError::Config(
                        "higher takes no env or rewardless (its environment is FetchAttr)".into(),
                    ));
                }
                Sweep::Higher(Higher {
                    methods: req.methods.unwrap_or_else(|| {
                        higher::DEFAULT_METHODS
                            .split(',')
                            .map(str::to_string)
                            .collect()
                    }),
                    scale: req.scale,
                    seeds: req.seeds,
                    frames: req.frames,
                    sets: req.sets,
                    out: req.out,
                    command,
                })
            }
            other => {
                return Err(LabError::Config(format!(
                    "experiment `{other}` cannot be swept: choose {} (the experiments whose runs \
                     resume); run the others with `agir repro`",
                    EXPERIMENTS.join(" or ")
                )))
            }
        };
        sweep.runs()?;
        Ok(sweep)
    }

    /// The experiment's name.
    pub fn name(&self) -> &'static str {
        match self {
            Sweep::Dowham(_) => "dowham",
            Sweep::Higher(_) => "higher",
        }
    }

    /// The output directory.
    pub fn out(&self) -> &std::path::Path {
        match self {
            Sweep::Dowham(x) => x.out(),
            Sweep::Higher(x) => x.out(),
        }
    }

    /// Every run, in the experiment's order (method-major).
    pub fn runs(&self) -> Result<Vec<SweepRun>, LabError> {
        Ok(self.status()?.into_iter().map(|(r, _)| r).collect())
    }

    /// Trains run `index` of [`Sweep::runs`] into its directory, or resumes it from its
    /// checkpoint, or only reads it back when it has finished. Runs may train at the same
    /// time in separate processes; one run directory is trained by one process at a time.
    pub fn train(&self, index: usize) -> Result<(), LabError> {
        match self {
            Sweep::Dowham(x) => {
                let run = nth_run(x, index)?;
                std::fs::create_dir_all(&run.dir).map_err(|e| {
                    LabError::RunDir(format!("cannot create {}: {e}", run.dir.display()))
                })?;
                let _lock = crate::run_dir::DirLock::acquire(&run.dir)?;
                x.train(&run).map(|_| ())
            }
            // Its trainer locks the run directory itself.
            Sweep::Higher(x) => x.train(&nth_run(x, index)?).map(|_| ()),
        }
    }

    /// Once every run has finished: reads them back and writes `summary.json` and the figures
    /// exactly as `agir repro` does; returns the lines it prints. A run that has not finished
    /// is refused (it would be trained here).
    pub fn report(&self) -> Result<Vec<String>, LabError> {
        let unfinished: Vec<String> = self
            .status()?
            .into_iter()
            .filter(|(_, done)| !done)
            .map(|(r, _)| format!("{} seed {}", r.method, r.seed))
            .collect();
        if !unfinished.is_empty() {
            return Err(LabError::Run(format!(
                "runs not finished: {}; train them first",
                unfinished.join(", ")
            )));
        }
        match self {
            Sweep::Dowham(x) => super::run(x, 1),
            Sweep::Higher(x) => super::run(x, 1),
        }
    }

    /// Whether each run has trained its whole budget.
    pub fn finished(&self) -> Result<Vec<bool>, LabError> {
        Ok(self.status()?.into_iter().map(|(_, done)| done).collect())
    }

    /// Every run with whether it has trained its whole budget, from one pass over the runs.
    fn status(&self) -> Result<Vec<(SweepRun, bool)>, LabError> {
        fn of<X: Experiment>(
            x: &X,
            done: impl Fn(&super::RunSpec<X::Config>, &str) -> bool,
        ) -> Result<Vec<(SweepRun, bool)>, LabError> {
            Ok(x.runs()?
                .into_iter()
                .map(|r| {
                    let method = x.method_key(r.method);
                    let finished = done(&r, &method);
                    (
                        SweepRun {
                            method,
                            seed: r.seed,
                            dir: r.dir,
                        },
                        finished,
                    )
                })
                .collect())
        }
        match self {
            Sweep::Dowham(x) => of(x, |r, method| {
                super::status::RunStatus::read(method, r.seed, &r.dir, r.config.total_frames).done()
            }),
            Sweep::Higher(x) => of(x, |r, _| higher::finished(&r.dir, r.config.total_frames)),
        }
    }
}

fn nth_run<X: Experiment>(x: &X, index: usize) -> Result<super::RunSpec<X::Config>, LabError> {
    let mut runs = x.runs()?;
    let n = runs.len();
    if index >= n {
        return Err(LabError::Config(format!(
            "run {index} does not exist: the sweep has {n} runs (0 to {})",
            n.saturating_sub(1)
        )));
    }
    Ok(runs.swap_remove(index))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request(json: &str) -> SweepRequest {
        serde_json::from_str(json).unwrap()
    }

    #[test]
    fn a_request_builds_the_experiment_the_command_line_builds() {
        let out = std::env::temp_dir().join(format!("agir-sweep-{}", std::process::id()));
        let req = request(&format!(
            r#"{{"experiment": "dowham", "methods": ["count", "none"], "seeds": 2, "out": {:?}}}"#,
            out.display().to_string()
        ));
        let s = Sweep::new(req, "test".into()).unwrap();
        let runs = s.runs().unwrap();
        let keys: Vec<(String, u64)> = runs.iter().map(|r| (r.method.clone(), r.seed)).collect();
        let expect = [("count", 0), ("count", 1), ("none", 0), ("none", 1)];
        assert_eq!(keys, expect.map(|(m, s)| (m.to_string(), s)));
        assert_eq!(runs[3].dir, out.join("none").join("seed1"));
        assert!(!out.exists(), "building a sweep creates nothing");
        assert_eq!(s.finished().unwrap(), vec![false; 4]);
        let e = s.report().unwrap_err().to_string();
        assert!(
            e.contains("count seed 0") && e.contains("train them first"),
            "{e}"
        );
        let e = s.train(4).unwrap_err().to_string();
        assert!(e.contains("4 runs"), "{e}");
    }

    #[test]
    fn defaults_are_the_command_lines_and_bad_requests_say_what_is_wrong() {
        let s = Sweep::new(request(r#"{"experiment": "dowham"}"#), String::new()).unwrap();
        let Sweep::Dowham(d) = &s else { panic!() };
        assert_eq!(d.env, dowham::DEFAULT_ENV);
        assert_eq!(d.methods.join(","), dowham::DEFAULT_METHODS);
        assert_eq!((d.scale.as_str(), d.seeds), ("smoke", 2));
        let s = Sweep::new(request(r#"{"experiment": "higher"}"#), String::new()).unwrap();
        assert_eq!(s.runs().unwrap().len(), 8);
        for (json, says) in [
            (r#"{"experiment": "dqn-f-grid"}"#, "dowham or higher"),
            (
                r#"{"experiment": "dowham", "methods": ["dowam"]}"#,
                "unknown method",
            ),
            (r#"{"experiment": "dowham", "seeds": 0}"#, "--seeds"),
            (
                r#"{"experiment": "dowham", "env": "MiniGrid-Nope-v0"}"#,
                "--env",
            ),
            (r#"{"experiment": "higher", "env": "x"}"#, "FetchAttr"),
        ] {
            let e = Sweep::new(request(json), String::new())
                .unwrap_err()
                .to_string();
            assert!(e.contains(says), "{json}: {e}");
        }
        let typo = serde_json::from_str::<SweepRequest>(r#"{"experiment": "dowham", "seed": 1}"#);
        assert!(typo.unwrap_err().to_string().contains("seed"));
    }
}
