//! The CLI's contracts: output lines, exit statuses, errors on bad input.

use std::io::Read;
use std::path::PathBuf;
use std::process::{Command, Output};

fn agir(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_agir"))
        .args(args)
        .output()
        .expect("run agir")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("agir-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn shipped_trace(name: &str) -> serde_json::Value {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../agir-grid/conformance/minigrid")
        .join(name);
    let mut text = String::new();
    flate2::read::GzDecoder::new(std::fs::File::open(path).unwrap())
        .read_to_string(&mut text)
        .unwrap();
    serde_json::from_str(&text).unwrap()
}

#[test]
fn conformance_replays_the_bundled_traces() {
    let o = agir(&["conformance", "minigrid"]);
    let out = stdout(&o);
    assert!(o.status.success(), "{out}");
    assert_eq!(out.lines().filter(|l| l.starts_with("PASS")).count(), 60);
    assert_eq!(out.lines().last(), Some("60 passed, 0 failed"));
}

#[test]
fn conformance_reports_the_first_difference_and_bad_files() {
    let mut trace = shipped_trace("MiniGrid-DoorKey-5x5-v0__seed0.json.gz");
    trace["episodes"][0]["steps"][3]["agent_dir"] = serde_json::json!(9);
    let altered = tmp("altered.json");
    std::fs::write(&altered, trace.to_string()).unwrap();
    let mut unknown = shipped_trace("MiniGrid-Empty-8x8-v0__seed0.json.gz");
    unknown["env_id"] = serde_json::json!("MiniGrid-Emptyy-8x8-v0");
    let unknown_path = tmp("unknown.json");
    std::fs::write(&unknown_path, unknown.to_string()).unwrap();
    let not_trace = tmp("not-a-trace.json");
    std::fs::write(&not_trace, "{\"hello\": 1}").unwrap();
    let good = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../agir-grid/conformance/minigrid/MiniGrid-LavaGapS7-v0__seed0.json.gz");
    let o = agir(&[
        "conformance",
        "minigrid",
        good.to_str().unwrap(),
        altered.to_str().unwrap(),
        unknown_path.to_str().unwrap(),
        not_trace.to_str().unwrap(),
        "/nonexistent/trace.json.gz",
    ]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    let lines: Vec<&str> = out.lines().collect();
    assert!(lines[0].starts_with("PASS"), "{out}");
    assert!(
        lines[1].starts_with("FAIL")
            && lines[1].contains("episode 0, step 4 field `agent_dir`: expected 9, got"),
        "{out}"
    );
    assert!(
        lines[2].contains("unknown environment `MiniGrid-Emptyy-8x8-v0`")
            && lines[2].contains("MiniGrid-Empty-8x8-v0"),
        "{out}"
    );
    assert!(
        lines[3].contains("not a MiniGrid conformance trace"),
        "{out}"
    );
    assert!(
        lines[4].starts_with("ERROR") && lines[4].contains("cannot read"),
        "{out}"
    );
    assert_eq!(lines.last(), Some(&"1 passed, 4 failed"));
}

#[test]
fn layout_prints_replayable_initial_states() {
    let o = agir(&[
        "layout",
        "MiniGrid-ObstructedMaze-2Dlh-v0",
        "--seed",
        "5",
        "--count",
        "3",
    ]);
    assert!(o.status.success());
    let out = stdout(&o);
    let states: Vec<agir_grid::state::InitialState> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(states.len(), 3);
    let first: serde_json::Value = serde_json::from_str(out.lines().next().unwrap()).unwrap();
    for key in [
        "width",
        "height",
        "grid",
        "agent_pos",
        "agent_dir",
        "carrying",
        "mission",
        "max_steps",
        "step_count",
        "see_through_walls",
        "agent_view_size",
        "boxes",
        "success",
        "image",
        "direction",
    ] {
        assert!(first.get(key).is_some(), "missing {key}");
    }
    for s in &states {
        let world = s.to_world().expect("a layout loads back");
        let mut obs = vec![0u8; 147];
        agir_grid::GridEnv::from_world(world).observe(&mut obs);
        assert_eq!(
            &agir_grid::state::nest_image(&obs, 7),
            s.image.as_ref().unwrap()
        );
        assert_eq!(s.boxes.len(), 2, "2Dlh hides both keys in boxes");
    }
    assert_ne!(states[0], states[1]);
}

#[test]
fn envs_lists_every_id_and_unknown_ids_get_suggestions() {
    let out = stdout(&agir(&["envs"]));
    // Every MiniGrid level, then the FetchAttr rooms, ForbiddenRooms and the text games: all
    // a preset can name.
    assert_eq!(out.lines().count(), agir_grid::envs::ENVS.len() + 5);
    assert!(out.contains("MiniGrid-FetchAttr-10x10-N10-v0") && out.contains("mission: [10]"));
    assert!(out.contains("ForbiddenRooms-v0") && out.contains("Discrete(15)"));
    assert!(out.contains("TextWorld-v0") && out.contains("params game, world_size"));
    assert!(
        out.contains("MiniGrid-MultiRoom-N12-S10-v0")
            && out.contains("Discrete(7)")
            && out.contains("u8[7, 7, 3]")
    );
    let o = agir(&["layout", "MiniGrid-KeyCoridorS4R3-v0"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("closest: MiniGrid-KeyCorridorS4R3-v0"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    // A seed range past u64::MAX, or no level at all, is refused rather than cut short.
    for (args, needle) in [
        (
            vec!["--seed", "18446744073709551615", "--count", "3"],
            "at most 18446744073709551613",
        ),
        (vec!["--count", "0"], "at least 1"),
    ] {
        let o = agir(&[&["layout", "MiniGrid-Empty-5x5-v0"][..], &args[..]].concat());
        assert!(!o.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    let o = agir(&[
        "layout",
        "MiniGrid-Empty-5x5-v0",
        "--seed",
        "18446744073709551614",
        "--count",
        "2",
    ]);
    assert!(o.status.success());
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().count(), 2);
}

#[test]
fn render_writes_png_and_gif_and_refuses_other_formats() {
    let png = tmp("level.png");
    let o = agir(&[
        "render",
        "MiniGrid-DoorKey-8x8-v0",
        "--seed",
        "1",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
    let gif = tmp("episode.gif");
    let o = agir(&[
        "render",
        "LavaGapS7-v0",
        "--steps",
        "5",
        "--out",
        gif.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    assert!(std::fs::read(&gif).unwrap().starts_with(b"GIF89a"));
    let o = agir(&[
        "render",
        "LavaGapS7-v0",
        "--out",
        tmp("x.bmp").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains(".png"));
}

#[test]
fn bench_json_lines_have_the_contract_fields() {
    let o = agir(&[
        "bench",
        "envs",
        "--env",
        "DoorKey-8x8-v0",
        "--seconds",
        "0.05",
        "--json",
    ]);
    assert!(o.status.success());
    let out = stdout(&o);
    let modes: Vec<String> = out
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            assert_eq!(v["env"], "MiniGrid-DoorKey-8x8-v0");
            assert!(v["steps_per_sec"].as_f64().unwrap() > 0.0);
            assert!(v["resets_per_sec"].as_f64().is_some());
            v["mode"].as_str().unwrap().to_string()
        })
        .collect();
    assert_eq!(modes, ["single", "vec16"]);
}

#[test]
fn play_refuses_a_non_terminal() {
    for id in ["DoorKey-8x8-v0", "fetch-attr"] {
        let o = agir(&["play", id]);
        assert!(!o.status.success(), "{id}");
        assert!(
            String::from_utf8_lossy(&o.stderr).contains("interactive terminal"),
            "{id}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

#[test]
fn train_writes_a_run_that_eval_reads_back() {
    let dir = tmp("run");
    let _ = std::fs::remove_dir_all(&dir);
    let o = agir(&[
        "train",
        "dqn-f-grid",
        "--set",
        "total_frames=600",
        "--set",
        "learning_starts=300",
        "--set",
        "eval_episodes=2",
        "--set",
        "log_every=300",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "config.toml",
        "metrics.csv",
        "q.safetensors",
        "classifier.safetensors",
        "result.json",
    ] {
        assert!(dir.join(f).exists(), "{f} missing");
    }
    let csv = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    assert!(csv.starts_with(
        "global_step,frames,charts/episodic_return,charts/success_rate,charts/forbidden_actions"
    ));
    assert_eq!(csv.lines().count(), 3, "header and two rows");
    // TensorBoard sees the same scalars under the same tags.
    let events = std::fs::read(dir.join(agir_learn::tensorboard::EVENTS_FILE)).unwrap();
    let scalars = agir_learn::tensorboard::read_events(&events).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    assert!(scalars.iter().any(|s| s.tag == "charts/forbidden_actions"));
    assert!(scalars.iter().all(|s| header.contains(&s.tag.as_str())));
    assert_eq!(
        scalars.iter().map(|s| s.step).max(),
        Some(600),
        "the last row's global_step"
    );
    let o = agir(&["eval", dir.to_str().unwrap(), "--episodes", "2"]);
    let out = stdout(&o);
    assert!(
        o.status.success() && out.contains("success_rate") && out.contains("forbidden_per_episode"),
        "{out}"
    );
    let again = agir(&["train", "dqn-f-grid", "--out", dir.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&again.stderr).contains("already holds a run"));
    let bad = agir(&[
        "train",
        "dqn-f-grid",
        "--set",
        "gamma=2",
        "--out",
        tmp("bad").to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&bad.stderr).contains("gamma must be in [0, 1]"));
}

#[test]
fn conformance_textworld_replays_the_shipped_games() {
    let o = agir(&["conformance", "textworld"]);
    let out = stdout(&o);
    assert!(o.status.success(), "{out}");
    assert_eq!(
        out.lines().filter(|l| l.starts_with("PASS")).count(),
        5,
        "{out}"
    );
    assert!(
        out.contains("PASS  g1 (60 steps, 17287 probes; text exact)"),
        "{out}"
    );
    assert_eq!(out.lines().last(), Some("5 passed, 0 failed"));
}

#[test]
fn conformance_textworld_fails_on_logic_differences_and_reports_bad_files() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../agir-text/conformance/textworld");
    let work = tmp("textworld");
    std::fs::create_dir_all(&work).unwrap();
    std::fs::copy(dir.join("g1.game.json"), work.join("g1.game.json")).unwrap();
    let trace = std::fs::read_to_string(dir.join("g1.trace.jsonl")).unwrap();
    // Step 10's facts say the player did not move; its feedback has a typo.
    let altered: Vec<String> = trace
        .lines()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
            if v["step"] == 10 {
                v["facts"][0] = serde_json::json!("at(P, r_1)");
                v["feedback"] = serde_json::json!("-= Spare Rooom =-");
            }
            v.to_string()
        })
        .collect();
    std::fs::write(work.join("g1.trace.jsonl"), altered.join("\n")).unwrap();
    std::fs::write(work.join("bad.game.json"), "{\"hello\": 1}").unwrap();
    std::fs::write(work.join("bad.trace.jsonl"), "{}").unwrap();
    let not_trace = tmp("notes.txt");
    std::fs::write(&not_trace, "hello").unwrap();
    let good = dir.join("g2.trace.jsonl");
    let o = agir(&[
        "conformance",
        "textworld",
        good.to_str().unwrap(),
        work.to_str().unwrap(),
        not_trace.to_str().unwrap(),
        "/nonexistent/g9.game.json",
    ]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    let lines: Vec<&str> = out.lines().collect();
    assert!(
        lines[0].starts_with("PASS") && lines[0].contains("g2.game.json"),
        "{out}"
    );
    assert!(
        lines[1].starts_with("ERROR") && lines[1].contains("not a tw-make game JSON"),
        "{out}"
    );
    assert!(
        lines[2].starts_with("FAIL")
            && lines[2].contains("logic differences: facts 1")
            && lines[2].contains("text differences: feedback 1"),
        "{out}"
    );
    assert!(
        lines
            .iter()
            .any(|l| l.contains("facts at step 10 (go south)")),
        "{out}"
    );
    assert!(
        out.contains("ERROR") && out.contains("notes.txt: not a TextWorld game or trace"),
        "{out}"
    );
    assert!(
        out.contains("ERROR /nonexistent/g9.game.json: cannot read"),
        "{out}"
    );
    assert_eq!(lines.last(), Some(&"1 passed, 4 failed"));
}

#[test]
fn repro_dowham_runs_resumes_and_feeds_the_exploration_analyses() {
    let out = tmp("repro-dowham");
    let _ = std::fs::remove_dir_all(&out);
    let o = out.to_str().unwrap();
    let small = [
        "--set",
        "unroll_length=20",
        "--set",
        "batch_size=8",
        "--set",
        "envs_per_actor=8",
        "--set",
        "network.width=32",
        "--set",
        "actors=0",
    ];
    let mut args = vec![
        "repro",
        "dowham",
        "--env",
        "MiniGrid-DoorKey-5x5-v0",
        "--methods",
        "dowham,count",
        "--seeds",
        "1",
        "--frames",
        "3200",
        "--rewardless",
        "--out",
        o,
    ];
    args.extend(small);
    // DoorKey-5x5 episodes last 250 steps: 400 steps per environment finish some.
    let first = agir(&args);
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["experiment"], "dowham");
    assert_eq!(summary["frames_per_seed"], 3200);
    for m in ["dowham", "count"] {
        let metrics = &summary["methods"][m]["metrics"];
        for k in [
            "final_return",
            "frames_to_threshold",
            "reached_threshold",
            "task_solved_share",
            "policy_lag",
            "plateau_return",
            "frames_to_half_plateau",
            "frames_to_90pct_plateau",
        ] {
            assert!(metrics[k]["mean"].is_number(), "{m} {k}: {metrics}");
        }
        // Rewardless: no return, so no threshold is reached.
        assert_eq!(metrics["final_return"]["mean"], 0.0);
        assert_eq!(metrics["reached_threshold"]["mean"], 0.0);
    }
    assert!(out.join("learning-curves.png").is_file());
    // Run again: the finished runs are only re-read, the summary is the same.
    let again = agir(&args);
    assert!(again.status.success());
    let summary2: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["methods"], summary2["methods"]);
    // Another config into the same directory is refused, not mixed in.
    let mut other = args.clone();
    other.extend(["--set", "entropy_cost=0.5"]);
    let refused = agir(&other);
    assert_eq!(refused.status.code(), Some(2));
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(err.contains("holds a different run"), "{err}");

    // The finished runs' records archive without their checkpoints, and an experiment
    // directory of archived runs reads them back: the same summary, nothing retrained.
    let kept = tmp("repro-dowham-archive");
    let _ = std::fs::remove_dir_all(&kept);
    let mut archive = args.clone();
    archive.extend(["--archive", kept.to_str().unwrap()]);
    let a = agir(&archive);
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    assert!(
        stdout(&a).contains("count seed 0: archived to"),
        "{}",
        stdout(&a)
    );
    for m in ["dowham", "count"] {
        let d = kept.join(m).join("seed0");
        for f in [
            "config.toml",
            "metrics.csv",
            "exploration.json",
            "archived.json",
        ] {
            assert!(d.join(f).is_file(), "{m}: {f}");
        }
        assert!(!d.join("checkpoint").exists(), "{m}: no checkpoint kept");
    }
    let mut from_archive = args.clone();
    let at = from_archive.iter().position(|a| *a == "--out").unwrap();
    from_archive[at + 1] = kept.to_str().unwrap();
    let back = agir(&from_archive);
    assert!(
        back.status.success(),
        "{}",
        String::from_utf8_lossy(&back.stderr)
    );
    assert!(String::from_utf8_lossy(&back.stderr).contains("archived run"));
    let summary3: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(kept.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["methods"], summary3["methods"]);
    assert!(!kept
        .join("dowham")
        .join("seed0")
        .join("checkpoint")
        .exists());
    // Without a checkpoint an archived run cannot be extended; it says so.
    let mut longer = from_archive.clone();
    let f = longer.iter().position(|a| *a == "--frames").unwrap();
    longer[f + 1] = "6400";
    let refused = agir(&longer);
    assert!(!refused.status.success());
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(err.contains("archived run of 3200 frames"), "{err}");
    let _ = std::fs::remove_dir_all(&kept);

    // An analysis never writes into a run or an experiment directory.
    let run = out.join("dowham").join("seed0");
    let record = std::fs::read(run.join("exploration.json")).unwrap();
    for into in [&run, &out] {
        let o2 = agir(&["analyse", "exploration", o, "--out", into.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o2.stderr);
        assert!(err.contains("holds a run or an experiment"), "{err}");
    }
    assert_eq!(std::fs::read(run.join("exploration.json")).unwrap(), record);

    let analysis = tmp("repro-dowham-analysis");
    let a = analysis.to_str().unwrap();
    let ex = agir(&["analyse", "exploration", o, "--out", a]);
    assert!(
        ex.status.success(),
        "{}",
        String::from_utf8_lossy(&ex.stderr)
    );
    for f in ["heatmaps.png", "actions.png"] {
        assert!(analysis.join(f).is_file(), "{f}");
    }
    let lines: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(analysis.join("exploration.json")).unwrap())
            .unwrap();
    assert_eq!(lines.as_array().unwrap().len(), 2);
    for l in lines.as_array().unwrap() {
        assert!(l["episodes"].as_u64().unwrap() > 0, "{l}");
        let uses: u64 = l["action_uses"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap())
            .sum();
        assert!(uses >= 3200, "{l}");
    }
    let fp = agir(&["analyse", "forced-path", o, "--seed", "3", "--out", a]);
    assert!(
        fp.status.success(),
        "{}",
        String::from_utf8_lossy(&fp.stderr)
    );
    let path: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(analysis.join("forced-path.json")).unwrap())
            .unwrap();
    let steps = path["actions"].as_array().unwrap().len();
    assert!(steps > 3, "{path}");
    for b in path["bonus"].as_array().unwrap() {
        assert_eq!(b["scaled_bonus"].as_array().unwrap().len(), steps);
    }
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(&analysis);
}

#[test]
fn repro_dowham_rejects_unknown_methods_and_environments() {
    let o = agir(&["repro", "dowham", "--methods", "dowham,icm"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("unknown method `icm`"), "{err}");
    let o = agir(&["repro", "dowham", "--env", "MiniGrid-Nope-v0"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--env") && err.contains("unknown environment"),
        "{err}"
    );
    // Refused options leave nothing behind (the default --out is runs/repro).
    assert!(!std::path::Path::new("runs/repro").exists());
    let o = agir(&["analyse", "exploration", "/nonexistent-run"]);
    assert_eq!(o.status.code(), Some(2));
    let o = agir(&["repro", "dqn-f-grid", "--frames", "10"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn presets_lists_every_shipped_preset_with_its_algorithm() {
    let out = stdout(&agir(&["presets"]));
    assert_eq!(
        out.lines().count(),
        agir_lab::presets::PRESETS.len(),
        "{out}"
    );
    for (name, algo) in [
        ("dqn-f-grid", "dqn"),
        ("impala-dowham", "impala"),
        ("ppo-dowham", "ppo"),
    ] {
        let line = out.lines().find(|l| l.starts_with(name)).unwrap();
        assert!(line.contains(algo), "{line}");
    }
}

#[test]
fn impala_and_ppo_presets_train_and_impala_runs_evaluate() {
    let dir = tmp("train-impala");
    let o = agir(&[
        "train",
        "impala-dowham",
        "--set",
        "env=\"MiniGrid-Empty-5x5-v0\"",
        "--set",
        "total_frames=640",
        "--set",
        "unroll_length=20",
        "--set",
        "batch_size=4",
        "--set",
        "envs_per_actor=4",
        "--set",
        "actors=0",
        "--set",
        "network.width=32",
        "--set",
        "log_every=320",
        "--set",
        "checkpoint_every=320",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = stdout(&o);
    assert!(
        out.contains("algorithm impala") && out.contains("frames 640"),
        "{out}"
    );
    let result = std::fs::read_to_string(dir.join("result.json")).unwrap();
    assert!(result.contains("\"algorithm\": \"impala\""), "{result}");
    let o = agir(&["eval", dir.to_str().unwrap(), "--episodes", "3"]);
    let out = stdout(&o);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        out.contains("episodes 3") && out.contains("success_rate"),
        "{out}"
    );
    let o = agir(&["eval", dir.to_str().unwrap(), "--episodes", "0"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("--episodes must be at least 1"));

    let dir = tmp("train-ppo");
    let o = agir(&[
        "train",
        "ppo-dowham",
        "--set",
        "env=\"MiniGrid-Empty-5x5-v0\"",
        "--set",
        "total_frames=256",
        "--set",
        "num_envs=4",
        "--set",
        "num_steps=32",
        "--set",
        "num_minibatches=2",
        "--set",
        "network.width=32",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout(&o).contains("algorithm ppo"));
    let o = agir(&["eval", dir.to_str().unwrap(), "--episodes", "2"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout(&o).contains("episodes 2"), "{}", stdout(&o));
    let o = agir(&["train", "impala-none", "--set", "env=\"MiniGrid-Nope\""]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("unknown environment") && err.contains("closest"),
        "{err}"
    );
}

#[test]
fn repro_dowham_status_reads_progress_and_writes_nothing() {
    let out = tmp("status-exp");
    let _ = std::fs::remove_dir_all(&out);
    let run = out.join("count").join("seed1");
    std::fs::create_dir_all(&run).unwrap();
    std::fs::write(
        run.join("metrics.csv"),
        "frames,charts/episodic_return,charts/SPS\n20000,0.125,4000\n",
    )
    .unwrap();
    let o = agir(&[
        "repro",
        "dowham",
        "--methods",
        "dowham,count",
        "--seeds",
        "2",
        "--frames",
        "40000",
        "--out",
        out.to_str().unwrap(),
        "--status",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = stdout(&o);
    assert!(
        s.contains("0 of 4 runs done, 1 under way, 3 not started"),
        "{s}"
    );
    // 20k + 3 x 40k frames left at 4,000 frames/s.
    assert!(s.contains("about 35s left at 4000 frames/s"), "{s}");
    assert!(s.contains("20,000/40,000") && s.contains("0.125"), "{s}");
    // Nothing written: no lock, no other run directory.
    assert!(!out.join(".agir.lock").exists());
    assert!(!out.join("dowham").exists());
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn render_draws_fetch_attr_rooms_with_their_mission() {
    let png = tmp("fetch.png");
    let o = agir(&[
        "render",
        "fetch-attr",
        "--seed",
        "3",
        "--out",
        png.to_str().unwrap(),
        "--tile",
        "8",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = stdout(&o);
    assert!(s.contains("mission: ") && s.contains("(96x96)"), "{s}");
    assert!(std::fs::metadata(&png).unwrap().len() > 100);
    let gif = tmp("fetch.gif");
    let o = agir(&[
        "render",
        "MiniGrid-FetchAttr-6x6-N6-v0",
        "--out",
        gif.to_str().unwrap(),
        "--steps",
        "10",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let _ = std::fs::remove_file(png);
    let _ = std::fs::remove_file(gif);
}

#[test]
fn repro_higher_generator_writes_its_summary_and_refuses_bad_sizes() {
    let out = tmp("higher-generator");
    let _ = std::fs::remove_dir_all(&out);
    let o = agir(&[
        "repro",
        "higher-generator",
        "--pairs",
        "10,30",
        "--seeds",
        "1",
        "--steps",
        "5",
        "--test-pairs",
        "20",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["experiment"], "higher-generator");
    for m in ["seen", "unseen"] {
        for k in ["accuracy_at_10", "accuracy_at_30"] {
            let v = &summary["methods"][m]["metrics"][k]["mean"];
            assert!(
                v.as_f64().is_some_and(|a| (0.0..=1.0).contains(&a)),
                "{m} {k}: {v}"
            );
        }
    }
    assert!(out.join("fig-4.3-generator.png").is_file());
    assert!(out.join("fig-4.7.png").is_file());
    let unseen = &summary["methods"]["unseen"]["metrics"];
    let fidelity = unseen["fidelity_at_30"]["mean"].as_f64().unwrap();
    assert!((0.0..=4.0).contains(&fidelity), "{fidelity}");
    for m in [
        "ngram_generated",
        "ngram_randomized_truth",
        "ngram_random_attributes",
    ] {
        for n in 1..=4 {
            let v = summary["methods"][m]["metrics"][format!("ngram_{n}")]["mean"].as_f64();
            assert!(
                v.is_some_and(|v| (0.0..=1.0).contains(&v)),
                "{m} {n}: {v:?}"
            );
        }
    }
    // The randomized truth keeps every attribute word (only the clause may change): it bounds
    // random attributes from above.
    let uni = |m: &str| {
        summary["methods"][m]["metrics"]["ngram_1"]["mean"]
            .as_f64()
            .unwrap()
    };
    assert!(
        uni("ngram_randomized_truth") > uni("ngram_random_attributes"),
        "{} vs {}",
        uni("ngram_randomized_truth"),
        uni("ngram_random_attributes")
    );
    let table = std::fs::read_to_string(out.join("table-4.2.md")).unwrap();
    assert_eq!(table.matches("\n| 10 |").count(), 2, "{table}");
    for (args, want) in [
        (vec!["--pairs", "30,10"], "must increase"),
        (vec!["--pairs", "0"], "at least 1"),
        (vec!["--steps", "0"], "--steps"),
    ] {
        let mut a = vec!["repro", "higher-generator", "--out", "/nonexistent/hg"];
        a.extend(args);
        let o = agir(&a);
        assert!(!o.status.success());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(want), "{err}");
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn repro_higher_smoke_writes_summary_and_figures_then_reads_finished_runs_back() {
    let out = tmp("repro-higher");
    let _ = std::fs::remove_dir_all(&out);
    let args = [
        "repro",
        "higher",
        "--methods",
        "dqn,her,higher,noisy:0.5",
        "--seeds",
        "1",
        "--frames",
        "800",
        // Acting at random throughout: successes early enough to train the generator.
        "--set",
        "eps_end=1.0",
        "--out",
        out.to_str().unwrap(),
    ];
    let o = agir(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["experiment"], "higher");
    assert_eq!(summary["frames_per_seed"], 800);
    for m in ["dqn", "her", "higher", "noisy_0_5"] {
        let metrics = &summary["methods"][m]["metrics"];
        for k in [
            "success_rate",
            "success_rate_held_out",
            "frames_to_30pct",
            "replay_relabelled",
        ] {
            assert!(metrics[k]["mean"].as_f64().is_some(), "{m} {k}: {metrics}");
        }
    }
    assert!(summary["methods"]["higher"]["metrics"]["generator_accuracy"]["mean"].is_number());
    assert_eq!(
        summary["methods"]["dqn"]["metrics"]["replay_relabelled"]["mean"],
        0.0
    );
    for f in ["fig-4.4.png", "fig-4.3.png", "fig-4.6.png"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    // Run again: every run is read back, nothing trains.
    let o = agir(&args);
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.matches("already trained").count(), 4, "{err}");
    for (methods, want) in [
        ("her,oracle", "unknown method `oracle`"),
        ("noisy:2", "probability in [0, 1]"),
        ("higher:soon", "higher:K"),
        ("her,her", "twice"),
    ] {
        let o = agir(&[
            "repro",
            "higher",
            "--methods",
            methods,
            "--out",
            "/nonexistent/h",
        ]);
        assert!(!o.status.success());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(want), "{methods}: {err}");
    }
    let _ = std::fs::remove_dir_all(&out);
}

fn speech_fixture(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../agir-speech/tests/fixtures")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

#[test]
fn speech_mfcc_json_prints_one_row_of_20_per_frame() {
    let reference = {
        let file = std::fs::File::open(speech_fixture("mfcc-reference.json.gz")).unwrap();
        let mut text = String::new();
        flate2::read::GzDecoder::new(file)
            .read_to_string(&mut text)
            .unwrap();
        serde_json::from_str::<serde_json::Value>(&text).unwrap()
    };
    for (file, cmn, key) in [
        ("voice16k.sph", false, "mfcc"),
        ("voice16k.wav", true, "cmn300"),
    ] {
        let path = speech_fixture(file);
        let mut args = vec!["speech", "mfcc", path.as_str(), "--json"];
        if cmn {
            args.push("--cmn");
        }
        let o = agir(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
        let frames = v["frames"].as_array().unwrap();
        let want = reference["values"]["voice16k"][key].as_array().unwrap();
        assert_eq!(frames.len(), want.len());
        for (row, want_row) in frames.iter().zip(want) {
            let row = row.as_array().unwrap();
            assert_eq!(row.len(), 20);
            for (a, b) in row.iter().zip(want_row.as_array().unwrap()) {
                let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
                assert!((a - b).abs() < 1e-9 * b.abs().max(1.0), "{a} vs {b}");
            }
        }
    }
}

#[test]
fn speech_mfcc_names_a_bad_file() {
    let bad = tmp("not-audio.wav");
    std::fs::write(&bad, b"hello").unwrap();
    let o = agir(&["speech", "mfcc", bad.to_str().unwrap(), "--json"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("not-audio.wav") && err.contains("RIFF"),
        "{err}"
    );
}

#[test]
fn repro_refuses_sets_of_what_it_sets_for_each_run() {
    for (exp, set, needle) in [
        ("dowham", "seed=3", "use --seeds instead"),
        (
            "dowham",
            "env=\"MiniGrid-Empty-5x5-v0\"",
            "use --env instead",
        ),
        ("higher", "method=\"her\"", "use --methods instead"),
    ] {
        let out = tmp(&format!("repro-owned-{exp}"));
        let o = agir(&[
            "repro",
            exp,
            "--scale",
            "smoke",
            "--set",
            set,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(!o.status.success(), "{exp} {set}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle), "{exp} {set}: {err}");
    }
}

#[test]
fn repro_isr_refuses_bad_options_clearly() {
    for (args, needle) in [
        (vec!["repro", "isr", "--encoder", "xvector"], "mfcc-lda"),
        (vec!["repro", "isr", "--scale", "huge"], "smoke and paper"),
        (
            vec!["repro", "isr", "--corpus", "/nonexistent/timit"],
            "no such directory",
        ),
    ] {
        let o = agir(&args);
        assert!(!o.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}
