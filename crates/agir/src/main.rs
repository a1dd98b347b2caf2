//! # agir: the command line of the agir toolkit
//!
//! Composes the environment crates into commands: list environments, replay conformance traces,
//! export generated layouts, render and play levels, benchmark stepping. It holds no environment
//! or algorithm logic of its own.

mod commands;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};

/// agir: action-centric reinforcement learning.
#[derive(Parser)]
#[command(name = "agir", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// List every environment id (MiniGrid levels, ForbiddenRooms, text games) with its
    /// spaces, parameters and description.
    Envs,
    /// List the shipped presets (`agir train NAME`), one line each: name, algorithm, what it is.
    Presets,
    /// Replay conformance traces recorded from the reference implementations.
    Conformance {
        #[command(subcommand)]
        suite: Suite,
    },
    /// Print the initial state of generated levels, one JSON object per line, in the shape of a
    /// conformance trace episode's `initial` object.
    Layout {
        /// Environment id, e.g. MiniGrid-KeyCorridorS4R3-v0.
        env: String,
        /// Seed of the first level.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Number of levels (seeds S, S+1, ...).
        #[arg(long, default_value_t = 1)]
        count: u64,
    },
    /// Draw a level as a PNG, or an episode as an animated GIF (when --out ends in .gif).
    Render {
        /// Environment id.
        env: String,
        /// Level seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Policy that acts before (PNG) or during (GIF) the picture.
        #[arg(long, value_enum, default_value_t = Policy::Random)]
        policy: Policy,
        /// Steps to take: the PNG shows the state after them; the GIF shows all of them
        /// (default 0 for a PNG, 64 for a GIF).
        #[arg(long)]
        steps: Option<u32>,
        /// Output file (.png or .gif).
        #[arg(long)]
        out: PathBuf,
        /// Tile size in pixels.
        #[arg(long, default_value_t = 32)]
        tile: usize,
    },
    /// Play a level in the terminal with the keyboard, or a text game: `agir play text
    /// GAME.json`.
    Play {
        /// Environment id, or `text` for a text game.
        env: String,
        /// The game file (TextWorld's game JSON) after `text`.
        game: Option<PathBuf>,
        /// Level seed (each reset takes the next one).
        #[arg(long, default_value_t = 0)]
        seed: u64,
    },
    /// Train one run of any algorithm (DQN / DQN-F, IMPALA, PPO) from a preset into a run
    /// directory; the preset's `algorithm` key says which.
    Train {
        /// A TOML preset (e.g. experiments/dqn-f-grid.toml) or a shipped preset's name
        /// (`agir presets` lists them).
        preset: PathBuf,
        /// Run seed (overrides the preset's).
        #[arg(long)]
        seed: Option<u64>,
        /// Override a config value, e.g. --set total_frames=20000 --set frontier.weight=3.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Run directory (default runs/PRESET-seedN).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Continue the run in --out from its last checkpoint (same config and seed): the
        /// resumed run follows the trajectory of an uninterrupted one (an AMIGo run restarts
        /// its episodes: its teacher's goals cannot be replayed).
        #[arg(long)]
        resume: bool,
    },
    /// Evaluate a run's checkpoint: DQN greedily (success rate, forbidden actions per
    /// episode), IMPALA and PPO by sampling their policy (return, success rate).
    Eval {
        /// The run directory.
        run: PathBuf,
        /// Episodes.
        #[arg(long, default_value_t = 100)]
        episodes: u64,
    },
    /// Reproduce an experiment of the thesis with several seeds.
    Repro {
        #[command(subcommand)]
        experiment: Experiment,
    },
    /// Analyse training runs.
    Analyse {
        #[command(subcommand)]
        what: AnalyseWhat,
    },
    /// Benchmarks.
    Bench {
        #[command(subcommand)]
        what: BenchWhat,
    },
    /// ISR's speech data: the front end (`mfcc`) and the synthetic corpus (`corpus`).
    Speech {
        #[command(subcommand)]
        what: commands::speech::SpeechWhat,
    },
}

/// The options every experiment takes.
#[derive(clap::Args)]
struct ReproCommon {
    /// smoke (minutes: the presets' [scale.smoke] tables) or paper (the authors' budget).
    #[arg(long, default_value = "smoke")]
    scale: String,
    /// Seeds 0..N per method.
    #[arg(long, default_value_t = 2)]
    seeds: u64,
    /// Output directory.
    #[arg(long, default_value = "runs/repro")]
    out: PathBuf,
    /// Runs trained at the same time.
    #[arg(long, default_value_t = 1)]
    jobs: usize,
}

#[derive(Subcommand)]
enum Experiment {
    /// DQN vs DQN-F on ForbiddenRooms (thesis Fig. 2.8 and 2.10).
    DqnFGrid {
        #[command(flatten)]
        common: ReproCommon,
    },
    /// DQN vs DQN-F on a generated text game (thesis Fig. 2.9).
    DqnFText {
        #[command(flatten)]
        common: ReproCommon,
    },
    /// IMPALA with each intrinsic reward on one environment (thesis Fig. 3.7); runs resume
    /// from their checkpoints when the command is run again.
    Dowham {
        #[command(flatten)]
        common: ReproCommon,
        /// The environment id.
        #[arg(long, default_value = agir_lab::experiments::dowham::DEFAULT_ENV)]
        env: String,
        /// The methods, comma-separated.
        #[arg(long, default_value = agir_lab::experiments::dowham::DEFAULT_METHODS)]
        methods: String,
        /// Frames per run (default: the scale's; smoke 40000, paper the reference budget of
        /// the environment: MultiRoom-N7-S4 10M, N12-S10 30M, KeyCorridorS3R3 20M, S4R3 30M,
        /// ObstructedMaze-2Dlh 40M, others 10M).
        #[arg(long)]
        frames: Option<u64>,
        /// Train without the extrinsic reward (thesis 3.6.2).
        #[arg(long)]
        rewardless: bool,
        /// Override a config value of every run, e.g. --set network.width=256.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Print where the experiment in --out stands (frames done per run, last return,
        /// time left) and exit: it trains nothing and touches no file, so it can be run while
        /// the experiment trains. Give the options the experiment was started with.
        #[arg(long)]
        status: bool,
        /// Copy the record of every finished run (config.toml, metrics.csv,
        /// exploration.json; not the checkpoint) to DIR/METHOD/seedS and exit: a few kB per
        /// run to keep beside the results. An experiment directory holding archived runs
        /// reads them back instead of training them.
        #[arg(long, value_name = "DIR", conflicts_with = "status")]
        archive: Option<std::path::PathBuf>,
    },
    /// HIGhER on FetchAttr (thesis Fig. 4.3-4.6): goal-conditioned DQN with each relabelling
    /// method, the same seeds; runs resume from their checkpoints when the command is run
    /// again. Scales: smoke (a minute), cpu (about an hour per run), paper (5M steps).
    Higher {
        #[command(flatten)]
        common: ReproCommon,
        /// The methods, comma-separated: dqn, her, noisy:P (P in [0, 1]), higher, higher:K
        /// (switched on after K positive trajectories), reward.
        #[arg(long, default_value = agir_lab::experiments::higher::DEFAULT_METHODS)]
        methods: String,
        /// Environment steps per run (default: the scale's).
        #[arg(long)]
        frames: Option<u64>,
        /// Override a config value of every run, e.g. --set fusion="gated_attention".
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
    /// HIGhER's instruction generator offline (thesis Fig. 4.3, bottom): trained on growing
    /// numbers of pairs collected by a scripted agent, scored on seen and held-out objects.
    HigherGenerator {
        /// Dataset sizes, increasing, comma-separated.
        #[arg(
            long,
            default_value = "200,500,1000,2000,5000,10000",
            value_delimiter = ','
        )]
        pairs: Vec<usize>,
        /// Seeds 0..N.
        #[arg(long, default_value_t = 2)]
        seeds: u64,
        /// Adam steps (batch 128, lr 3e-4) per dataset size.
        #[arg(long, default_value_t = 3000)]
        steps: usize,
        /// Pairs in each test set (seen and unseen objects).
        #[arg(long, default_value_t = 500)]
        test_pairs: usize,
        /// Output directory.
        #[arg(long, default_value = "runs/higher-generator")]
        out: PathBuf,
    },
    /// Interactive speaker recognition (thesis Fig. 5.4-5.5): the guesser, the PPO enquirer
    /// and the baselines (random, heuristic, fixed best) on a TIMIT-layout corpus, or on the
    /// synthetic corpus generated with espeak-ng into OUT/corpus.
    Isr {
        /// A TIMIT-layout corpus (default: generate the synthetic one into OUT/corpus).
        #[arg(long)]
        corpus: Option<PathBuf>,
        /// The speaker encoder: mfcc-lda (MFCC statistics + LDA, no weights) or ge2e (the
        /// pretrained GE2E d-vector + LDA; fetch its weights once with `python3
        /// scripts/speech/fetch_ge2e.py`).
        #[arg(long, default_value = "mfcc-lda")]
        encoder: String,
        /// smoke (80 speakers, LDA to 32, short trainings: minutes) or paper (630 speakers,
        /// LDA to 128, the thesis' budgets).
        #[arg(long, default_value = "smoke")]
        scale: String,
        /// Seeds 0..N.
        #[arg(long, default_value_t = 1)]
        seeds: u64,
        /// Output directory.
        #[arg(long, default_value = "runs/isr")]
        out: PathBuf,
    },
}

#[derive(Subcommand)]
enum Suite {
    /// Replay MiniGrid traces (files or folders of *.json.gz); with none, the shipped traces.
    Minigrid {
        /// Trace files or folders.
        files: Vec<PathBuf>,
    },
    /// Replay TextWorld traces: folders of `*.game.json` with their `.trace.jsonl` (and
    /// `.probes.json.gz`) beside them, or game / trace files; with none, the shipped traces.
    Textworld {
        /// Folders, `X.game.json` or `X.trace.jsonl` files.
        files: Vec<PathBuf>,
    },
}

/// The experiment a `repro` subcommand asks for.
fn experiment_of(e: Experiment, command: String) -> commands::repro::Request {
    use agir_lab::experiments::dqn_f::{DqnF, Setting};
    let dqn_f = |setting, c: ReproCommon| {
        let exp = DqnF {
            setting,
            scale: c.scale,
            seeds: c.seeds,
            out: c.out,
            command: command.clone(),
        };
        commands::repro::Request::DqnF(exp, c.jobs)
    };
    match e {
        Experiment::Isr {
            corpus,
            encoder,
            scale,
            seeds,
            out,
        } => commands::repro::Request::Isr {
            exp: agir_lab::experiments::isr::Isr {
                corpus,
                scale: agir_lab::experiments::isr::IsrScale::Smoke,
                encoder: agir_speech::EncoderConfig::default(),
                seeds,
                out,
                command: command.clone(),
            },
            scale,
            encoder,
        },
        Experiment::HigherGenerator {
            pairs,
            seeds,
            steps,
            test_pairs,
            out,
        } => commands::repro::Request::HigherGenerator(
            agir_lab::experiments::higher_generator::HigherGenerator {
                pairs,
                seeds,
                steps,
                test_pairs,
                out,
                command: command.clone(),
            },
        ),
        Experiment::Higher {
            common,
            methods,
            frames,
            sets,
        } => commands::repro::Request::Higher(
            agir_lab::experiments::higher::Higher {
                methods: methods
                    .split(',')
                    .map(|m| m.trim().to_string())
                    .filter(|m| !m.is_empty())
                    .collect(),
                scale: common.scale,
                seeds: common.seeds,
                frames,
                sets,
                out: common.out,
                command: command.clone(),
            },
            common.jobs,
        ),
        Experiment::DqnFGrid { common } => dqn_f(Setting::Grid, common),
        Experiment::DqnFText { common } => dqn_f(Setting::Text, common),
        Experiment::Dowham {
            common,
            env,
            methods,
            frames,
            rewardless,
            sets,
            status,
            archive,
        } => commands::repro::Request::Dowham {
            methods,
            jobs: common.jobs,
            status,
            archive,
            exp: agir_lab::experiments::dowham::Dowham {
                env,
                methods: Vec::new(),
                scale: common.scale,
                seeds: common.seeds,
                frames,
                rewardless,
                sets,
                out: common.out,
                command: command.clone(),
            },
        },
    }
}

#[derive(Subcommand)]
enum AnalyseWhat {
    /// What IMPALA runs explored: state-visitation heatmaps over the full grid, per-action
    /// uses U(a) and effective uses I(a), and the share of episodes that solved the task (in a
    /// rewardless run: would have collected the extrinsic reward).
    Exploration {
        /// Run directories, or directories holding them (an `agir repro dowham` output).
        runs: Vec<PathBuf>,
        /// Where the figures and exploration.json go.
        #[arg(long, default_value = "runs/analysis")]
        out: PathBuf,
    },
    /// The bonus each run's trained intrinsic reward pays along one scripted trajectory
    /// (thesis Fig. 3.10): to the nearest object, pick it up, drop it, pick it up, to the
    /// nearest door, open it, walk through.
    ForcedPath {
        /// Run directories (of one environment), or directories holding them.
        runs: Vec<PathBuf>,
        /// Level seed of the scripted trajectory.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Where forced-path.png and forced-path.json go.
        #[arg(long, default_value = "runs/analysis")]
        out: PathBuf,
    },
}

#[derive(Subcommand)]
enum BenchWhat {
    /// Steps per second of environments with a random policy, observations every step and
    /// resets included, for one environment and for a vector of 16 on one thread.
    Envs {
        /// Restrict to these ids (repeatable); default MultiRoom-N7-S4, KeyCorridorS4R3,
        /// ObstructedMaze-2Dlh, DoorKey-8x8.
        #[arg(long = "env")]
        envs: Vec<String>,
        /// Seconds of measurement per environment and mode.
        #[arg(long, default_value_t = 3.0)]
        seconds: f64,
        /// One JSON object per line instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Training throughput of the DQN-F preset on DoorKey-8x8 with 3 stacked frames.
    Dqn {
        /// Frames of the run (learning starts after 1000).
        #[arg(long, default_value_t = 20_000)]
        frames: u64,
        /// CPU threads of the backend.
        #[arg(long, default_value_t = 1)]
        threads: usize,
        /// One JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Steps per second of a text game (random verb-object commands) as an environment with
    /// token observations and as a game producing its texts.
    Text {
        /// A TextWorld game JSON (default: the generated 3-room, 7-object, length-4 game).
        game: Option<PathBuf>,
        /// Seconds of measurement per mode.
        #[arg(long, default_value_t = 3.0)]
        seconds: f64,
        /// One JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// IMPALA training throughput on MultiRoom-N7-S4 (no intrinsic reward): frames/s end to
    /// end, the learner step, and where the time goes.
    Impala {
        /// Frames of the run.
        #[arg(long, default_value_t = 200_000)]
        frames: u64,
        /// CPU threads of the backend's pool.
        #[arg(long, default_value_t = 2)]
        threads: usize,
        /// Network width (default 128; the papers' 1024).
        #[arg(long, default_value_t = 128)]
        width: usize,
        /// Actor threads (0: actor and learner in turn on one thread).
        #[arg(long, default_value_t = 1)]
        actors: usize,
        /// One JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Mean reset (level generation) time of every registered environment.
    Resets {
        /// Restrict to these ids (repeatable).
        #[arg(long = "env")]
        envs: Vec<String>,
        /// Resets per environment.
        #[arg(long, default_value_t = 200)]
        count: u32,
        /// One JSON object per line instead of a table.
        #[arg(long)]
        json: bool,
    },
}

/// A policy for `render`.
#[derive(Clone, Copy, ValueEnum)]
enum Policy {
    /// Uniformly random actions, seeded by the level seed.
    Random,
}

fn main() -> ExitCode {
    // A closed pipe (`agir layout ... | head`) ends the process as for any Unix tool.
    #[cfg(unix)]
    // SAFETY: setting a signal disposition to its default before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Envs => commands::envs::run(),
        Command::Presets => commands::train::presets_cmd(),
        Command::Conformance {
            suite: Suite::Minigrid { files },
        } => commands::conformance::minigrid(&files),
        Command::Conformance {
            suite: Suite::Textworld { files },
        } => commands::conformance::textworld(&files),
        Command::Layout { env, seed, count } => commands::layout::run(&env, seed, count),
        Command::Render {
            env,
            seed,
            policy: Policy::Random,
            steps,
            out,
            tile,
        } => commands::render::run(&env, seed, steps, &out, tile),
        Command::Play { env, game, seed } => match (env.as_str(), game) {
            ("text", Some(game)) => commands::play_text::run(&game),
            ("text", None) => Err(anyhow::anyhow!(
                "agir play text takes a game file: agir play text GAME.json"
            )),
            (_, Some(extra)) => Err(anyhow::anyhow!(
                "unexpected argument `{}`: grid levels take only an id (and --seed)",
                extra.display()
            )),
            (id, None) => commands::play::run(id, seed),
        },
        Command::Train {
            preset,
            seed,
            sets,
            out,
            resume,
        } => commands::train::train_cmd(&preset, seed, &sets, out, resume),
        Command::Eval { run, episodes } => commands::train::eval_cmd(&run, episodes),
        Command::Repro { experiment } => {
            let command = std::env::args().collect::<Vec<_>>().join(" ");
            commands::repro::run(experiment_of(experiment, command))
        }
        Command::Analyse {
            what: AnalyseWhat::Exploration { runs, out },
        } => commands::analyse::exploration(&runs, &out),
        Command::Analyse {
            what: AnalyseWhat::ForcedPath { runs, seed, out },
        } => commands::analyse::forced_path(&runs, &out, seed),
        Command::Bench {
            what:
                BenchWhat::Envs {
                    envs,
                    seconds,
                    json,
                },
        } => commands::bench::envs(&envs, seconds, json),
        Command::Bench {
            what:
                BenchWhat::Impala {
                    frames,
                    threads,
                    width,
                    actors,
                    json,
                },
        } => commands::bench::impala(frames, threads, width, actors, json),
        Command::Bench {
            what: BenchWhat::Resets { envs, count, json },
        } => commands::bench::resets(&envs, count, json),
        Command::Bench {
            what:
                BenchWhat::Text {
                    game,
                    seconds,
                    json,
                },
        } => commands::bench_text::run(game.as_deref(), seconds, json),
        Command::Bench {
            what:
                BenchWhat::Dqn {
                    frames,
                    threads,
                    json,
                },
        } => commands::bench::dqn(frames, threads, json),
        Command::Speech { what } => commands::speech::run(what),
    };
    match result {
        Ok(code) => code,
        Err(e) => fail(e),
    }
}

/// Prints an error and returns the usage-error exit code.
fn fail(e: anyhow::Error) -> ExitCode {
    // The chain of causes, each said once: many errors already quote their source in their
    // own message ("cannot read PATH: No such file"), which `{:#}` would repeat.
    let mut message = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if !message.contains(&text) {
            if !message.is_empty() {
                message.push_str(": ");
            }
            message.push_str(&text);
        }
    }
    eprintln!("error: {message}");
    ExitCode::from(2)
}
