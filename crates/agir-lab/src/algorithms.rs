//! The algorithm registry behind `agir train` and `agir eval`: one [`RunConfig`] variant per
//! algorithm, read from a preset (its `algorithm` key) or a run directory, checked once, then
//! trained into a run directory (with resume) or evaluated from its checkpoint.
//!
//! Adding an algorithm: its folder in `agir-learn` (config, network, learner, train loop), a
//! variant here with its `train` and `eval` arms, and a preset in `experiments/`.

use std::path::Path;

use agir_core::Env;
use agir_learn::dqn::{self, DqnAgent, DqnConfig};
use agir_learn::higher::HigherConfig;
use agir_learn::impala::{self, ImpalaConfig, Learner};
use agir_learn::nn::GridView;
use agir_learn::ppo::PpoConfig;
use agir_learn::progress::ProgressMode;
use agir_learn::Checkpoint;
use serde_json::json;

use crate::envs;
use crate::error::LabError;
use crate::run_dir::{self, Start};

/// The algorithms `agir train` knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Algorithm {
    /// DQN and DQN-F (thesis ch. 2), on ForbiddenRooms or a text game.
    Dqn,
    /// IMPALA (V-trace) with an optional intrinsic reward (thesis ch. 3).
    Impala,
    /// PPO with an optional intrinsic reward.
    Ppo,
    /// HIGhER's goal-conditioned DQN with a relabelling method (thesis ch. 4), on FetchAttr.
    Higher,
}

/// Every algorithm, in `agir presets` order.
pub const ALGORITHMS: [Algorithm; 4] = [
    Algorithm::Dqn,
    Algorithm::Impala,
    Algorithm::Ppo,
    Algorithm::Higher,
];

impl Algorithm {
    /// The name presets use (`algorithm = "dqn"`).
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::Dqn => "dqn",
            Algorithm::Impala => "impala",
            Algorithm::Ppo => "ppo",
            Algorithm::Higher => "higher",
        }
    }

    /// The algorithm called `name`.
    pub fn from_name(name: &str) -> Result<Algorithm, LabError> {
        ALGORITHMS
            .into_iter()
            .find(|a| a.name() == name)
            .ok_or_else(|| {
                LabError::Preset(format!(
                    "unknown algorithm `{name}`: use one of {}",
                    ALGORITHMS.map(|a| a.name()).join(", ")
                ))
            })
    }
}

/// A run's config, checked: one variant per algorithm.
// One config per run, built once: the size difference between variants costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum RunConfig {
    /// DQN / DQN-F.
    Dqn(DqnConfig),
    /// IMPALA.
    Impala(ImpalaConfig),
    /// PPO.
    Ppo(PpoConfig),
    /// HIGhER.
    Higher(HigherConfig),
}

impl RunConfig {
    /// Reads a config: the algorithm its `algorithm` key names, or (run directories written
    /// before the key existed) the one algorithm whose config the text is.
    /// An `extends` chain is resolved against the shipped presets, and `[scale.*]` tables are
    /// dropped (the preset as it is; see [`crate::presets`]).
    pub fn from_toml(text: &str) -> Result<RunConfig, LabError> {
        let mut table = crate::presets::resolve(text, None, 0)?;
        crate::presets::apply_scale(&mut table, None)?;
        let named = match table.remove("algorithm") {
            Some(toml::Value::String(name)) => Some(Algorithm::from_name(&name)?),
            Some(other) => {
                return Err(LabError::Preset(format!(
                    "algorithm must be a string (dqn, impala, ppo or higher), got {other}"
                )))
            }
            None => None,
        };
        let rest = toml::to_string(&table).map_err(|e| LabError::Preset(e.to_string()))?;
        let parse = |a: Algorithm| -> Result<RunConfig, agir_learn::config::ConfigError> {
            Ok(match a {
                Algorithm::Dqn => RunConfig::Dqn(DqnConfig::from_toml(&rest)?),
                Algorithm::Impala => RunConfig::Impala(ImpalaConfig::from_toml(&rest)?),
                Algorithm::Ppo => RunConfig::Ppo(PpoConfig::from_toml(&rest)?),
                Algorithm::Higher => RunConfig::Higher(HigherConfig::from_toml(&rest)?),
            })
        };
        if let Some(a) = named {
            return parse(a).map_err(|e| LabError::Config(format!("{} config: {e}", a.name())));
        }
        let parsed: Vec<RunConfig> = ALGORITHMS
            .into_iter()
            .filter_map(|a| parse(a).ok())
            .collect();
        match <[RunConfig; 1]>::try_from(parsed) {
            Ok([cfg]) => Ok(cfg),
            Err(_) => Err(LabError::Preset(
                "the config does not say which algorithm reads it: add `algorithm = \"dqn\"` \
                 (or \"impala\", \"ppo\") at its top"
                    .into(),
            )),
        }
    }

    /// The DQN config, or an error saying which algorithm the config is for.
    pub fn into_dqn(self) -> Result<DqnConfig, LabError> {
        match self {
            RunConfig::Dqn(c) => Ok(c),
            other => Err(other.wrong("dqn")),
        }
    }

    /// The IMPALA config, or an error saying which algorithm the config is for.
    pub fn into_impala(self) -> Result<ImpalaConfig, LabError> {
        match self {
            RunConfig::Impala(c) => Ok(c),
            other => Err(other.wrong("impala")),
        }
    }

    fn wrong(&self, wanted: &str) -> LabError {
        LabError::Config(format!(
            "this is a {} config, not a {wanted} one",
            self.algorithm().name()
        ))
    }

    /// The algorithm.
    pub fn algorithm(&self) -> Algorithm {
        match self {
            RunConfig::Dqn(_) => Algorithm::Dqn,
            RunConfig::Impala(_) => Algorithm::Impala,
            RunConfig::Ppo(_) => Algorithm::Ppo,
            RunConfig::Higher(_) => Algorithm::Higher,
        }
    }

    /// The run seed.
    pub fn seed(&self) -> u64 {
        match self {
            RunConfig::Dqn(c) => c.seed,
            RunConfig::Impala(c) => c.seed,
            RunConfig::Ppo(c) => c.seed,
            RunConfig::Higher(c) => c.seed,
        }
    }

    /// Sets the run seed.
    pub fn set_seed(&mut self, seed: u64) {
        match self {
            RunConfig::Dqn(c) => c.seed = seed,
            RunConfig::Impala(c) => c.seed = seed,
            RunConfig::Ppo(c) => c.seed = seed,
            RunConfig::Higher(c) => c.seed = seed,
        }
    }

    /// The config as its algorithm writes it into a run directory.
    pub fn to_toml(&self) -> String {
        match self {
            RunConfig::Dqn(c) => c.to_toml(),
            RunConfig::Impala(c) => c.to_toml(),
            RunConfig::Ppo(c) => c.to_toml(),
            RunConfig::Higher(c) => c.to_toml().unwrap_or_default(),
        }
    }

    /// Checks what the algorithm's own validation cannot: that the environment exists and
    /// builds with the config's parameters.
    pub fn check(&self) -> Result<(), LabError> {
        match self {
            RunConfig::Dqn(c) if c.env.name == "text" => {
                let p: agir_envs::TextGameParams = envs::dqn_spec(c).params("text")?;
                if !p.game.is_empty() && !Path::new(&p.game).exists() {
                    return Err(LabError::Config(format!(
                        "env.text.game: {} does not exist",
                        p.game
                    )));
                }
                Ok(())
            }
            RunConfig::Dqn(c) => envs::dqn_grid_env(c).map(drop),
            RunConfig::Impala(c) => envs::grid_env(&c.env).map(drop),
            RunConfig::Ppo(c) => envs::grid_env(&c.env).map(drop),
            RunConfig::Higher(c) => envs::fetch_attr_env(c, &c.train_split).map(drop),
        }
    }
}

/// What a finished run or an evaluation reports: `(name, value)` lines, in order, as `agir
/// train` and `agir eval` print them (and `result.json` holds them).
pub type Report = Vec<(&'static str, f64)>;

/// Trains `cfg` into `dir` (a new run, or with `resume` the continuation of the run there):
/// the resolved config, metrics, checkpoints and `result.json`.
pub fn train(
    cfg: &RunConfig,
    dir: &Path,
    progress: ProgressMode,
    resume: bool,
) -> Result<Report, LabError> {
    if let RunConfig::Dqn(c) = cfg {
        return train_dqn_run(c, dir, progress, resume).map(|o| dqn_report(&o));
    }
    cfg.check()?;
    let _lock = run_dir::DirLock::acquire(dir)?;
    let same = |saved: &str| RunConfig::from_toml(saved).map(|s| &s == cfg);
    let report = match cfg {
        RunConfig::Dqn(_) => unreachable!("DQN runs returned above"),
        RunConfig::Impala(c) => {
            let start = run_dir::prepare(dir, &c.to_toml(), resume, same, "loop.json")?;
            let opts = impala::RunOptions {
                run_dir: Some(dir),
                progress,
                resume: start == Start::Resume,
                stop_at: None,
            };
            let o = envs::train_impala(c, opts)?;
            let recent = &o.episodes[o.episodes.len().saturating_sub(100)..];
            vec![
                ("frames", o.frames as f64),
                ("sps", o.sps),
                ("episodes", o.episodes.len() as f64),
                ("episodic_return", o.recent_return(100)),
                ("success_rate", share(recent.iter().map(|e| e.success))),
                (
                    "task_solved_rate",
                    share(recent.iter().map(|e| e.task_solved)),
                ),
                ("policy_lag", o.mean_policy_lag),
            ]
        }
        RunConfig::Ppo(c) => {
            let start = run_dir::prepare(dir, &c.to_toml(), resume, same, "loop.json")?;
            let o = envs::train_ppo(
                c,
                agir_learn::ppo::RunOptions {
                    run_dir: Some(dir),
                    progress,
                    resume: start == run_dir::Start::Resume,
                    stop_at: None,
                },
            )?;
            let recent = &o.episodes[o.episodes.len().saturating_sub(100)..];
            vec![
                ("frames", o.frames as f64),
                ("sps", o.sps),
                ("episodes", o.episodes.len() as f64),
                ("episodic_return", o.recent_return(100)),
                ("success_rate", share(recent.iter().map(|e| e.success))),
            ]
        }
        RunConfig::Higher(c) => {
            let start = run_dir::prepare(dir, &c.to_toml()?, resume, same, "loop.json")?;
            let opts = agir_learn::higher::RunOptions {
                run_dir: Some(dir),
                progress,
                resume: start == Start::Resume,
                stop_at: None,
            };
            let o = envs::train_higher(c, opts)?;
            higher_report(&o)
        }
    };
    let mut result = report_json(&report);
    result.insert("algorithm".into(), cfg.algorithm().name().into());
    run_dir::write_json(&dir.join("result.json"), &serde_json::Value::Object(result))?;
    Ok(report)
}

/// The lines of a HIGhER run's outcome.
pub fn higher_report(o: &agir_learn::higher::TrainOutcome) -> Report {
    vec![
        ("frames", o.frames as f64),
        ("grad_steps", o.grad_steps as f64),
        ("sps", o.sps),
        ("train_success_rate", o.final_train_success(5)),
        ("success_rate", o.eval_train),
        ("success_rate_held_out", o.eval_test),
    ]
}

/// Greedy episodes of a trained HIGhER run on the training and on the held-out objects.
fn eval_higher(cfg: &HigherConfig, dir: &Path, episodes: u64) -> Result<Report, LabError> {
    let mut train_env = envs::fetch_attr_env(cfg, "train")?;
    let mut test_env = envs::fetch_attr_env(cfg, "test")?;
    let cfg = HigherConfig {
        eval_episodes: episodes,
        ..cfg.clone()
    };
    let (train, test) =
        agir_learn::higher::train::evaluate_saved(&cfg, dir, &mut train_env, &mut test_env)?;
    Ok(vec![
        ("eval_episodes", episodes as f64),
        ("success_rate", train),
        ("success_rate_held_out", test),
    ])
}

/// Counts (frames, steps, episodes) are integers in `result.json`; the rest are numbers.
pub const COUNTS: [&str; 4] = ["frames", "grad_steps", "eval_episodes", "episodes"];

/// A report as a JSON object.
pub fn report_json(report: &Report) -> serde_json::Map<String, serde_json::Value> {
    report
        .iter()
        .map(|&(k, v)| {
            let v = if COUNTS.contains(&k) {
                json!(v as u64)
            } else {
                json!(v)
            };
            (k.to_string(), v)
        })
        .collect()
}

fn share(flags: impl Iterator<Item = bool>) -> f64 {
    let (n, k) = flags.fold((0usize, 0usize), |(n, k), f| (n + 1, k + usize::from(f)));
    k as f64 / n.max(1) as f64
}

/// The lines of a DQN run's outcome (`result.json`'s keys since the first DQN runs).
pub fn dqn_report(o: &dqn::TrainOutcome) -> Report {
    vec![
        ("frames", o.frames as f64),
        ("grad_steps", o.grad_steps as f64),
        ("sps", o.sps),
        ("eval_episodes", o.eval.len() as f64),
        ("success_rate", o.eval_success_rate()),
        ("forbidden_per_episode", o.eval_forbidden_per_episode()),
    ]
}

/// Trains a DQN run into `dir` (a new run, or with `resume` its continuation) and returns its
/// outcome (curves and Q-value snapshots included) after writing `result.json`.
pub fn train_dqn_run(
    cfg: &DqnConfig,
    dir: &Path,
    progress: ProgressMode,
    resume: bool,
) -> Result<dqn::TrainOutcome, LabError> {
    let run = RunConfig::Dqn(cfg.clone());
    run.check()?;
    let _lock = run_dir::DirLock::acquire(dir)?;
    let same = |saved: &str| RunConfig::from_toml(saved).map(|s| s == run);
    let start = run_dir::prepare(dir, &cfg.to_toml(), resume, same, "loop.json")?;
    train_dqn(cfg, dir, progress, start)
}

/// Trains a DQN run into a prepared directory and writes its `result.json`. Text games are
/// saved beside the run (`game.json`): a generated one can be evaluated without regenerating it, and a resumed run
/// checks that it plays the same game.
pub fn train_dqn(
    cfg: &DqnConfig,
    dir: &Path,
    progress: ProgressMode,
    start: Start,
) -> Result<dqn::TrainOutcome, LabError> {
    let opts = dqn::RunOptions {
        run_dir: Some(dir),
        progress,
        resume: start != Start::Fresh,
        stop_at: None,
    };
    let run =
        |r: Result<(dqn::TrainOutcome, DqnAgent), agir_learn::TrainError>| -> Result<_, LabError> {
            Ok(r.map(|(o, _)| o)?)
        };
    let out = if cfg.env.name == "text" {
        let game = envs::dqn_text_game(cfg, None)?;
        let saved = dir.join("game.json");
        match std::fs::read_to_string(&saved) {
            Ok(prev) if prev != game.json => {
                return Err(LabError::RunDir(format!(
                    "--resume: {} was trained on another game than the config names now",
                    dir.display()
                )))
            }
            Ok(_) => {}
            Err(_) => run_dir::write_atomic(&saved, game.json.as_bytes())?,
        }
        let mut env = game.env;
        let mut probe = env.clone();
        run(dqn::train_agent_on(cfg, &mut env, &mut probe, opts))?
    } else {
        envs::train_dqn(cfg, opts)?
    };
    let result = report_json(&dqn_report(&out));
    run_dir::write_json(&dir.join("result.json"), &serde_json::Value::Object(result))?;
    Ok(out)
}

/// Evaluates the run in `dir` from its checkpoint over `episodes` episodes (seeds apart from
/// training's): DQN greedily (success rate, forbidden actions per episode), IMPALA and PPO by
/// sampling their policy as their actors do (return, success rate), on the task's own
/// environment (an AMIGo student without its teacher's goals).
pub fn eval(dir: &Path, episodes: u64) -> Result<Report, LabError> {
    if episodes == 0 {
        return Err(LabError::Config("--episodes must be at least 1".into()));
    }
    let path = dir.join("config.toml");
    let text = std::fs::read_to_string(&path).map_err(|_| {
        LabError::RunDir(format!(
            "{} is not a run directory (no config.toml)",
            dir.display()
        ))
    })?;
    let cfg = RunConfig::from_toml(&text)
        .map_err(|e| LabError::RunDir(format!("{}: {e}", path.display())))?;
    let checkpoint = dir.join("checkpoint");
    // DQN keeps its final networks in the run directory, IMPALA its checkpoint directory.
    let saved = match cfg.algorithm() {
        Algorithm::Dqn | Algorithm::Higher => dir.join("q.safetensors"),
        _ => checkpoint.join("loop.json"),
    };
    // IMPALA and PPO save their policy at every checkpoint; DQN and HIGhER when training ends.
    if !saved.exists() {
        return Err(LabError::RunDir(format!(
            "{} has no trained network to evaluate{}",
            dir.display(),
            match cfg.algorithm() {
                Algorithm::Dqn => " yet: DQN writes it when training ends",
                Algorithm::Impala | Algorithm::Ppo => " yet: train it until its first checkpoint",
                Algorithm::Higher => " yet: HIGhER writes it when training ends",
            }
        )));
    }
    match &cfg {
        RunConfig::Dqn(c) => eval_dqn(c, dir, episodes),
        RunConfig::Impala(c) => eval_impala(c, &checkpoint, episodes),
        RunConfig::Ppo(c) => eval_ppo(c, &checkpoint, episodes),
        RunConfig::Higher(c) => eval_higher(c, dir, episodes),
    }
}

fn eval_dqn(cfg: &DqnConfig, dir: &Path, episodes: u64) -> Result<Report, LabError> {
    if cfg.env.name == "text" {
        let path = dir.join("game.json");
        let json = std::fs::read_to_string(&path).map_err(|e| LabError::io(&path, e))?;
        let game = envs::dqn_text_game(cfg, Some(json))?;
        let mut env = game.env;
        let actions = env.action_space().cardinality().unwrap_or(0) as usize;
        let mut agent = DqnAgent::for_space(cfg, actions, &env.observation_space())?;
        agent.load(dir)?;
        return dqn_episodes(cfg, &mut agent, &mut env, episodes);
    }
    let mut env = envs::dqn_grid_env(cfg)?;
    let view = env.observation_space().shape[1];
    let mut agent = DqnAgent::new(cfg, 3 * cfg.env.zones, cfg.env.frames, view)
        .map_err(|e| LabError::Config(e.to_string()))?;
    agent.load(dir)?;
    dqn_episodes(cfg, &mut agent, &mut env, episodes)
}

fn dqn_episodes<E: Env<Obs = u8, Action = u32>>(
    cfg: &DqnConfig,
    agent: &mut DqnAgent,
    env: &mut E,
    episodes: u64,
) -> Result<Report, LabError> {
    let mut obs = vec![0u8; env.observation_space().len()];
    let (mut success, mut forbidden) = (0u64, 0u64);
    for e in 0..episodes {
        let seed = agir_core::seed::episode_seed(cfg.seed ^ 0xE7A1, 1, e);
        let st = dqn::play_episode(agent, env, seed, 0.0, &mut obs)
            .map_err(|e| LabError::Run(e.to_string()))?;
        success += u64::from(st.success);
        forbidden += st.forbidden;
    }
    let n = episodes as f64;
    Ok(vec![
        ("episodes", n),
        ("success_rate", success as f64 / n),
        ("forbidden_per_episode", forbidden as f64 / n),
    ])
}

fn eval_impala(cfg: &ImpalaConfig, checkpoint: &Path, episodes: u64) -> Result<Report, LabError> {
    let probe = envs::grid_env(&cfg.env)?;
    let grid = GridView::of_space(&probe.observation_space(), "IMPALA")?;
    let actions = probe.action_space().cardinality().unwrap_or(0) as usize;
    let mut learner = Learner::new(cfg, grid, actions)?;
    agir_learn::checkpoint::verify_dir(checkpoint)?;
    learner.load_checkpoint(checkpoint)?;
    let net = learner.policy();
    let run = Sampled {
        env: &cfg.env,
        rewardless: cfg.rewardless,
        seed: cfg.seed,
        unroll_length: cfg.unroll_length,
        version: learner.steps(),
    };
    sample_episodes(&run, &net, episodes)
}

fn eval_ppo(cfg: &PpoConfig, checkpoint: &Path, episodes: u64) -> Result<Report, LabError> {
    let probe = envs::grid_env(&cfg.env)?;
    let grid = GridView::of_space(&probe.observation_space(), "PPO")?;
    let actions = probe.action_space().cardinality().unwrap_or(0) as usize;
    let net = agir_learn::ppo::load_policy(cfg, checkpoint, grid, actions)?;
    let run = Sampled {
        env: &cfg.env,
        rewardless: cfg.rewardless,
        seed: cfg.seed,
        unroll_length: cfg.num_steps,
        version: 0,
    };
    sample_episodes(&run, &net, episodes)
}

/// What sampling episodes from a trained policy needs to know of its run.
struct Sampled<'a> {
    env: &'a str,
    rewardless: bool,
    seed: u64,
    unroll_length: usize,
    version: u64,
}

/// The first `episodes` episodes an actor over copies of `make()` plays with `net`: episodes
/// numbered far above any training episode, on their own sampling stream.
fn play_sampled<E>(
    run: &Sampled<'_>,
    net: &agir_learn::nn::PolicyNet,
    episodes: u64,
    make: impl Fn() -> Result<E, LabError>,
) -> Result<Vec<impala::EpisodeStats>, LabError>
where
    E: Env<Obs = u8, Action = u32> + agir_core::FullState + Send,
{
    let copies = episodes.min(16) as usize;
    let envs = (0..copies).map(|_| make()).collect::<Result<Vec<_>, _>>()?;
    let mut actor = impala::Actor::new(envs, 0, 1 << 40, run.seed ^ 0xE7A1, u64::MAX)?;
    let mut finished = Vec::new();
    while (finished.len() as u64) < episodes {
        let (_, done) = actor.unroll(net, run.version, run.unroll_length)?;
        finished.extend(done);
    }
    finished.truncate(episodes as usize);
    Ok(finished)
}

/// Plays `episodes` episodes of the run's environment by sampling `net`, as the actors do.
fn sample_episodes(
    run: &Sampled<'_>,
    net: &agir_learn::nn::PolicyNet,
    episodes: u64,
) -> Result<Report, LabError> {
    let finished = if run.rewardless {
        play_sampled(run, net, episodes, || {
            envs::grid_env(run.env).map(|e| e.rewardless())
        })?
    } else {
        play_sampled(run, net, episodes, || envs::grid_env(run.env))?
    };
    let n = finished.len().max(1) as f64;
    Ok(vec![
        ("episodes", finished.len() as f64),
        (
            "episodic_return",
            finished.iter().map(|e| e.episode_return).sum::<f64>() / n,
        ),
        ("success_rate", share(finished.iter().map(|e| e.success))),
        (
            "task_solved_rate",
            share(finished.iter().map(|e| e.task_solved)),
        ),
        (
            "episode_length",
            finished.iter().map(|e| e.length as f64).sum::<f64>() / n,
        ),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets::PRESETS;

    #[test]
    fn every_shipped_preset_reads_as_its_algorithm_and_checks() {
        for p in PRESETS {
            let cfg = RunConfig::from_toml(p.text).unwrap_or_else(|e| panic!("{}: {e}", p.name));
            let algo = p.name.split('-').next().unwrap();
            assert_eq!(cfg.algorithm().name(), algo, "{}", p.name);
            cfg.check().unwrap_or_else(|e| panic!("{}: {e}", p.name));
        }
    }

    #[test]
    fn run_configs_without_the_key_are_recognised_and_bad_names_refused() {
        for cfg in [
            RunConfig::Dqn(DqnConfig::default()),
            RunConfig::Impala(ImpalaConfig::default()),
            RunConfig::Ppo(PpoConfig::default()),
        ] {
            assert_eq!(RunConfig::from_toml(&cfg.to_toml()).unwrap(), cfg);
        }
        let e = RunConfig::from_toml("algorithm = \"a2c\"")
            .unwrap_err()
            .to_string();
        assert!(e.contains("a2c") && e.contains("impala"), "{e}");
        let e = RunConfig::from_toml("seed = 3").unwrap_err().to_string();
        assert!(e.contains("algorithm = "), "{e}");
        let e = RunConfig::from_toml("algorithm = \"impala\"\nactor = 2")
            .unwrap_err()
            .to_string();
        assert!(e.contains("actor"), "{e}");
    }

    #[test]
    fn a_locked_run_directory_is_refused_before_any_file_is_written() {
        let dir = std::env::temp_dir().join(format!("agir-locked-run-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let _held = run_dir::DirLock::acquire(&dir).unwrap();
        let cfg = RunConfig::Dqn(DqnConfig::default());
        let e = train(&cfg, &dir, ProgressMode::Hidden, false).unwrap_err();
        assert!(e.to_string().contains("is being written by process"), "{e}");
        assert!(!dir.join("config.toml").exists() && !dir.join("metrics.csv").exists());
    }

    #[test]
    fn every_problem_of_a_config_is_reported_and_sizes_that_cannot_fit_are_refused() {
        let e = RunConfig::from_toml(
            "algorithm = \"dqn\"\nbatch_size = 50000\nbuffer_size = 40000\n\
             learning_starts = 200000\ntotal_frames = 1000\ngamma = 2.0\n",
        )
        .unwrap_err()
        .to_string();
        for what in [
            "3 problems",
            "batch_size (50000)",
            "learning_starts (200000)",
            "gamma",
        ] {
            assert!(e.contains(what), "{what}: {e}");
        }
        let e = RunConfig::from_toml("algorithm = \"impala\"\n[network]\nwidth = 100000")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("network.width = 100000") && e.contains("GiB"),
            "{e}"
        );
        let big = RunConfig::from_toml("algorithm = \"dqn\"\n[env]\nsize = 100000").unwrap();
        let e = big.check().unwrap_err().to_string();
        assert!(e.contains("size <= 255"), "{e}");
    }

    #[test]
    fn an_unknown_environment_is_reported_with_the_closest_ids() {
        let cfg = RunConfig::from_toml("algorithm = \"impala\"\nenv = \"MiniGrid-Nope\"").unwrap();
        let e = cfg.check().unwrap_err().to_string();
        assert!(
            e.contains("unknown environment") && e.contains("agir envs"),
            "{e}"
        );
    }
}
