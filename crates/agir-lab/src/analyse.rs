//! The analyses of `agir analyse`, on IMPALA run directories.
//!
//! - [`exploration`]: what the runs explored (thesis 3.6.2): state-visitation heatmaps over the
//!   full grid (Fig. 3.8, 3.11), per-action uses `U(a)` and effective uses `I(a)` (Fig. 3.9,
//!   3.11) and the share of episodes that solved the task, which in a rewardless run is the
//!   share that would have collected the extrinsic reward (Table 3.1);
//! - [`forced_path`]: the bonus each run's trained intrinsic reward pays along one scripted
//!   trajectory (Fig. 3.10).
//!
//! Each writes its figures and a JSON record into a directory of its own and returns the lines
//! the command line prints.

use std::path::{Path, PathBuf};

use agir_learn::atomic::write_atomic;
use agir_learn::impala::Exploration;
use agir_learn::nn::GridView;
use serde::Serialize;

use crate::error::LabError;
use crate::plot::{self, BarGroup, Colour, Heatmap, Panel};

/// Returns `Err(LabError::RunDir(...))` (printed as it is) from a format string.
macro_rules! refuse {
    ($($arg:tt)*) => {
        return Err(LabError::RunDir(format!($($arg)*)))
    };
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> LabError + '_ {
    move |cause| LabError::Io {
        path: path.to_path_buf(),
        cause,
    }
}

fn json_error(e: serde_json::Error) -> LabError {
    LabError::Run(format!("cannot encode the analysis as JSON: {e}"))
}

/// MiniGrid's action names, in index order.
const ACTIONS: [&str; 7] = [
    "left", "right", "forward", "pickup", "drop", "toggle", "done",
];

/// The thesis' colours for `U(a)` (blue) and `I(a)` (green).
const USES: Colour = Colour::rgb(31, 119, 180);
const EFFECTIVE: Colour = Colour::rgb(44, 160, 44);

/// One run's line of the analysis.
#[derive(Serialize)]
struct RunLine {
    run: String,
    env: String,
    method: String,
    seed: u64,
    rewardless: bool,
    frames: u64,
    episodes: u64,
    success_episodes: u64,
    task_solved_episodes: u64,
    task_solved_share: f64,
    action_uses: Vec<u64>,
    action_effective_uses: Vec<u64>,
}

/// A run's label: its method and seed.
fn label(e: &Exploration) -> String {
    format!(
        "{} seed {}",
        crate::experiments::dowham::label(&e.method),
        e.seed
    )
}

/// Expands run arguments: a run directory (holding `exploration.json`) stands for itself; any
/// other directory for the run directories below it (an `agir repro dowham` output).
/// The files that make a directory a run or an experiment: an analysis written there would
/// replace a run's own `exploration.json`, or mix figures with an experiment's.
const RUN_FILES: [&str; 4] = [
    "config.toml",
    "metrics.csv",
    "summary.json",
    crate::run_dir::LOCK_FILE,
];

/// Refuses an `--out` that is a run or experiment directory.
fn refuse_run_dir(out: &Path) -> Result<(), LabError> {
    if let Some(f) = RUN_FILES.iter().find(|f| out.join(f).exists()) {
        refuse!(
            "--out {} holds a run or an experiment ({f}): the analysis would write over its \
             files; give a directory of its own, e.g. --out {}",
            out.display(),
            out.join("analysis").display()
        );
    }
    Ok(())
}

fn expand(runs: &[PathBuf]) -> Result<Vec<PathBuf>, LabError> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>, depth: usize) {
        if dir.join("exploration.json").is_file() {
            out.push(dir.to_path_buf());
            return;
        }
        if depth == 0 {
            return;
        }
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        let mut dirs: Vec<PathBuf> = entries
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.is_dir())
            .collect();
        dirs.sort();
        for d in dirs {
            walk(&d, out, depth - 1);
        }
    }
    let mut out = Vec::new();
    for r in runs {
        if !r.is_dir() {
            refuse!(
                "{} is not a directory: give IMPALA run directories",
                r.display()
            );
        }
        let before = out.len();
        walk(r, &mut out, 3);
        if out.len() == before {
            refuse!(
                "{} holds no IMPALA run (no exploration.json in it or below): give the \
                 directories `agir repro dowham` wrote",
                r.display()
            );
        }
    }
    Ok(out)
}

/// Writes the heatmaps, the action charts and the table of `runs` (run directories, or
/// directories holding them) into `out`; returns the table and the files written, as lines.
pub fn exploration(runs: &[PathBuf], out: &Path) -> Result<Vec<String>, LabError> {
    if runs.is_empty() {
        refuse!("give at least one run directory: agir analyse exploration RUN... --out DIR");
    }
    refuse_run_dir(out)?;
    let dirs = expand(runs)?;
    let records = dirs
        .iter()
        .map(|d| Exploration::read(d).map_err(LabError::from))
        .collect::<Result<Vec<_>, _>>()?;
    std::fs::create_dir_all(out).map_err(io(out))?;
    let mut maps = Vec::new();
    let mut bars = Vec::new();
    let mut lines = Vec::new();
    for (dir, e) in dirs.iter().zip(&records) {
        let title = format!(
            "{}{}",
            label(e),
            if e.rewardless { ", rewardless" } else { "" }
        );
        if let Some((w, h)) = e.grid {
            let (w, h) = (w as usize, h as usize);
            let mut values = vec![0.0; w * h];
            for &((x, y), n) in &e.visits {
                if (x as usize) < w && (y as usize) < h {
                    values[y as usize * w + x as usize] += n as f64;
                }
            }
            maps.push(Panel::heatmap(
                format!("{title}: visits (log)"),
                Heatmap {
                    width: w,
                    height: h,
                    values,
                    log_scale: true,
                },
            ));
        }
        let n = e.action_uses.len();
        let categories: Vec<String> = (0..n)
            .map(|a| match (n, ACTIONS.get(a)) {
                (7, Some(name)) => name.to_string(),
                _ => a.to_string(),
            })
            .collect();
        let as_f64 = |v: &[u64]| v.iter().map(|&c| c as f64).collect::<Vec<_>>();
        bars.push(
            Panel::bars(
                format!("{title}: actions"),
                "uses",
                categories,
                vec![
                    BarGroup::new("U(a) used", as_f64(&e.action_uses), USES),
                    BarGroup::new(
                        "I(a) effective",
                        as_f64(&e.action_effective_uses),
                        EFFECTIVE,
                    ),
                ],
            )
            .with_x_label("action"),
        );
        lines.push(RunLine {
            run: dir.display().to_string(),
            env: e.env.clone(),
            method: e.method.clone(),
            seed: e.seed,
            rewardless: e.rewardless,
            frames: e.frames,
            episodes: e.episodes,
            success_episodes: e.success_episodes,
            task_solved_episodes: e.task_solved_episodes,
            task_solved_share: e.task_solved_share(),
            action_uses: e.action_uses.clone(),
            action_effective_uses: e.action_effective_uses.clone(),
        });
    }
    let mut written = Vec::new();
    if !maps.is_empty() {
        let p = out.join("heatmaps.png");
        plot::panels(&p, &maps)?;
        written.push(p);
    }
    let p = out.join("actions.png");
    plot::panels(&p, &bars)?;
    written.push(p);
    let p = out.join("exploration.json");
    let json = serde_json::to_string_pretty(&lines).map_err(json_error)? + "\n";
    write_atomic(&p, json.as_bytes()).map_err(io(&p))?;
    written.push(p);
    let mut report = vec![format!(
        "{:<22} {:<34} {:>10} {:>9} {:>12} {:>8}",
        "run", "env", "frames", "episodes", "task solved", "share"
    )];
    for (l, e) in lines.iter().zip(&records) {
        report.push(format!(
            "{:<22} {:<34} {:>10} {:>9} {:>12} {:>7.2}%",
            label(e),
            format!("{}{}", l.env, if l.rewardless { " (rl)" } else { "" }),
            l.frames,
            l.episodes,
            l.task_solved_episodes,
            100.0 * l.task_solved_share
        ));
    }
    for p in written {
        report.push(format!("wrote {}", p.display()));
    }
    Ok(report)
}

/// `agir analyse forced-path RUN...`: the bonus each run's trained intrinsic reward pays along
/// one scripted trajectory of level `seed` (thesis Fig. 3.10): raw (`beta r^i`) and relative to
/// its largest value on the path. Runs without a state-based bonus (none, AMIGo, whose bonus
/// depends on the teacher's goal) are skipped, with a line saying so.
pub fn forced_path(runs: &[PathBuf], out: &Path, seed: u64) -> Result<Vec<String>, LabError> {
    use agir_grid::script::scripted_path;
    use agir_learn::impala::ImpalaConfig;
    use agir_learn::intrinsic::forced::bonus_along;
    if runs.is_empty() {
        refuse!("give at least one run directory: agir analyse forced-path RUN... --out DIR");
    }
    let mut report = Vec::new();
    refuse_run_dir(out)?;
    let mut curves = Vec::new();
    let mut env_id: Option<String> = None;
    let mut script: Vec<(u32, bool)> = Vec::new();
    let (mut grid, mut actions_n) = (GridView::MINIGRID, 0);
    for dir in expand(runs)? {
        let config = dir.join("config.toml");
        let text = std::fs::read_to_string(&config).map_err(io(&config))?;
        let cfg: ImpalaConfig = crate::RunConfig::from_toml(&text)?.into_impala()?;
        let name = cfg.intrinsic.name();
        if matches!(name, "none" | "amigo") {
            report.push(format!(
                "skipping {} ({name}: no state-based bonus)",
                dir.display()
            ));
            continue;
        }
        match &env_id {
            Some(id) if *id != cfg.env => refuse!(
                "{} trained on {}, the others on {id}: give runs of one environment",
                dir.display(),
                cfg.env
            ),
            _ => env_id = Some(cfg.env.clone()),
        }
        let fresh = || -> Result<_, LabError> { Ok(crate::envs::grid_env(&cfg.env)?.rewardless()) };
        if script.is_empty() {
            let mut env = fresh()?;
            grid = GridView::of_space(&agir_core::Env::observation_space(&env), "the forced path")?;
            actions_n = match agir_core::Env::action_space(&env) {
                agir_core::ActionSpace::Discrete { n } => n as usize,
                s => refuse!("{} has a {s} action space, not a discrete one", cfg.env),
            };
            let mut obs = vec![0u8; agir_core::Env::observation_space(&env).len()];
            agir_core::Env::reset(&mut env, seed, &mut obs);
            script = scripted_path(&mut env, |e| e.world(), &mut obs)
                .into_iter()
                .map(|s| (s.action, s.effective))
                .collect();
            if script.is_empty() {
                refuse!("level {seed} of {} has nothing to pick up or open", cfg.env);
            }
        }
        let mut method = cfg
            .intrinsic
            .build(actions_n, grid, 0)
            .map_err(|e| LabError::Config(e.to_string()))?
            .ok_or_else(|| LabError::Config(format!("{}: no intrinsic reward", dir.display())))?;
        method
            .load_checkpoint(&dir.join("checkpoint"))
            .map_err(|e| LabError::RunDir(format!("{}: {e}", dir.display())))?;
        let actions: Vec<u32> = script.iter().map(|s| s.0).collect();
        let bonus = bonus_along(method.as_mut(), &mut fresh()?, grid, &actions, seed)
            .map_err(|e| LabError::Run(e.to_string()))?;
        let beta = f64::from(cfg.intrinsic.coef());
        curves.push((
            format!(
                "{} seed {}",
                crate::experiments::dowham::label(name),
                cfg.seed
            ),
            bonus
                .iter()
                .map(|&b| beta * f64::from(b))
                .collect::<Vec<_>>(),
        ));
    }
    if curves.is_empty() {
        refuse!("none of the runs has a state-based bonus (dowham, count, rnd, ride)");
    }
    std::fs::create_dir_all(out).map_err(io(out))?;
    let x: Vec<f64> = (0..script.len()).map(|i| i as f64).collect();
    let raw: Vec<plot::Series> = curves
        .iter()
        .enumerate()
        .map(|(i, (l, y))| plot::Series::line(l.clone(), x.clone(), y.clone(), Colour::palette(i)))
        .collect();
    let relative: Vec<plot::Series> = curves
        .iter()
        .enumerate()
        .map(|(i, (l, y))| {
            let max = y.iter().copied().fold(0.0f64, f64::max);
            let y = y
                .iter()
                .map(|v| if max > 0.0 { v / max } else { 0.0 })
                .collect();
            plot::Series::line(l.clone(), x.clone(), y, Colour::palette(i))
        })
        .collect();
    let names: Vec<&str> = script
        .iter()
        .map(|s| ACTIONS.get(s.0 as usize).copied().unwrap_or("?"))
        .collect();
    let env = env_id.unwrap_or_default();
    let fig = out.join("forced-path.png");
    plot::panels_grid(
        &fig,
        &[
            Panel::curves(
                format!("{env}, level {seed}: bonus along the forced path"),
                "step",
                "beta x intrinsic reward",
                raw,
            ),
            Panel::curves(
                "relative to each method's largest bonus on the path",
                "step",
                "bonus / max",
                relative,
            )
            .with_y_range(0.0, 1.0),
        ],
        1,
    )?;
    let json = serde_json::json!({
        "env": env, "level_seed": seed,
        "actions": names,
        "effective": script.iter().map(|s| s.1).collect::<Vec<_>>(),
        "bonus": curves.iter().map(|(l, y)| serde_json::json!({"run": l, "scaled_bonus": y}))
            .collect::<Vec<_>>(),
    });
    let p = out.join("forced-path.json");
    let text = serde_json::to_string_pretty(&json).map_err(json_error)? + "\n";
    write_atomic(&p, text.as_bytes()).map_err(io(&p))?;
    report.push(format!("path: {}", names.join(" ")));
    for (l, y) in &curves {
        let at: Vec<String> = y.iter().map(|v| format!("{v:.3}")).collect();
        report.push(format!("{l:<16} {}", at.join(" ")));
    }
    report.push(format!("wrote {} and {}", fig.display(), p.display()));
    Ok(report)
}
