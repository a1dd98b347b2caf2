//! No preset, run config or checkpoint file panics the library: arbitrary bytes and mutations
//! of the shipped presets are read as configs, arbitrary checkpoint manifests and loop states
//! are verified and read, and a real checkpoint with a damaged file is resumed, each ending in
//! a value or an error.

use agir_lab::presets::{self, PRESETS};
use agir_lab::RunConfig;
use proptest::prelude::*;

/// A shipped preset with one line replaced, removed or duplicated, or bytes spliced in.
fn mutated_preset() -> impl Strategy<Value = String> {
    (
        0..PRESETS.len(),
        any::<prop::sample::Index>(),
        0u8..4,
        "[ -~\n]{0,40}",
    )
        .prop_map(|(p, at, how, junk)| {
            let mut lines: Vec<String> = PRESETS[p].text.lines().map(String::from).collect();
            let i = at.index(lines.len().max(1));
            match how {
                0 if !lines.is_empty() => lines[i] = junk,
                1 if !lines.is_empty() => {
                    lines.remove(i);
                }
                2 if !lines.is_empty() => {
                    let l = lines[i].clone();
                    lines.insert(i, l);
                }
                _ => lines.insert(i.min(lines.len()), junk),
            }
            lines.join("\n")
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_is_a_config_or_an_error(text in "\\PC{0,200}") {
        let _ = RunConfig::from_toml(&text).map(|c| c.check());
        let _ = presets::apply_sets(&text, &["a.b=1".into()]);
    }

    #[test]
    fn mutated_presets_are_configs_or_errors(text in mutated_preset()) {
        if let Ok(cfg) = RunConfig::from_toml(&text) {
            let _ = cfg.check();
        }
    }

    #[test]
    fn arbitrary_overrides_are_applied_or_refused(key in "[a-z_.]{0,12}", value in "\\PC{0,12}") {
        let text = presets::shipped("impala-dowham").unwrap().text;
        let _ = presets::apply_sets(text, &[format!("{key}={value}")])
            .and_then(|t| RunConfig::from_toml(&t));
    }

    #[test]
    fn arbitrary_checkpoint_files_are_verified_or_refused(
        manifest in proptest::collection::vec(any::<u8>(), 0..64),
        state in proptest::collection::vec(any::<u8>(), 0..64),
        json in "\\{(\"[a-z.]{0,8}\": ?[0-9]{0,10}, ?){0,3}\\}",
    ) {
        let dir = std::env::temp_dir()
            .join(format!("agir-ckpt-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for (name, bytes) in [("checksums.json", manifest.clone()), ("loop.json", state)] {
            std::fs::write(dir.join(name), bytes).unwrap();
        }
        let _ = agir_learn::checkpoint::verify_dir(&dir);
        std::fs::write(dir.join("checksums.json"), json.as_bytes()).unwrap();
        let _ = agir_learn::checkpoint::verify_dir(&dir);
        let _: Result<serde_json::Value, _> =
            agir_learn::checkpoint::read_json(&dir.join("loop.json"));
    }
}

/// A finished IMPALA + DoWhaM run's checkpoint (policy, optimiser, counts, learner, loop and
/// actors), made once for the cases below.
fn impala_checkpoint() -> &'static (std::path::PathBuf, agir_learn::impala::ImpalaConfig) {
    static RUN: std::sync::OnceLock<(std::path::PathBuf, agir_learn::impala::ImpalaConfig)> =
        std::sync::OnceLock::new();
    RUN.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("agir-ckpt-base-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let cfg = agir_learn::impala::ImpalaConfig {
            env: "MiniGrid-Empty-5x5-v0".into(),
            total_frames: 320,
            unroll_length: 20,
            batch_size: 8,
            envs_per_actor: 8,
            actors: 0,
            network: agir_learn::impala::NetworkConfig {
                width: 16,
                ..Default::default()
            },
            intrinsic: agir_learn::intrinsic::IntrinsicConfig::Dowham(Default::default()),
            ..Default::default()
        };
        let opts = agir_learn::impala::RunOptions {
            run_dir: Some(&dir),
            progress: agir_learn::progress::ProgressMode::Hidden,
            resume: false,
            stop_at: None,
        };
        agir_lab::envs::train_impala(&cfg, opts).unwrap();
        (dir, cfg)
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// A real checkpoint with one of its files damaged (a byte changed, or cut short) and no
    /// manifest to catch it (a checkpoint without one is accepted): resuming reads every
    /// file, and ends in a run or an error, never a panic.
    #[test]
    fn damaged_checkpoint_files_are_loaded_or_refused(
        file in any::<proptest::sample::Index>(),
        at in any::<proptest::sample::Index>(),
        byte in any::<u8>(),
        cut in any::<bool>(),
    ) {
        let (base, cfg) = impala_checkpoint();
        let dir = std::env::temp_dir().join(format!("agir-ckpt-damaged-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("checkpoint")).unwrap();
        let mut names: Vec<String> = std::fs::read_dir(base.join("checkpoint"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
            .filter(|n| n != "checksums.json")
            .collect();
        names.sort();
        for n in &names {
            std::fs::copy(base.join("checkpoint").join(n), dir.join("checkpoint").join(n)).unwrap();
        }
        for n in ["metrics.csv", "config.toml"] {
            let _ = std::fs::copy(base.join(n), dir.join(n));
        }
        let target = dir.join("checkpoint").join(&names[file.index(names.len())]);
        let mut bytes = std::fs::read(&target).unwrap();
        if !bytes.is_empty() {
            let i = at.index(bytes.len());
            if cut {
                bytes.truncate(i);
            } else {
                bytes[i] = byte;
            }
        }
        std::fs::write(&target, bytes).unwrap();
        let opts = agir_learn::impala::RunOptions {
            run_dir: Some(&dir),
            progress: agir_learn::progress::ProgressMode::Hidden,
            resume: true,
            stop_at: None,
        };
        let _ = agir_lab::envs::train_impala(cfg, opts);
    }
}
