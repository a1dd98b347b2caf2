//! The environments each algorithm's config names, built from `agir-envs`' registry, and the
//! training entry points that put them together with the algorithms of `agir-learn` (which
//! reach environments only through `agir-core`'s contract).

use std::sync::Arc;

use agir_core::seed::splitmix64;
use agir_core::wrappers::Packed;
use agir_envs::{EnvSpec, ForbiddenRoomsParams, GridParams, TextGameParams};
use agir_grid::envs::{AmigoEnv, ForbiddenRooms, GridEnv};
use agir_learn::dqn::DqnConfig;
use agir_learn::impala::{ImpalaConfig, RunOptions, TrainOutcome};
use agir_learn::intrinsic::{Amigo, IntrinsicConfig, IntrinsicReward, SharedTeacher};
use agir_learn::ppo::{PpoConfig, PpoOutcome};
use agir_text::TextEnv;

use crate::error::LabError;

/// The MiniGrid level `id` (MiniGrid's 7 x 7 view), or the registry's error with the closest
/// ids.
pub fn grid_env(id: &str) -> Result<GridEnv, LabError> {
    Ok(agir_envs::registry::grid(id, &GridParams::default())?)
}

/// Trains IMPALA on the config's environment: its rewardless version if `rewardless`, and
/// with AMIGo each copy wrapped in [`AmigoEnv`], all asking one teacher for goals.
pub fn train_impala(cfg: &ImpalaConfig, opts: RunOptions<'_>) -> Result<TrainOutcome, LabError> {
    cfg.validate()?;
    grid_env(&cfg.env)?;
    if let Some(note) = impala_rounding(cfg) {
        opts.progress.stage(&note);
    }
    let make_env = |_: u64| grid_env(&cfg.env);
    let run = |r: Result<TrainOutcome, agir_learn::TrainError>| r.map_err(LabError::from);
    if let IntrinsicConfig::Amigo(a) = &cfg.intrinsic {
        // The teacher is shared by every environment (goals) and the learner (checkpoints).
        let teacher = SharedTeacher::new(a.clone(), splitmix64(cfg.seed ^ 0xA_1160))
            .map_err(|e| LabError::Config(e.to_string()))?;
        let method: Box<dyn IntrinsicReward> = Box::new(Amigo::new(teacher.clone()));
        let shared: Arc<dyn agir_core::GoalTeacher> = Arc::new(teacher);
        return if cfg.rewardless {
            let wrap = |i| make_env(i).map(|e| AmigoEnv::new(e.rewardless(), shared.clone()));
            run(agir_learn::impala::train_with(
                cfg,
                opts,
                wrap,
                Some(method),
            ))
        } else {
            let wrap = |i| make_env(i).map(|e| AmigoEnv::new(e, shared.clone()));
            run(agir_learn::impala::train_with(
                cfg,
                opts,
                wrap,
                Some(method),
            ))
        };
    }
    if cfg.rewardless {
        run(agir_learn::impala::train_on(cfg, opts, |i| {
            make_env(i).map(GridEnv::rewardless)
        }))
    } else {
        run(agir_learn::impala::train_on(cfg, opts, make_env))
    }
}

/// What an IMPALA budget rounds to: the learner takes whole batches of `unroll_length x
/// batch_size` frames, so a budget that is not a multiple trains up to the next one. `None` when
/// it is a multiple.
pub fn impala_rounding(cfg: &ImpalaConfig) -> Option<String> {
    let unit = format!("batches of {} x {}", cfg.unroll_length, cfg.batch_size);
    let batch = (cfg.unroll_length * cfg.batch_size) as u64;
    rounding("IMPALA", &unit, batch, cfg.total_frames)
}

/// The note for a learner that consumes `batch` frames at a time (`unit` says how they are
/// made) when `total` is not a multiple of it.
fn rounding(learner: &str, unit: &str, batch: u64, total: u64) -> Option<String> {
    let trained = total.div_ceil(batch) * batch;
    (trained != total).then(|| {
        format!(
            "note: {learner} learns from {unit} = {batch} frames: total_frames = {total} \
             trains {trained} frames ({} more)",
            trained - total
        )
    })
}

/// Trains PPO on the config's environment (its rewardless version if `rewardless`).
pub fn train_ppo(
    cfg: &PpoConfig,
    opts: agir_learn::ppo::RunOptions<'_>,
) -> Result<PpoOutcome, LabError> {
    let progress = opts.progress;
    cfg.validate()?;
    grid_env(&cfg.env)?;
    let unit = format!("rollouts of {} x {}", cfg.num_envs, cfg.num_steps);
    if let Some(note) = rounding("PPO", &unit, cfg.rollout_frames(), cfg.total_frames) {
        progress.stage(&note);
    }
    let make_env = |_: u64| grid_env(&cfg.env);
    let r = if cfg.rewardless {
        agir_learn::ppo::train_on(cfg, opts, |i| make_env(i).map(GridEnv::rewardless))
    } else {
        agir_learn::ppo::train_on(cfg, opts, make_env)
    };
    Ok(r?)
}

/// The environment of a DQN config as a registry spec (`forbidden-rooms` or `text` with their
/// parameters).
pub fn dqn_spec(cfg: &DqnConfig) -> EnvSpec {
    let e = &cfg.env;
    let mut spec = EnvSpec::new(e.name.clone());
    if e.name == "text" {
        if let Ok(serde_json::Value::Object(map)) = serde_json::to_value(&e.text) {
            spec.params = map;
        }
        spec.params.insert("max_steps".into(), e.max_steps.into());
    } else {
        for (k, v) in [
            ("size", e.size as u64),
            ("zones", e.zones as u64),
            ("frames", e.frames as u64),
            ("max_steps", u64::from(e.max_steps)),
        ] {
            spec.params.insert(k.into(), v.into());
        }
    }
    spec
}

/// The ForbiddenRooms maze of a DQN config (`env.name = "forbidden-rooms"`).
pub fn dqn_grid_env(cfg: &DqnConfig) -> Result<ForbiddenRooms, LabError> {
    if cfg.env.name != "forbidden-rooms" {
        return Err(LabError::Config(format!(
            "env.name = \"{}\" is not the grid maze (forbidden-rooms)",
            cfg.env.name
        )));
    }
    let p: ForbiddenRoomsParams = dqn_spec(cfg).params("forbidden-rooms")?;
    Ok(agir_envs::registry::forbidden_rooms(&p)?)
}

/// Trains DQN on the config's ForbiddenRooms maze (a second copy takes the Q-value snapshots).
pub fn train_dqn(
    cfg: &DqnConfig,
    opts: agir_learn::dqn::RunOptions<'_>,
) -> Result<agir_learn::dqn::TrainOutcome, LabError> {
    let (mut env, mut probe) = (dqn_grid_env(cfg)?, dqn_grid_env(cfg)?);
    Ok(agir_learn::dqn::train_agent_on(cfg, &mut env, &mut probe, opts).map(|(o, _)| o)?)
}

/// A text game ready for DQN: the environment (its token ids packed as the replay's bytes)
/// and the game JSON (saved beside a run, so that it can be evaluated and replayed).
pub struct DqnTextGame {
    /// The environment.
    pub env: Packed<TextEnv>,
    /// The game JSON played.
    pub json: String,
}

/// The text game of a DQN config (`env.name = "text"`): `json` when given (a run's saved
/// game), else the game its `env.text` names (a file, or generated from its values).
pub fn dqn_text_game(cfg: &DqnConfig, json: Option<String>) -> Result<DqnTextGame, LabError> {
    let p: TextGameParams = dqn_spec(cfg).params("text")?;
    let json = match json {
        Some(j) => j,
        None => agir_envs::registry::text_game_json(&p)?,
    };
    let game = agir_envs::registry::text_game_from_json(&p, json)?;
    Ok(DqnTextGame {
        env: Packed::new(game.env),
        json: game.json,
    })
}

/// The FetchAttr room of a HIGhER run on `split` (`train`, `test` or `all`).
pub fn fetch_attr_env(
    cfg: &agir_learn::higher::HigherConfig,
    split: &str,
) -> Result<agir_grid::envs::FetchAttr, LabError> {
    let spec = EnvSpec::new(cfg.env.clone())
        .with("split", split)
        .with("attribute_order", cfg.attribute_order.clone());
    let entry =
        agir_envs::registry::lookup(&spec.id).map_err(|e| LabError::Config(e.to_string()))?;
    let params: agir_envs::FetchAttrParams = spec
        .params(entry.id)
        .map_err(|e| LabError::Config(e.to_string()))?;
    agir_envs::registry::fetch_attr(entry.id, &params).map_err(|e| LabError::Config(e.to_string()))
}

/// Held-out goals a `higher` run's generator is scored on after every round.
pub const HELDOUT_PROBE_PAIRS: usize = 300;

/// Trains (or resumes) a HIGhER run into `opts.run_dir` (prepared and locked by the caller):
/// training episodes on `cfg.train_split`, the final evaluation on the training and the
/// held-out objects.
pub fn train_higher(
    cfg: &agir_learn::higher::HigherConfig,
    opts: agir_learn::higher::RunOptions<'_>,
) -> Result<agir_learn::higher::TrainOutcome, LabError> {
    cfg.validate()?;
    let mut env = fetch_attr_env(cfg, &cfg.train_split)?;
    let mut train_eval = fetch_attr_env(cfg, "train")?;
    let mut test_eval = fetch_attr_env(cfg, "test")?;
    // The learnt generator is scored on held-out goals after every round (Fig. 4.6, right).
    let probe = match cfg.method()? {
        agir_learn::higher::relabel::Method::Higher => {
            Some(crate::experiments::higher_generator::heldout_probe(
                fetch_attr_env(cfg, "test")?,
                HELDOUT_PROBE_PAIRS,
                cfg.seed,
            )?)
        }
        _ => None,
    };
    Ok(agir_learn::higher::train_probed(
        cfg,
        &mut env,
        &mut train_eval,
        &mut test_eval,
        probe,
        opts,
    )?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_impala_budget_says_what_it_rounds_to() {
        let cfg = ImpalaConfig {
            total_frames: 20_000,
            ..ImpalaConfig::default()
        };
        let note = impala_rounding(&cfg).unwrap();
        assert!(
            note.contains("3200 frames") && note.contains("trains 22400"),
            "{note}"
        );
        let exact = ImpalaConfig {
            total_frames: 32_000,
            ..ImpalaConfig::default()
        };
        assert_eq!(impala_rounding(&exact), None);
    }
}
