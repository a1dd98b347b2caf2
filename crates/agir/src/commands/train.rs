//! `agir train` and `agir eval`: one DQN / DQN-F run into a run directory, and the greedy
//! evaluation of its checkpoint.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use agir_learn::dqn::{
    make_env, play_episode, train_layout_on, train_with, DqnAgent, DqnConfig, RunOptions,
    TrainOutcome,
};
use agir_learn::progress::ProgressMode;
use agir_learn::summary::write_atomic;
use anyhow::{bail, Context, Result};

/// The presets shipped in `experiments/`, embedded so that `agir repro` runs anywhere.
pub const PRESETS: [(&str, &str); 4] = [
    (
        "dqn-grid",
        include_str!("../../../../experiments/dqn-grid.toml"),
    ),
    (
        "dqn-f-grid",
        include_str!("../../../../experiments/dqn-f-grid.toml"),
    ),
    (
        "dqn-text",
        include_str!("../../../../experiments/dqn-text.toml"),
    ),
    (
        "dqn-f-text",
        include_str!("../../../../experiments/dqn-f-text.toml"),
    ),
];

/// Applies `key=value` overrides (dotted keys for tables, values in TOML syntax, bare words as
/// strings) to a TOML document and parses the config.
pub fn resolve(text: &str, sets: &[String]) -> Result<DqnConfig> {
    let text = apply_sets(text, sets)?;
    DqnConfig::from_toml(&text).map_err(|e| anyhow::anyhow!("invalid config: {e}"))
}

/// Applies `key=value` overrides to a TOML document and returns the document.
pub fn apply_sets(text: &str, sets: &[String]) -> Result<String> {
    let mut doc: toml::Table = toml::from_str(text).context("the config is not valid TOML")?;
    for s in sets {
        let Some((key, value)) = s.split_once('=') else {
            bail!("--set takes key=value, got `{s}`");
        };
        let value: toml::Value = toml::from_str::<toml::Table>(&format!("v = {value}"))
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| toml::Value::String(value.to_string()));
        let mut table = &mut doc;
        let parts: Vec<&str> = key.trim().split('.').collect();
        for p in &parts[..parts.len() - 1] {
            table = table
                .entry(p.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                .as_table_mut()
                .with_context(|| format!("--set {key}: `{p}` is not a table"))?;
        }
        table.insert(parts[parts.len() - 1].to_string(), value);
    }
    Ok(toml::to_string(&doc)?)
}

/// Reads a preset file, or a shipped preset by name (`dqn-grid`, `dqn-f-grid`).
pub fn read_preset(path: &Path) -> Result<String> {
    if let Ok(text) = std::fs::read_to_string(path) {
        return Ok(text);
    }
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("");
    PRESETS
        .iter()
        .find(|(name, _)| *name == stem && !path.exists())
        .map(|(_, text)| text.to_string())
        .with_context(|| {
            format!(
                "cannot read {}: give a TOML file or a shipped preset ({})",
                path.display(),
                PRESETS.map(|p| p.0).join(", ")
            )
        })
}

/// Trains one run into `dir`: resolved config, metrics, checkpoint and result.
pub fn run_into(cfg: &DqnConfig, dir: &Path, progress: ProgressMode) -> Result<TrainOutcome> {
    run_or_resume(cfg, dir, progress, false)
}

/// [`run_into`], or with `resume` the continuation of the run in `dir` from its checkpoint.
pub fn run_or_resume(
    cfg: &DqnConfig,
    dir: &Path,
    progress: ProgressMode,
    resume: bool,
) -> Result<TrainOutcome> {
    if resume {
        let saved = std::fs::read_to_string(dir.join("config.toml")).with_context(|| {
            format!("--resume: {} holds no run (no config.toml)", dir.display())
        })?;
        let saved =
            DqnConfig::from_toml(&saved).map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?;
        if &saved != cfg {
            bail!(
                "--resume: the config differs from the one {} was started with; resume with the same preset, --seed and --set values",
                dir.display()
            );
        }
        if !dir.join("checkpoint").exists() {
            eprintln!(
                "no checkpoint in {} yet: starting from the beginning",
                dir.display()
            );
            let _ = std::fs::remove_file(dir.join("metrics.csv"));
        }
    } else {
        if dir.join("metrics.csv").exists() {
            bail!(
                "{} already holds a run: give another --out, --resume it, or remove it",
                dir.display()
            );
        }
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        write_atomic(dir.join("config.toml"), cfg.to_toml().as_bytes())?;
    }
    let opts = RunOptions {
        run_dir: Some(dir),
        progress,
        resume,
        stop_at: None,
    };
    let out = if cfg.env.name == "text" {
        // The game is saved beside the run: a generated one can be evaluated without
        // regenerating it, and a resumed run checks that it plays the same game.
        let game = super::text_game::build(cfg)?;
        let saved = dir.join("game.json");
        match std::fs::read_to_string(&saved) {
            Ok(prev) if prev != game.json => bail!(
                "--resume: {} was trained on another game than the config names now",
                dir.display()
            ),
            Ok(_) => {}
            Err(_) => write_atomic(&saved, game.json.as_bytes())?,
        }
        let (mut env, layout) = (game.env, game.layout);
        let mut probe = env.clone();
        train_layout_on(cfg, &mut env, &mut probe, layout, opts)
            .map(|(o, _)| o)
            .map_err(|e| anyhow::anyhow!(e))?
    } else {
        train_with(cfg, opts).map_err(|e| anyhow::anyhow!(e))?
    };
    let result = serde_json::json!({
        "frames": out.frames,
        "grad_steps": out.grad_steps,
        "sps": out.sps,
        "eval_episodes": out.eval.len(),
        "success_rate": out.eval_success_rate(),
        "forbidden_per_episode": out.eval_forbidden_per_episode(),
    });
    write_atomic(
        dir.join("result.json"),
        serde_json::to_string_pretty(&result)?.as_bytes(),
    )?;
    Ok(out)
}

/// `agir train PRESET [--seed N] [--set key=value]... [--out DIR]`.
pub fn train_cmd(
    preset: &Path,
    seed: Option<u64>,
    sets: &[String],
    out: Option<PathBuf>,
    resume: bool,
) -> Result<ExitCode> {
    let mut cfg = resolve(&read_preset(preset)?, sets)?;
    if let Some(s) = seed {
        cfg.seed = s;
    }
    let stem = preset.file_stem().and_then(|s| s.to_str()).unwrap_or("run");
    let dir = out.unwrap_or_else(|| PathBuf::from(format!("runs/{stem}-seed{}", cfg.seed)));
    let o = run_or_resume(&cfg, &dir, ProgressMode::Auto, resume)?;
    println!("run {}", dir.display());
    println!("frames {} ({:.0} frames/s)", o.frames, o.sps);
    println!("success_rate {:.3}", o.eval_success_rate());
    println!(
        "forbidden_per_episode {:.2}",
        o.eval_forbidden_per_episode()
    );
    Ok(ExitCode::SUCCESS)
}

/// `agir eval RUN [--episodes N]`: greedy episodes with the run's checkpoint.
pub fn eval_cmd(run: &Path, episodes: u64) -> Result<ExitCode> {
    let text = std::fs::read_to_string(run.join("config.toml"))
        .with_context(|| format!("{} is not a run directory (no config.toml)", run.display()))?;
    let cfg = DqnConfig::from_toml(&text).map_err(|e| anyhow::anyhow!("{}: {e}", run.display()))?;
    if cfg.env.name == "text" {
        let game = super::text_game::of_run(&cfg, run)?;
        let (mut env, layout) = (game.env, game.layout);
        let actions = agir_core::Env::action_space(&env)
            .cardinality()
            .unwrap_or(0) as usize;
        let mut agent = DqnAgent::with_layout(&cfg, actions, layout)
            .map_err(|e| anyhow::anyhow!(e.to_string()))?;
        agent.load(run).map_err(|e| anyhow::anyhow!(e))?;
        return report_eval(&cfg, &mut agent, &mut env, episodes);
    }
    let mut env = make_env(&cfg).map_err(|e| anyhow::anyhow!(e))?;
    let space = agir_core::Env::observation_space(&env);
    let view = space.shape[1];
    let mut agent = DqnAgent::new(&cfg, 3 * cfg.env.zones, cfg.env.frames, view)
        .map_err(|e| anyhow::anyhow!(e.to_string()))?;
    agent.load(run).map_err(|e| anyhow::anyhow!(e))?;
    report_eval(&cfg, &mut agent, &mut env, episodes)
}

fn report_eval<E: agir_core::Env<Obs = u8, Action = u32>>(
    cfg: &DqnConfig,
    agent: &mut DqnAgent,
    env: &mut E,
    episodes: u64,
) -> Result<ExitCode> {
    let mut obs = vec![0u8; env.observation_space().len()];
    let (mut success, mut forbidden) = (0u64, 0u64);
    for e in 0..episodes {
        let seed = agir_core::seed::episode_seed(cfg.seed ^ 0xE7A1, 1, e);
        let st = play_episode(agent, env, seed, 0.0, &mut obs)?;
        success += u64::from(st.success);
        forbidden += st.forbidden;
    }
    let n = episodes.max(1) as f64;
    println!("episodes {episodes}");
    println!("success_rate {:.3}", success as f64 / n);
    println!("forbidden_per_episode {:.2}", forbidden as f64 / n);
    Ok(ExitCode::SUCCESS)
}
