//! Run logging and reporting: metrics CSV, summary.json, figures, progress, atomic writes.
//!
//! Figures are written to `$CARGO_TARGET_TMPDIR/reporting-figures/` and kept, so a person can
//! look at them after `cargo test -p agir-learn --test reporting`.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use agir_lab::plot::{
    self, linspace, mean_std_over_seeds, mean_std_over_seeds_with, resample, rolling_mean,
    BarGroup, Colour, Heatmap, Interpolation, Panel, PlotError, Series,
};
use agir_lab::summary::{is_lower_snake_case, mean_std, MetricSummary, Summary, SummaryError};
use agir_learn::atomic::write_atomic;
use agir_learn::metrics::{read_metrics, MetricsError, MetricsWriter, METRICS_FILE};
use agir_learn::progress::{Progress, ProgressMode};

const COLUMNS: &[&str] = &[
    "global_step",
    "frames",
    "charts/episodic_return",
    "charts/success_rate",
    "charts/forbidden_actions",
    "charts/SPS",
    "losses/td",
    "losses/frontier",
    "losses/classifier",
];

/// A fresh, empty directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("agir-reporting-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

/// Where figures are kept for inspection.
fn figures() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("reporting-figures");
    fs::create_dir_all(&dir).unwrap();
    dir
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9 || (a.is_nan() && b.is_nan())
}

fn assert_all_close(a: &[f64], b: &[f64]) {
    assert_eq!(a.len(), b.len(), "{a:?} vs {b:?}");
    for (x, y) in a.iter().zip(b) {
        assert!(close(*x, *y), "{a:?} vs {b:?}");
    }
}

// ---------------------------------------------------------------------------------------------
// metrics.csv

#[test]
fn metrics_csv_has_declared_columns_and_one_row_per_log() {
    let dir = scratch("columns");
    let mut w = MetricsWriter::create(&dir, COLUMNS).unwrap();
    w.log(&[
        ("global_step", 1000.0),
        ("frames", 1000.0),
        ("charts/SPS", 512.5),
    ])
    .unwrap();
    w.row(2000)
        .set("frames", 2000.0)
        .set("charts/episodic_return", 0.25)
        .set("losses/td", 0.125)
        .set_opt("losses/frontier", None)
        .write()
        .unwrap();
    assert_eq!(w.rows(), 2);

    // Flushed row by row: the file is complete while the writer is still open.
    let text = fs::read_to_string(dir.join(METRICS_FILE)).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], COLUMNS.join(","));
    assert_eq!(lines[1], "1000,1000,,,,512.5,,,");
    assert_eq!(lines[2], "2000,2000,0.25,,,,0.125,,");
    assert_eq!(lines.len(), 3);

    let table = read_metrics(&dir).unwrap();
    assert_eq!(table.columns, COLUMNS);
    assert_eq!(table.rows.len(), 2);
    assert_eq!(table.column("charts/SPS").unwrap(), vec![Some(512.5), None]);
    let (x, y) = table.xy("global_step", "charts/episodic_return").unwrap();
    assert_eq!((x, y), (vec![2000.0], vec![0.25]));
    assert!(table.column("charts/nope").is_none());
}

#[test]
fn a_run_logged_under_renamed_columns_resumes_under_the_new_names() {
    let dir = scratch("renamed");
    fs::write(
        dir.join(METRICS_FILE),
        "global_step,losses/pg,losses/baseline\n100,0.5,0.25\n200,0.4,0.2\n",
    )
    .unwrap();
    let columns = ["global_step", "losses/policy_loss", "losses/value_loss"];
    let mut w = MetricsWriter::resume(&dir, &columns, 100).unwrap();
    w.row(300).set("losses/policy_loss", 0.3).write().unwrap();
    let table = read_metrics(&dir).unwrap();
    assert_eq!(table.columns, columns);
    let (steps, policy) = table.xy("global_step", "losses/policy_loss").unwrap();
    assert_eq!(steps, vec![100.0, 300.0]);
    assert_eq!(policy, vec![0.5, 0.3]);
}

#[test]
fn unknown_column_is_a_clear_error_and_writes_nothing() {
    let dir = scratch("unknown");
    let mut w = MetricsWriter::create(&dir, COLUMNS).unwrap();
    let err = w
        .log(&[("global_step", 1.0), ("charts/episode_return", 3.0)])
        .unwrap_err();
    assert!(matches!(err, MetricsError::UnknownColumn { .. }));
    let msg = err.to_string();
    assert!(msg.contains("`charts/episode_return`"), "{msg}");
    assert!(msg.contains("charts/episodic_return"), "{msg}");

    let err = w.log(&[("frames", 1.0)]).unwrap_err();
    assert!(matches!(err, MetricsError::MissingGlobalStep), "{err}");
    let err = w
        .log(&[("global_step", 1.0), ("frames", 1.0), ("frames", 2.0)])
        .unwrap_err();
    assert!(matches!(err, MetricsError::DuplicateValue { .. }), "{err}");
    assert_eq!(read_metrics(&dir).unwrap().rows.len(), 0);
}

#[test]
fn bad_column_sets_and_overwrites_are_refused() {
    let dir = scratch("bad-columns");
    let err = MetricsWriter::create(&dir, &["frames", "charts/SPS"]).unwrap_err();
    assert!(err.to_string().contains("global_step"), "{err}");
    let err = MetricsWriter::create(&dir, &["global_step", "frames", "frames"]).unwrap_err();
    assert!(err.to_string().contains("twice"), "{err}");
    let err = MetricsWriter::create(&dir, &["global_step", "a,b"]).unwrap_err();
    assert!(matches!(err, MetricsError::BadColumns(_)), "{err}");

    // A run directory that does not exist yet is made.
    MetricsWriter::create(dir.join("runs/new"), COLUMNS).unwrap();
    assert!(dir.join("runs/new").join(METRICS_FILE).exists());

    MetricsWriter::create(&dir, COLUMNS).unwrap();
    let err = MetricsWriter::create(&dir, COLUMNS).unwrap_err();
    assert!(matches!(err, MetricsError::AlreadyExists(_)), "{err}");
}

#[test]
fn resume_drops_rows_after_the_checkpoint_and_appends() {
    let dir = scratch("resume");
    {
        let mut w = MetricsWriter::create(&dir, COLUMNS).unwrap();
        for step in [100, 200, 300, 400, 500] {
            w.row(step)
                .set("charts/episodic_return", step as f64 / 1000.0)
                .write()
                .unwrap();
        }
    }
    // The interrupted run was killed half-way through a row.
    let mut f = fs::OpenOptions::new()
        .append(true)
        .open(dir.join(METRICS_FILE))
        .unwrap();
    f.write_all(b"600,,0.6").unwrap();
    drop(f);
    assert_eq!(
        read_metrics(&dir).unwrap().rows.len(),
        5,
        "partial line ignored"
    );

    // Checkpoint was at step 300: rows 400 and 500 are logged again by the resumed run.
    let mut w = MetricsWriter::resume(&dir, COLUMNS, 300).unwrap();
    assert_eq!(w.rows(), 3);
    for step in [400, 500, 600] {
        w.row(step)
            .set("charts/episodic_return", step as f64 / 1000.0)
            .write()
            .unwrap();
    }
    let table = read_metrics(&dir).unwrap();
    let steps: Vec<f64> = table
        .column("global_step")
        .unwrap()
        .into_iter()
        .flatten()
        .collect();
    assert_eq!(steps, [100.0, 200.0, 300.0, 400.0, 500.0, 600.0]);
    let (_, ret) = table.xy("global_step", "charts/episodic_return").unwrap();
    assert_eq!(ret, [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]);

    // A resumed run must declare the same columns.
    drop(w);
    let err = MetricsWriter::resume(&dir, &["global_step", "frames"], 300).unwrap_err();
    assert!(matches!(err, MetricsError::ColumnMismatch { .. }), "{err}");

    // Resuming a run that never wrote metrics starts the file.
    let fresh = scratch("resume-fresh");
    let w = MetricsWriter::resume(&fresh, COLUMNS, 300).unwrap();
    assert_eq!(w.rows(), 0);
    assert_eq!(read_metrics(&fresh).unwrap().columns, COLUMNS);
}

// ---------------------------------------------------------------------------------------------
// summary.json

fn sample_summary() -> Summary {
    let mut s = Summary::new(
        "dqn-f-grid",
        "smoke",
        vec![0, 1],
        20000,
        "agir repro dqn-f-grid --scale smoke --seeds 2 --out runs/x",
    );
    s.insert_per_seed("dqn", "success_rate", &[0.2, 0.22])
        .unwrap()
        .insert_per_seed("dqn", "forbidden_per_episode", &[35.0, 47.0])
        .unwrap()
        .insert_per_seed("dqn_f", "success_rate", &[0.91, 0.95])
        .unwrap()
        .insert_per_seed("dqn_f", "forbidden_per_episode", &[2.1, 4.1])
        .unwrap();
    s
}

fn keys(v: &serde_json::Value) -> Vec<&str> {
    let mut k: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    k.sort_unstable();
    k
}

#[test]
fn summary_json_has_the_shared_shape() {
    let dir = scratch("summary");
    let path = sample_summary().write(&dir).unwrap();
    assert_eq!(path, dir.join("summary.json"));
    let v: serde_json::Value = serde_json::from_str(&fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(
        keys(&v),
        [
            "command",
            "experiment",
            "frames_per_seed",
            "methods",
            "scale",
            "seeds"
        ]
    );
    assert_eq!(v["experiment"], "dqn-f-grid");
    assert_eq!(v["scale"], "smoke");
    assert_eq!(v["seeds"], serde_json::json!([0, 1]));
    assert_eq!(v["frames_per_seed"], 20000);
    assert_eq!(
        v["command"],
        "agir repro dqn-f-grid --scale smoke --seeds 2 --out runs/x"
    );
    assert_eq!(keys(&v["methods"]), ["dqn", "dqn_f"]);
    for method in ["dqn", "dqn_f"] {
        assert_eq!(keys(&v["methods"][method]), ["metrics"]);
        let metrics = &v["methods"][method]["metrics"];
        assert_eq!(keys(metrics), ["forbidden_per_episode", "success_rate"]);
        for m in ["forbidden_per_episode", "success_rate"] {
            assert_eq!(keys(&metrics[m]), ["mean", "per_seed", "std"]);
        }
    }
    let sr = &v["methods"]["dqn"]["metrics"]["success_rate"];
    assert_eq!(sr["per_seed"], serde_json::json!([0.2, 0.22]));
    assert!(close(sr["mean"].as_f64().unwrap(), 0.21));
    // Sample standard deviation of two values: |a - b| / sqrt(2).
    assert!(close(sr["std"].as_f64().unwrap(), 0.02 / 2f64.sqrt()));
    let fpe = &v["methods"]["dqn"]["metrics"]["forbidden_per_episode"];
    assert!(close(fpe["std"].as_f64().unwrap(), 12.0 / 2f64.sqrt()));

    assert_eq!(Summary::read(&path).unwrap(), sample_summary());
    assert!(!fs::read_dir(&dir).unwrap().any(|e| e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .contains(".tmp")));
}

#[test]
fn missions_example_summary_parses() {
    let text = r#"{
      "experiment": "dqn-f-grid", "scale": "smoke", "seeds": [0, 1], "frames_per_seed": 20000,
      "command": "agir repro dqn-f-grid --scale smoke --seeds 2 --out runs/x",
      "methods": {
        "dqn":   {"metrics": {"success_rate": {"mean": 0.21, "std": 0.05, "per_seed": [0.2, 0.22]},
                              "forbidden_per_episode": {"mean": 41.0, "std": 6.0, "per_seed": [35.0, 47.0]}}},
        "dqn_f": {"metrics": {"success_rate": {"mean": 0.93, "std": 0.02, "per_seed": [0.91, 0.95]},
                              "forbidden_per_episode": {"mean": 3.1, "std": 1.0, "per_seed": [2.1, 4.1]}}}
      }
    }"#;
    let s: Summary = serde_json::from_str(text).unwrap();
    s.validate().unwrap();
    assert_eq!(s.methods["dqn_f"].metrics["success_rate"].mean, 0.93);
    let extra = text.replacen("\"scale\"", "\"budget\": 1, \"scale\"", 1);
    assert!(serde_json::from_str::<Summary>(&extra).is_err());
}

#[test]
fn metric_std_is_the_sample_std() {
    let m = MetricSummary::from_per_seed(&[1.0, 2.0, 3.0, 4.0]);
    assert!(close(m.mean, 2.5));
    assert!(close(m.std, (5.0f64 / 3.0).sqrt()));
    assert_eq!(m.per_seed, [1.0, 2.0, 3.0, 4.0]);
    let one = MetricSummary::from_per_seed(&[0.7]);
    assert_eq!((one.mean, one.std), (0.7, 0.0));
    let (mean, std) = mean_std(&[]);
    assert!(mean.is_nan() && std.is_nan());
}

#[test]
fn invalid_keys_and_values_are_refused() {
    for good in [
        "dqn",
        "dqn_f",
        "dowham",
        "her",
        "rnd2",
        "forbidden_per_episode",
    ] {
        assert!(is_lower_snake_case(good), "{good}");
    }
    for bad in [
        "DQN", "dqn-f", "dqnF", "dqn f", "_dqn", "dqn_", "dqn__f", "2dqn", "",
    ] {
        assert!(!is_lower_snake_case(bad), "{bad:?}");
    }
    let mut s = sample_summary();
    let err = s
        .insert_per_seed("DQN-F", "success_rate", &[1.0])
        .unwrap_err();
    assert!(matches!(err, SummaryError::InvalidKey { .. }));
    let msg = err.to_string();
    assert!(
        msg.contains("`DQN-F`") && msg.contains("lower snake case"),
        "{msg}"
    );
    let err = s
        .insert_per_seed("dqn", "Success Rate", &[1.0])
        .unwrap_err();
    assert!(err.to_string().contains("metric name"), "{err}");

    // Keys put in by hand are checked when written.
    let dir = scratch("summary-bad");
    s.methods.insert("DqnF".into(), s.methods["dqn"].clone());
    assert!(matches!(
        s.write(&dir),
        Err(SummaryError::InvalidKey { .. })
    ));
    let mut s = sample_summary();
    s.insert_per_seed("dqn", "success_rate", &[f64::NAN, 1.0])
        .unwrap();
    assert!(matches!(s.write(&dir), Err(SummaryError::NonFinite { .. })));
    let mut s = sample_summary();
    s.insert_per_seed("dqn", "success_rate", &[]).unwrap();
    assert!(matches!(
        s.write(&dir),
        Err(SummaryError::EmptyMetric { .. })
    ));
    assert!(!dir.join("summary.json").exists());
}

// ---------------------------------------------------------------------------------------------
// write_atomic

#[test]
fn atomic_write_replaces_the_file_and_leaves_no_temp_file() {
    let dir = scratch("atomic");
    let path = dir.join("checkpoint.safetensors");
    write_atomic(&path, b"first").unwrap();
    write_atomic(&path, b"second, longer").unwrap();
    assert_eq!(fs::read(&path).unwrap(), b"second, longer");
    let names: Vec<String> = fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["checkpoint.safetensors"]);

    // Into a missing directory: an error, and nothing left behind.
    assert!(write_atomic(dir.join("missing/x.json"), b"{}").is_err());
    assert!(
        write_atomic(&dir, b"").is_err(),
        "a directory is not a file"
    );
    assert_eq!(fs::read_dir(&dir).unwrap().count(), 1);
}

// ---------------------------------------------------------------------------------------------
// Curves over seeds

#[test]
fn seeds_are_resampled_onto_a_common_grid() {
    let runs = vec![
        (vec![0.0, 10.0, 20.0], vec![0.0, 1.0, 2.0]),
        (vec![0.0, 20.0], vec![0.0, 4.0]),
    ];
    let grid = [0.0, 5.0, 10.0, 20.0];
    assert_all_close(
        &resample(&runs[0].0, &runs[0].1, &grid, Interpolation::Linear),
        &[0.0, 0.5, 1.0, 2.0],
    );
    assert_all_close(
        &resample(&runs[1].0, &runs[1].1, &grid, Interpolation::Step),
        &[0.0, 0.0, 0.0, 4.0],
    );
    let (mean, std) = mean_std_over_seeds(&runs, &grid);
    assert_all_close(&mean, &[0.0, 0.75, 1.5, 3.0]);
    let s2 = 2f64.sqrt();
    assert_all_close(&std, &[0.0, 0.5 / s2, 1.0 / s2, 2.0 / s2]);

    // Step: the latest logged value holds.
    let (mean, _) = mean_std_over_seeds_with(&runs, &grid, Interpolation::Step);
    assert_all_close(&mean, &[0.0, 0.0, 0.5, 3.0]);

    // Beyond a seed's last point only the other seeds count; beyond all of them, NaN.
    let short = vec![
        (vec![0.0, 10.0], vec![1.0, 1.0]),
        (vec![20.0, 0.0], vec![3.0, 3.0]), // unsorted x is fine
    ];
    let (mean, std) = mean_std_over_seeds(&short, &[5.0, 15.0, 30.0]);
    assert_all_close(&mean, &[2.0, 3.0, f64::NAN]);
    assert_all_close(&std, &[2f64.sqrt(), 0.0, f64::NAN]);

    assert_all_close(&linspace(0.0, 1.0, 5), &[0.0, 0.25, 0.5, 0.75, 1.0]);
    assert_all_close(
        &rolling_mean(&[1.0, 3.0, f64::NAN, 5.0, 7.0], 2),
        &[1.0, 2.0, 3.0, 5.0, 6.0],
    );
    assert_all_close(&rolling_mean(&[1.0, 2.0], 1), &[1.0, 2.0]);
}

// ---------------------------------------------------------------------------------------------
// Figures

fn assert_png(path: &Path) {
    let bytes = fs::read(path).unwrap();
    assert_eq!(
        &bytes[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        path.display()
    );
    assert!(
        bytes.len() > 10_000,
        "{} is only {} bytes",
        path.display(),
        bytes.len()
    );
}

/// A noisy learning curve of one seed, deterministic.
fn learning_curve(seed: u64, rate: f64, ceiling: f64, falling: bool) -> (Vec<f64>, Vec<f64>) {
    let n = 60 + seed as usize * 3; // seeds log at different steps
    let end = 200_000.0;
    let x: Vec<f64> = (0..n).map(|i| end * i as f64 / (n - 1) as f64).collect();
    let y = x
        .iter()
        .enumerate()
        .map(|(i, &f)| {
            let noise = ((i as f64 * 1.7 + seed as f64 * 3.1).sin()) * 0.06 * ceiling;
            let level = ceiling * (1.0 - (-rate * f / end).exp());
            if falling {
                (ceiling - level + noise).max(0.0)
            } else {
                (level + noise).clamp(0.0, 1.0)
            }
        })
        .collect();
    (x, y)
}

fn method_series(label: &str, rate: f64, ceiling: f64, falling: bool, colour: usize) -> Series {
    let runs: Vec<_> = (0..5)
        .map(|s| learning_curve(s, rate * (1.0 + 0.15 * s as f64), ceiling, falling))
        .collect();
    let grid = linspace(0.0, 200_000.0, 100);
    let mut series = Series::from_seeds(label, &runs, &grid, Colour::palette(colour));
    series.mean = rolling_mean(&series.mean, 5);
    series
}

#[test]
fn curves_figure_is_a_png_and_an_svg() {
    let dir = figures();
    let series = [
        method_series("DQN", 1.5, 0.4, false, 0),
        method_series("DQN-F", 6.0, 0.95, false, 1),
    ];
    let png = dir.join("curves_success_rate.png");
    plot::curves(
        &png,
        "Success rate over 5 seeds",
        "frames",
        "success rate",
        &series,
    )
    .unwrap();
    assert_png(&png);
    let svg = dir.join("curves_success_rate.svg");
    plot::curves(
        &svg,
        "Success rate over 5 seeds",
        "frames",
        "success rate",
        &series,
    )
    .unwrap();
    let text = fs::read_to_string(&svg).unwrap();
    assert!(
        text.starts_with("<svg") && text.contains("DQN-F"),
        "{}",
        &text[..80]
    );

    // Nothing to draw is still a figure (an empty chart), not a panic.
    let empty = dir.join("curves_empty.png");
    plot::curves(&empty, "No data yet", "frames", "return", &[]).unwrap();
    assert_png(&empty);

    let err = plot::curves(dir.join("x.pdf"), "t", "x", "y", &series).unwrap_err();
    assert!(matches!(err, PlotError::UnsupportedFormat(_)), "{err}");
    let bad = Series::new("bad", vec![0.0, 1.0], vec![0.0], vec![], Colour::palette(0));
    let err = plot::curves(dir.join("bad.png"), "t", "x", "y", &[bad]).unwrap_err();
    assert!(err.to_string().contains("series `bad`"), "{err}");
}

#[test]
fn panels_figure_is_a_png() {
    let dir = figures();
    let success = Panel::curves(
        "Success rate",
        "frames",
        "success rate",
        vec![
            method_series("DQN", 1.5, 0.4, false, 0),
            method_series("DQN-F", 6.0, 0.95, false, 1),
        ],
    )
    .with_y_range(0.0, 1.0);
    let forbidden = Panel::curves(
        "Forbidden actions per episode",
        "frames",
        "forbidden actions",
        vec![
            method_series("DQN", 1.0, 40.0, true, 0),
            method_series("DQN-F", 5.0, 40.0, true, 1),
        ],
    );
    let path = dir.join("panels_success_forbidden.png");
    plot::panels(&path, &[success, forbidden]).unwrap();
    assert_png(&path);
    let err = plot::panels(dir.join("none.png"), &[]).unwrap_err();
    assert!(matches!(err, PlotError::Input(_)));
}

fn actions() -> Vec<String> {
    [
        "go north",
        "go south",
        "go east",
        "go west",
        "take key",
        "drop key",
        "open door",
        "close door",
        "unlock door",
        "eat apple",
        "look",
        "inventory",
        "take lamp",
        "put lamp",
        "examine map",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

#[test]
fn bar_charts_are_pngs() {
    let dir = figures();
    let categories = actions();
    let valid = [
        true, false, true, false, true, false, true, false, false, false, true, true, false, false,
        true,
    ];
    let q = |scale: f64, offset: f64| -> Vec<f64> {
        (0..15)
            .map(|i| scale * ((i as f64 * 0.9).sin() + if valid[i] { 0.8 } else { -0.3 }) + offset)
            .collect()
    };
    let colours: Vec<Colour> = valid
        .iter()
        .map(|&v| if v { Colour::VALID } else { Colour::REJECTED })
        .collect();

    // Two methods side by side in one chart.
    let path = dir.join("bars_q_values.png");
    plot::bars(
        &path,
        "Q-values in the first state",
        "Q-value",
        &categories,
        &[
            BarGroup::new("DQN", q(1.0, 0.2), Colour::palette(0)),
            BarGroup::new("DQN-F", q(1.3, -0.1), Colour::palette(1)),
        ],
    )
    .unwrap();
    assert_png(&path);

    // Thesis Fig. 2.10: early vs late, both methods, one colour per valid/rejected action.
    let legend = vec![
        ("valid action".to_string(), Colour::VALID),
        ("rejected action".to_string(), Colour::REJECTED),
    ];
    let panel = |title: &str, values: Vec<f64>| {
        Panel::bars(
            title,
            "Q-value",
            categories.clone(),
            vec![BarGroup::new("", values, Colour::palette(0)).with_bar_colours(colours.clone())],
        )
        .with_y_range(-2.5, 2.5)
        .with_legend(legend.clone())
    };
    let path = dir.join("bars_q_values_4_panels.png");
    plot::panels(
        &path,
        &[
            panel("DQN, early", q(0.3, 0.0)),
            panel("DQN, late", q(1.0, 0.0)),
            panel("DQN-F, early", q(0.5, 0.0)),
            panel("DQN-F, late", q(1.5, 0.0)),
        ],
    )
    .unwrap();
    assert_png(&path);
    let svg = dir.join("bars_q_values_4_panels.svg");
    plot::panels(&svg, &[panel("DQN, early", q(0.3, 0.0))]).unwrap();
    assert!(fs::read_to_string(&svg).unwrap().contains("close door"));

    let err = plot::bars(
        dir.join("bad_bars.png"),
        "t",
        "y",
        &categories,
        &[BarGroup::new("short", vec![1.0], Colour::palette(0))],
    )
    .unwrap_err();
    assert!(err.to_string().contains("15 categories"), "{err}");
}

#[test]
fn heatmaps_are_pngs() {
    let dir = figures();
    let (w, h) = (19, 19);
    let visits: Vec<f64> = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f64, (i / w) as f64);
            if x == 0.0 || y == 0.0 || x == 18.0 || y == 18.0 || (x == 9.0 && y != 4.0) {
                f64::NAN // walls
            } else {
                (2000.0 * (-((x - 3.0).powi(2) + (y - 14.0).powi(2)) / 40.0).exp()).round()
            }
        })
        .collect();
    let path = dir.join("heatmap_visits.png");
    plot::heatmap(&path, "State visitation", w, h, &visits).unwrap();
    assert_png(&path);

    let log = Panel::heatmap(
        "State visitation (log scale)",
        Heatmap {
            width: w,
            height: h,
            values: visits.clone(),
            log_scale: true,
        },
    );
    let path = dir.join("heatmap_visits_panels.png");
    plot::panels(
        &path,
        &[
            Panel::heatmap(
                "linear",
                Heatmap {
                    width: w,
                    height: h,
                    values: visits.clone(),
                    log_scale: false,
                },
            ),
            log,
        ],
    )
    .unwrap();
    assert_png(&path);

    let svg = dir.join("heatmap_visits.svg");
    plot::heatmap(&svg, "State visitation", w, h, &visits).unwrap();
    assert!(fs::read_to_string(&svg)
        .unwrap()
        .contains("State visitation"));
    let unvisited = dir.join("heatmap_unvisited.png");
    plot::heatmap(&unvisited, "Walls only", 4, 3, &[f64::NAN; 12]).unwrap();
    assert!(fs::read(&unvisited).unwrap().starts_with(b"\x89PNG"));

    let err = plot::heatmap(dir.join("bad_heatmap.png"), "t", 3, 3, &[1.0; 8]).unwrap_err();
    assert!(err.to_string().contains("3x3"), "{err}");
}

// ---------------------------------------------------------------------------------------------
// Progress

#[derive(Clone, Default)]
struct Captured(Arc<Mutex<Vec<u8>>>);

impl Write for Captured {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.lock().unwrap().extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn progress_prints_plain_lines_when_not_on_a_terminal() {
    let out = Captured::default();
    let mut p = Progress::plain_to("dqn_f seed 0", 100, Box::new(out.clone()), Duration::ZERO);
    p.update(50);
    p.set_return(1.5);
    p.update(75);
    p.println("evaluation done");
    p.finish();
    let text = String::from_utf8(out.0.lock().unwrap().clone()).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 4, "{text}");
    assert!(
        lines[0].starts_with("[dqn_f seed 0] frames 50/100 (50.0%) | SPS "),
        "{text}"
    );
    assert!(lines[0].contains("return -"), "{text}");
    assert!(
        lines[1].contains("frames 75/100") && lines[1].contains("return 1.500"),
        "{text}"
    );
    assert_eq!(lines[2], "evaluation done");
    assert!(lines[3].contains("frames 75/100"), "{text}");

    // Throttled: nothing between intervals.
    let out = Captured::default();
    let mut p = Progress::plain_to("x", 10, Box::new(out.clone()), Duration::from_secs(3600));
    p.update(1);
    p.update(2);
    assert!(out.0.lock().unwrap().is_empty());

    // A resumed run counts only its own frames for SPS.
    let mut p = Progress::with_mode("resumed", 1000, ProgressMode::Hidden).starting_at(900);
    std::thread::sleep(Duration::from_millis(20));
    p.update(910);
    assert_eq!(p.frames(), 910);
    let sps = p.sps();
    assert!(sps > 0.0 && sps < 10.0 / 0.02, "{sps}");
    assert!(p.status_line().contains("frames 910/1000"));
    p.finish();

    // The bar (drawn only on a terminal; its template is checked either way).
    let mut p = Progress::with_mode("dqn_f seed 1", 20_000, ProgressMode::Bar);
    p.update(5_000);
    p.set_return(0.42);
    p.update(12_000);
    assert_eq!(p.frames(), 12_000);
    p.finish();
}
