//! The shared `summary.json` of every `agir repro`, and atomic file writing.
//!
//! Every reproduction writes `OUT/summary.json` in one shape (MISSION.md, "Runs and results") so
//! results can be compared by machines across experiments:
//!
//! ```json
//! { "experiment": "dqn-f-grid", "scale": "smoke", "seeds": [0, 1], "frames_per_seed": 20000,
//!   "command": "agir repro dqn-f-grid --scale smoke --seeds 2 --out runs/x",
//!   "methods": { "dqn": { "metrics": { "success_rate":
//!                  { "mean": 0.21, "std": 0.014, "per_seed": [0.2, 0.22] } } } } }
//! ```
//!
//! Method keys (`dqn`, `dqn_f`, `dowham`, ...) and metric names (`success_rate`,
//! `forbidden_per_episode`, ...) are lower snake case; [`Summary::write`] refuses anything else.
//! The standard deviation over seeds is the sample one (see [`mean_std`]), the same one the
//! figures of [`crate::plot`] shade.

use std::collections::BTreeMap;
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

use agir_learn::atomic::write_atomic;

use serde::{Deserialize, Serialize};

/// Name of the summary file inside a reproduction's output directory.
pub const SUMMARY_FILE: &str = "summary.json";

/// What can go wrong building, writing or reading a [`Summary`].
#[derive(Debug, thiserror::Error)]
pub enum SummaryError {
    /// A method key or metric name is not lower snake case.
    #[error(
        "{kind} `{key}` is not lower snake case: use only a-z, 0-9 and single `_`, starting with \
         a letter (for example `dqn_f`, `success_rate`)"
    )]
    InvalidKey {
        /// `method key` or `metric name`.
        kind: &'static str,
        /// The offending key.
        key: String,
    },
    /// A metric has no per-seed value.
    #[error(
        "metric `{metric}` of method `{method}` has no per-seed value: give one value per seed"
    )]
    EmptyMetric {
        /// The method key.
        method: String,
        /// The metric name.
        metric: String,
    },
    /// A metric holds NaN or an infinity, which JSON cannot carry.
    #[error(
        "metric `{metric}` of method `{method}` holds a non-finite value ({value}): JSON has no \
         NaN or infinity; check the run that produced it"
    )]
    NonFinite {
        /// The method key.
        method: String,
        /// The metric name.
        metric: String,
        /// The offending value.
        value: f64,
    },
    /// Reading or writing the file failed.
    #[error("cannot {action} {path}: {source}")]
    Io {
        /// `read` or `write`.
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: io::Error,
    },
    /// The file is not a summary in the shared shape.
    #[error("{path} is not a summary.json in agir's shape: {source}")]
    Json {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: serde_json::Error,
    },
}

/// The result of one `agir repro NAME`: every method's metrics over seeds.
///
/// Field order is the order of the JSON keys. Methods and metrics are sorted by key, so two
/// summaries of the same experiment diff line by line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Summary {
    /// Experiment name, as given to `agir repro` (for example `dqn-f-grid`).
    pub experiment: String,
    /// Budget preset the run used (for example `smoke`, `full`).
    pub scale: String,
    /// Seeds, in the order of every `per_seed` list.
    pub seeds: Vec<u64>,
    /// Environment frames each seed was trained for.
    pub frames_per_seed: u64,
    /// The command line that reproduces this summary.
    pub command: String,
    /// Metrics per method, by lower-snake-case method key.
    pub methods: BTreeMap<String, MethodSummary>,
}

/// The metrics of one method of a [`Summary`].
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MethodSummary {
    /// Metric by lower-snake-case name that says its unit (`success_rate`,
    /// `forbidden_per_episode`).
    pub metrics: BTreeMap<String, MetricSummary>,
}

/// One metric over seeds: mean, standard deviation and the value of each seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricSummary {
    /// Mean over seeds.
    pub mean: f64,
    /// Sample standard deviation over seeds (ddof = 1); 0 for a single seed.
    pub std: f64,
    /// One value per seed, in the order of [`Summary::seeds`].
    pub per_seed: Vec<f64>,
}

impl MetricSummary {
    /// Mean and standard deviation of `per_seed`, computed by [`mean_std`]: the sample standard
    /// deviation (ddof = 1) when there are two seeds or more, 0 for one seed. An empty slice
    /// gives NaN for both, which [`Summary::write`] refuses.
    pub fn from_per_seed(per_seed: &[f64]) -> Self {
        let (mean, std) = mean_std(per_seed);
        Self {
            mean,
            std,
            per_seed: per_seed.to_vec(),
        }
    }
}

/// Mean and sample standard deviation (ddof = 1, the unbiased variance's root, as pandas'
/// `std()`) of `values`; the deviation is 0 for one value; both are NaN for none.
///
/// Seeds are few (2 to 10), so the sample deviation is the honest spread: the population one
/// (numpy's default) understates it by a factor sqrt((n-1)/n).
pub fn mean_std(values: &[f64]) -> (f64, f64) {
    let n = values.len();
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    if n == 1 {
        return (mean, 0.0);
    }
    let var = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1) as f64;
    (mean, var.sqrt())
}

/// Whether `key` is lower snake case: `[a-z][a-z0-9]*(_[a-z0-9]+)*`.
pub fn is_lower_snake_case(key: &str) -> bool {
    let mut chars = key.chars();
    match chars.next() {
        Some(c) if c.is_ascii_lowercase() => {}
        _ => return false,
    }
    !key.ends_with('_')
        && !key.contains("__")
        && key
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
}

fn check_key(kind: &'static str, key: &str) -> Result<(), SummaryError> {
    if is_lower_snake_case(key) {
        Ok(())
    } else {
        Err(SummaryError::InvalidKey {
            kind,
            key: key.to_string(),
        })
    }
}

impl Summary {
    /// A summary with no method yet.
    pub fn new(
        experiment: impl Into<String>,
        scale: impl Into<String>,
        seeds: Vec<u64>,
        frames_per_seed: u64,
        command: impl Into<String>,
    ) -> Self {
        Self {
            experiment: experiment.into(),
            scale: scale.into(),
            seeds,
            frames_per_seed,
            command: command.into(),
            methods: BTreeMap::new(),
        }
    }

    /// Adds (or replaces) `metric` of `method`, after checking both are lower snake case.
    pub fn insert(
        &mut self,
        method: &str,
        metric: &str,
        value: MetricSummary,
    ) -> Result<&mut Self, SummaryError> {
        check_key("method key", method)?;
        check_key("metric name", metric)?;
        self.methods
            .entry(method.to_string())
            .or_default()
            .metrics
            .insert(metric.to_string(), value);
        Ok(self)
    }

    /// Adds `metric` of `method` from its per-seed values ([`MetricSummary::from_per_seed`]).
    pub fn insert_per_seed(
        &mut self,
        method: &str,
        metric: &str,
        per_seed: &[f64],
    ) -> Result<&mut Self, SummaryError> {
        self.insert(method, metric, MetricSummary::from_per_seed(per_seed))
    }

    /// Checks every key is lower snake case and every metric has finite values.
    pub fn validate(&self) -> Result<(), SummaryError> {
        for (method, m) in &self.methods {
            check_key("method key", method)?;
            for (metric, s) in &m.metrics {
                check_key("metric name", metric)?;
                if s.per_seed.is_empty() {
                    return Err(SummaryError::EmptyMetric {
                        method: method.clone(),
                        metric: metric.clone(),
                    });
                }
                let bad = [s.mean, s.std]
                    .into_iter()
                    .chain(s.per_seed.iter().copied())
                    .find(|v| !v.is_finite());
                if let Some(value) = bad {
                    return Err(SummaryError::NonFinite {
                        method: method.clone(),
                        metric: metric.clone(),
                        value,
                    });
                }
            }
        }
        Ok(())
    }

    /// The summary as pretty-printed JSON, after [`Summary::validate`].
    pub fn to_json(&self) -> Result<String, SummaryError> {
        self.validate()?;
        // Serialising plain strings, integers and finite floats cannot fail.
        Ok(serde_json::to_string_pretty(self).expect("summary serialises") + "\n")
    }

    /// Validates and writes the summary to `path` atomically ([`write_atomic`]). `path` is the
    /// file itself; a directory gets [`SUMMARY_FILE`] appended.
    pub fn write(&self, path: impl AsRef<Path>) -> Result<PathBuf, SummaryError> {
        let mut path = path.as_ref().to_path_buf();
        if path.is_dir() {
            path.push(SUMMARY_FILE);
        }
        let json = self.to_json()?;
        write_atomic(&path, json.as_bytes()).map_err(|source| SummaryError::Io {
            action: "write",
            path: path.clone(),
            source,
        })?;
        Ok(path)
    }

    /// Reads and validates a summary; `path` may be the file or its directory.
    pub fn read(path: impl AsRef<Path>) -> Result<Self, SummaryError> {
        let mut path = path.as_ref().to_path_buf();
        if path.is_dir() {
            path.push(SUMMARY_FILE);
        }
        let text = fs::read_to_string(&path).map_err(|source| SummaryError::Io {
            action: "read",
            path: path.clone(),
            source,
        })?;
        let summary: Self =
            serde_json::from_str(&text).map_err(|source| SummaryError::Json { path, source })?;
        summary.validate()?;
        Ok(summary)
    }
}
