//! Runs IMPALA from a TOML config (defaults when none) and prints frames, seconds, SPS and the
//! policy lag: `cargo run --release -p agir-learn --example impala_run -- [config.toml]
//! [frames] [run_dir]`.

use agir_learn::impala::{train, ImpalaConfig, RunOptions};
use agir_learn::progress::ProgressMode;

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut cfg = match args.first().filter(|a| a.ends_with(".toml")) {
        Some(p) => {
            ImpalaConfig::from_toml(&std::fs::read_to_string(p).map_err(|e| e.to_string())?)?
        }
        None => ImpalaConfig::default(),
    };
    if let Some(f) = args.iter().find_map(|a| a.parse::<u64>().ok()) {
        cfg.total_frames = f;
    }
    let dir = args
        .iter()
        .find(|a| !a.ends_with(".toml") && a.parse::<u64>().is_err());
    let t = std::time::Instant::now();
    let out = train(
        &cfg,
        RunOptions {
            run_dir: dir.map(std::path::Path::new),
            progress: ProgressMode::Plain,
            resume: true,
        },
    )?;
    println!(
        "env {} intrinsic {} width {} actors {} envs/actor {}: {} frames in {:.1}s = {:.0} SPS, \
         mean policy lag {:.2}, {} episodes, last-100 return {:.3}",
        cfg.env,
        cfg.intrinsic.name(),
        cfg.network.width,
        cfg.actors,
        cfg.envs_per_actor,
        out.frames,
        t.elapsed().as_secs_f64(),
        out.sps,
        out.mean_policy_lag,
        out.episodes.len(),
        out.recent_return(100)
    );
    Ok(())
}
