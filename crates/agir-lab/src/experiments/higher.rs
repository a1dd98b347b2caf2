//! `agir repro higher`: goal-conditioned DQN on FetchAttr with each relabelling method (thesis
//! Fig. 4.3-4.6): DQN, HER, noisy HER, HIGhER and reward shaping, the same seeds, the summary
//! and the figures. Each (method, seed) run lives in `OUT/METHOD/seedS`, resumed from its
//! checkpoint when one is there and read back when it has finished.
//!
//! Methods are the relabelling names (`dqn`, `her`, `noisy:P`, `higher`, `reward`) and
//! `higher:K`, HIGhER switched on after K positive trajectories (Fig. 4.5). HER and noisy HER
//! decay epsilon four times faster than the others (P: 1e5 against 4e5 steps).

use std::path::{Path, PathBuf};

use agir_learn::higher::relabel::Method;
use agir_learn::higher::{HigherConfig, RunOptions, TrainOutcome, OUTCOME};
use agir_learn::progress::ProgressMode;

use super::{Experiment, RunSpec};
use crate::error::LabError;
use crate::plot::{self, Colour, Panel, Series};
use crate::presets;
use crate::summary::Summary;

/// The shipped preset of the runs.
pub const PRESET: &str = "higher";

/// The methods `agir repro higher` compares by default.
pub const DEFAULT_METHODS: &str = "dqn,her,higher,reward";

/// Whether the run in `dir` has trained `total_frames` (its outcome file says so).
pub fn finished(dir: &Path, total_frames: u64) -> bool {
    std::fs::read_to_string(dir.join(OUTCOME))
        .ok()
        .and_then(|t| serde_json::from_str::<TrainOutcome>(&t).ok())
        .is_some_and(|o| o.frames == total_frames)
}

/// HIGhER's comparison, as asked on the command line.
#[derive(Clone, Debug)]
pub struct Higher {
    /// Method specs, in order.
    pub methods: Vec<String>,
    /// `smoke`, `cpu` or `paper`.
    pub scale: String,
    /// Seeds `0..seeds`.
    pub seeds: u64,
    /// Environment steps per run, overriding the scale's.
    pub frames: Option<u64>,
    /// `--set key=value` overrides of the preset.
    pub sets: Vec<String>,
    /// The output directory.
    pub out: PathBuf,
    /// The command line, for the summary.
    pub command: String,
}

/// A method spec: the relabelling method and, for `higher:K`, its switch-on.
fn parse_method(spec: &str) -> Result<(Method, Option<usize>), LabError> {
    if let Some(k) = spec.strip_prefix("higher:") {
        let k = k.parse::<usize>().map_err(|_| {
            LabError::Config(format!(
                "{spec}: higher:K needs K, the positive trajectories before the generator is \
                 used, as a whole number (e.g. higher:0, higher:2000)"
            ))
        })?;
        return Ok((Method::Higher, Some(k)));
    }
    let m = spec
        .parse::<Method>()
        .map_err(|e| LabError::Config(format!("--methods: {e}; or higher:K")))?;
    Ok((m, None))
}

/// The summary key of a method spec: `noisy:0.2` becomes `noisy_0_2`, `higher:0` `higher_0`.
pub fn method_key(spec: &str) -> String {
    spec.replace([':', '.'], "_")
}

impl Higher {
    fn config(&self, spec: &str, seed: u64) -> Result<HigherConfig, LabError> {
        super::refuse_owned_sets(
            &self.sets,
            &[
                ("seed", "--seeds"),
                ("method", "--methods"),
                ("total_frames", "--frames"),
                ("generator.switch_on", "--methods higher:K"),
            ],
        )?;
        let (method, switch_on) = parse_method(spec)?;
        let base = presets::shipped_at(PRESET, Some(&self.scale), &[])?;
        let mut cfg = from_preset(&base)?;
        let mut sets = vec![format!("seed={seed}"), format!("method=\"{method}\"")];
        if matches!(method, Method::Her | Method::Noisy { .. }) {
            sets.push(format!("eps_decay_frames={}", cfg.eps_decay_frames / 4));
        }
        if let Some(k) = switch_on {
            sets.push(format!("generator.switch_on={k}"));
        }
        if let Some(f) = self.frames {
            sets.push(format!("total_frames={f}"));
            sets.push(format!("checkpoint_every={}", (f / 10).max(1000)));
            sets.push(format!("log_every={}", (f / 100).clamp(100, cfg.log_every)));
        }
        sets.extend(self.sets.iter().cloned());
        let text = presets::shipped_at(PRESET, Some(&self.scale), &sets)?;
        cfg = from_preset(&text)?;
        Ok(cfg)
    }
}

/// A HIGhER config from a resolved preset (its `algorithm` key dropped).
pub fn from_preset(text: &str) -> Result<HigherConfig, LabError> {
    let mut table: toml::Table =
        toml::from_str(text).map_err(|e| LabError::Config(e.to_string()))?;
    table.remove("algorithm");
    let text = toml::to_string(&table).map_err(|e| LabError::Config(e.to_string()))?;
    Ok(HigherConfig::from_toml(&text)?)
}

/// Refuses to resume a directory that holds another run (the budget and the logging cadence
/// may differ).
fn check_same_run(dir: &Path, cfg: &HigherConfig) -> Result<(), LabError> {
    super::check_same_run(dir, cfg, HigherConfig::from_toml, |c| HigherConfig {
        total_frames: 0,
        log_every: 1,
        checkpoint_every: 0,
        ..c.clone()
    })
}

impl Experiment for Higher {
    type Config = HigherConfig;
    type Outcome = TrainOutcome;

    fn runs(&self) -> Result<Vec<RunSpec<HigherConfig>>, LabError> {
        let seeds = super::seeds(self.seeds)?;
        if self.methods.is_empty() {
            return Err(LabError::Config(
                "--methods needs at least one of dqn, her, noisy:P, higher, higher:K, reward"
                    .into(),
            ));
        }
        let mut keys: Vec<String> = self.methods.iter().map(|m| method_key(m)).collect();
        keys.sort();
        if keys.windows(2).any(|w| w[0] == w[1]) {
            return Err(LabError::Config(format!(
                "--methods lists a method twice: {}",
                self.methods.join(",")
            )));
        }
        if let Some(0) = self.frames {
            return Err(LabError::Config("--frames must be at least 1".into()));
        }
        let mut runs = Vec::new();
        for (m, spec) in self.methods.iter().enumerate() {
            for &seed in &seeds {
                let config = self.config(spec, seed)?;
                let dir = self.out.join(method_key(spec)).join(format!("seed{seed}"));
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

    fn train(&self, run: &RunSpec<HigherConfig>) -> Result<TrainOutcome, LabError> {
        let outcome = run.dir.join(OUTCOME);
        if let Ok(text) = std::fs::read_to_string(&outcome) {
            let o: TrainOutcome = serde_json::from_str(&text)
                .map_err(|e| LabError::RunDir(format!("{} is corrupt: {e}", outcome.display())))?;
            if o.frames == run.config.total_frames {
                eprintln!(
                    "{} seed {}: already trained ({} frames)",
                    self.methods[run.method], run.seed, o.frames
                );
                return Ok(o);
            }
        }
        let _lock = crate::run_dir::DirLock::acquire(&run.dir)?;
        let text = run.config.to_toml()?;
        let same = |saved: &str| {
            HigherConfig::from_toml(saved)
                .map(|s| s == run.config)
                .map_err(LabError::from)
        };
        let again = run.dir.join("config.toml").exists();
        if again {
            // The budget may have grown: the saved config takes the new one.
            crate::run_dir::write_atomic(&run.dir.join("config.toml"), text.as_bytes())?;
        }
        let start = crate::run_dir::prepare(&run.dir, &text, again, same, "loop.json")?;
        let opts = RunOptions {
            run_dir: Some(&run.dir),
            progress: ProgressMode::Plain,
            resume: start == crate::run_dir::Start::Resume,
            stop_at: None,
        };
        let o = crate::envs::train_higher(&run.config, opts)?;
        eprintln!(
            "{} seed {}: {} frames, greedy success {:.2} (training objects), {:.2} (held-out), \
             {:.0} frames/s",
            self.methods[run.method], run.seed, o.frames, o.eval_train, o.eval_test, o.sps
        );
        Ok(o)
    }

    fn out(&self) -> &Path {
        &self.out
    }

    fn method_key(&self, method: usize) -> String {
        self.methods[method].clone()
    }

    fn report(
        &self,
        runs: Vec<(RunSpec<HigherConfig>, TrainOutcome)>,
    ) -> Result<Vec<String>, LabError> {
        let frames = runs.first().map_or(0, |r| r.0.config.total_frames);
        let mut summary = Summary::new(
            "higher",
            &self.scale,
            super::seeds(self.seeds)?,
            frames,
            self.command.clone(),
        );
        let mut lines = Vec::new();
        for (m, spec) in self.methods.iter().enumerate() {
            let of: Vec<&TrainOutcome> = runs
                .iter()
                .filter(|r| r.0.method == m)
                .map(|r| &r.1)
                .collect();
            let per =
                |f: &dyn Fn(&TrainOutcome) -> f64| of.iter().map(|o| f(o)).collect::<Vec<_>>();
            let key = method_key(spec);
            let last = |o: &TrainOutcome| o.curve.last().copied().unwrap_or_default();
            summary.insert_per_seed(&key, "success_rate", &per(&|o| o.eval_train))?;
            summary.insert_per_seed(&key, "success_rate_held_out", &per(&|o| o.eval_test))?;
            summary.insert_per_seed(
                &key,
                "train_success_rate",
                &per(&|o| o.final_train_success(5)),
            )?;
            summary.insert_per_seed(
                &key,
                "frames_to_30pct",
                &per(&|o| o.frames_to(0.3).unwrap_or(o.frames) as f64),
            )?;
            summary.insert_per_seed(
                &key,
                "reached_30pct",
                &per(&|o| f64::from(u8::from(o.frames_to(0.3).is_some()))),
            )?;
            if of
                .iter()
                .any(|o| o.curve.iter().any(|p| p.generator_accuracy.is_some()))
            {
                summary.insert_per_seed(
                    &key,
                    "generator_accuracy",
                    &per(&|o| last(o).generator_accuracy.unwrap_or(0.0)),
                )?;
            }
            if of
                .iter()
                .any(|o| o.curve.iter().any(|p| p.heldout.is_some()))
            {
                for (name, _, f) in LANGUAGE_SCORES {
                    summary.insert_per_seed(
                        &key,
                        name,
                        &per(&|o| last(o).heldout.as_ref().map_or(0.0, f)),
                    )?;
                }
            }
            for (i, part) in ["positive", "negative", "relabelled", "timeout"]
                .iter()
                .enumerate()
            {
                summary.insert_per_seed(
                    &key,
                    &format!("replay_{part}"),
                    &per(&|o| last(o).composition[i]),
                )?;
            }
            summary.insert_per_seed(&key, "frames_per_sec", &per(&|o| o.sps))?;
            let m = &summary.methods[&key].metrics;
            lines.push(format!(
                "{spec:12} success {:.3} ± {:.3} (training objects), {:.3} ± {:.3} (held-out)",
                m["success_rate"].mean,
                m["success_rate"].std,
                m["success_rate_held_out"].mean,
                m["success_rate_held_out"].std,
            ));
        }
        let path = summary.write(self.out.join("summary.json"))?;
        let figs = figures(&self.methods, &runs, &self.out)?;
        lines.insert(
            0,
            format!(
                "wrote {}{}",
                path.display(),
                figs.iter()
                    .map(|f| format!(", {}", f.display()))
                    .collect::<String>()
            ),
        );
        Ok(lines)
    }
}

/// One method's curves over seeds on `grid`.
fn series(
    label: &str,
    outcomes: &[&TrainOutcome],
    grid: &[f64],
    colour: Colour,
    pick: &dyn Fn(&agir_learn::higher::CurvePoint) -> Option<f64>,
) -> Series {
    let runs: Vec<(Vec<f64>, Vec<f64>)> = outcomes
        .iter()
        .map(|o| {
            o.curve
                .iter()
                .filter_map(|p| pick(p).map(|y| (p.frames as f64, y)))
                .unzip()
        })
        .filter(|(x, _): &(Vec<f64>, Vec<f64>)| !x.is_empty())
        .collect();
    if runs.is_empty() {
        return Series::line(label, Vec::new(), Vec::new(), colour);
    }
    Series::from_seeds(label, &runs, grid, colour)
}

/// A reading of the generator's held-out scores.
type Score = fn(&agir_learn::higher::LanguageScores) -> f64;

/// The generator's held-out scores: summary metric, figure label, value.
const LANGUAGE_SCORES: [(&str, &str, Score); 4] = [
    ("generator_heldout_accuracy", "accuracy", |h| h.accuracy),
    ("generator_correct_attributes", "correct attributes", |h| {
        h.correct_attributes
    }),
    ("generator_irrelevant_words", "irrelevant words", |h| {
        h.irrelevant_words
    }),
    (
        "generator_repeated_attributes",
        "repeated attributes",
        |h| h.repeated_attributes,
    ),
];

/// The thesis' figures that the methods run allow: fig-4.4 (success and, with `higher`, the
/// generator's accuracy and its switch-on), fig-4.3 (the noisy-HER sweep), fig-4.5 (the
/// switch-on variants) and fig-4.6 (the replay's composition under `higher`; right, its
/// generator's correct attributes, irrelevant words and repeated attributes on held-out goals).
fn figures(
    methods: &[String],
    runs: &[(RunSpec<HigherConfig>, TrainOutcome)],
    out: &Path,
) -> Result<Vec<PathBuf>, LabError> {
    let frames = runs.iter().map(|r| r.1.frames).max().unwrap_or(1) as f64;
    let grid = plot::linspace(0.0, frames, 60);
    let of = |m: usize| -> Vec<&TrainOutcome> {
        runs.iter()
            .filter(|r| r.0.method == m)
            .map(|r| &r.1)
            .collect()
    };
    let success = |p: &agir_learn::higher::CurvePoint| p.success_rate;
    let mut written = Vec::new();
    let pick = |want: &dyn Fn(&str) -> bool| -> Vec<usize> {
        (0..methods.len()).filter(|&m| want(&methods[m])).collect()
    };
    let success_panel = |title: &str, ms: &[usize]| -> Panel {
        let mut s: Vec<Series> = ms
            .iter()
            .map(|&m| series(&methods[m], &of(m), &grid, Colour::palette(m), &success))
            .collect();
        for &m in ms {
            // The switch-on bar: the mean environment step at which the generator was used.
            let on: Vec<f64> = of(m)
                .iter()
                .filter_map(|o| o.switched_on_at.map(|f| f as f64))
                .collect();
            if !on.is_empty() {
                let x = on.iter().sum::<f64>() / on.len() as f64;
                s.push(Series::line(
                    format!("{} switched on", methods[m]),
                    vec![x, x],
                    vec![0.0, 1.0],
                    Colour::palette(m).lighter(0.4),
                ));
            }
        }
        Panel::curves(title, "environment steps", "success rate", s).with_y_range(0.0, 1.0)
    };
    let main = pick(&|s| ["dqn", "her", "higher", "reward"].contains(&s));
    if !main.is_empty() {
        let mut panels = vec![success_panel("Success rate (Fig. 4.4)", &main)];
        let higher: Vec<usize> = main
            .iter()
            .copied()
            .filter(|&m| methods[m] == "higher")
            .collect();
        if let Some(&m) = higher.first() {
            panels.push(
                Panel::curves(
                    "Generator accuracy: all four attributes named (validation)",
                    "environment steps",
                    "accuracy",
                    vec![series("higher", &of(m), &grid, Colour::palette(m), &|p| {
                        p.generator_accuracy
                    })],
                )
                .with_y_range(0.0, 1.0),
            );
        }
        let path = out.join("fig-4.4.png");
        plot::panels(&path, &panels)?;
        written.push(path);
    }
    let noisy = pick(&|s| s.starts_with("noisy:") || s == "her" || s == "dqn");
    if methods.iter().any(|s| s.starts_with("noisy:")) {
        let path = out.join("fig-4.3.png");
        plot::panels(&path, &[success_panel("Noisy HER (Fig. 4.3)", &noisy)])?;
        written.push(path);
    }
    let switch = pick(&|s| s.starts_with("higher:"));
    if !switch.is_empty() {
        let path = out.join("fig-4.5.png");
        plot::panels(
            &path,
            &[success_panel("HIGhER switch-on (Fig. 4.5)", &switch)],
        )?;
        written.push(path);
    }
    if let Some(m) = (0..methods.len()).find(|&m| methods[m] == "higher") {
        let parts = ["positive", "negative", "relabelled", "time-out"];
        let s = parts
            .iter()
            .enumerate()
            .map(|(i, label)| {
                series(label, &of(m), &grid, Colour::palette(i), &|p| {
                    Some(p.composition[i])
                })
            })
            .collect();
        let mut panels = vec![Panel::curves(
            "Replay composition under HIGhER (Fig. 4.6)",
            "environment steps",
            "share of transitions",
            s,
        )
        .with_y_range(0.0, 1.0)];
        // Right: the generator's sentences on held-out goals, once it is trained.
        if of(m)
            .iter()
            .any(|o| o.curve.iter().any(|p| p.heldout.is_some()))
        {
            let s = LANGUAGE_SCORES[1..]
                .iter()
                .enumerate()
                .map(|(i, (_, label, f))| {
                    series(label, &of(m), &grid, Colour::palette(i), &|p| {
                        p.heldout.as_ref().map(f)
                    })
                })
                .collect();
            panels.push(
                Panel::curves(
                    "Generator on held-out goals (Fig. 4.6, right)",
                    "environment steps",
                    "words per sentence",
                    s,
                )
                .with_y_range(0.0, 4.0),
            );
        }
        let path = out.join("fig-4.6.png");
        plot::panels(&path, &panels)?;
        written.push(path);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn method_specs_parse_and_bad_ones_say_what_is_accepted() {
        assert_eq!(
            parse_method("higher:2000").unwrap(),
            (Method::Higher, Some(2000))
        );
        assert_eq!(
            parse_method("noisy:0.2").unwrap(),
            (Method::Noisy { p: 0.2 }, None)
        );
        assert_eq!(method_key("noisy:0.2"), "noisy_0_2");
        let e = parse_method("higher:soon").unwrap_err().to_string();
        assert!(e.contains("higher:K"), "{e}");
        let e = parse_method("hindsight").unwrap_err().to_string();
        assert!(e.contains("unknown method `hindsight`"), "{e}");
        let e = parse_method("noisy:1.2").unwrap_err().to_string();
        assert!(e.contains("probability in [0, 1]"), "{e}");
    }
}
