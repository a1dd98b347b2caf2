//! Replay of traces recorded from TextWorld 1.7.0 (the format of `conformance/textworld/`):
//! every trace line's command is stepped and every recorded field compared; for every recorded
//! state, each probe command is stepped on a copy of the session and its outcome compared.
//!
//! Logic fields (facts, admissible commands, score, reward, done, won, and the probes' score,
//! won and logic action) must be equal: any difference fails the replay. Text fields (feedback,
//! description, inventory), the policy and the counters are counted per field and shown.

use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::Deserialize;
use thiserror::Error;

use crate::error::GameError;
use crate::game::Game;
use crate::play::{Outcome, Session};

/// One line of a `.trace.jsonl`.
#[derive(Clone, Debug, Deserialize)]
pub struct TraceLine {
    /// 0 for the reset.
    pub step: usize,
    /// The command (none for the reset).
    pub command: Option<String>,
    /// reset | walkthrough | admissible | inadmissible_46 | inadmissible_2arg.
    #[serde(default)]
    pub kind: String,
    /// Clean feedback.
    pub feedback: String,
    /// `[score, turns]` of Inform's status line.
    pub i7_status_score_turns: [i64; 2],
    /// Score.
    pub score: i64,
    /// Score change.
    pub reward: i64,
    /// Intermediate reward.
    pub intermediate_reward: i64,
    /// Done flag.
    pub done: bool,
    /// Won flag.
    pub won: bool,
    /// Lost flag.
    pub lost: bool,
    /// Logic actions so far.
    pub moves: u32,
    /// Last logic action, as `rule(ids)`.
    pub last_action: Option<String>,
    /// Admissible commands.
    pub admissible_commands: Vec<String>,
    /// Winning policy.
    pub policy_commands: Vec<String>,
    /// `inventory` text.
    pub inventory: String,
    /// `look` text.
    pub description: String,
    /// Sorted facts.
    pub facts: Vec<String>,
}

/// One probe outcome: `[feedback string id, score delta, won (0/1), logic action or null]`.
pub type ProbeRow = (usize, i64, i64, Option<String>);

/// A `.probes.json.gz`: for every pre-step state, the outcome of each probe command.
#[derive(Clone, Debug, Deserialize)]
pub struct Probes {
    /// The commands probed in every state.
    pub probe_commands: Vec<String>,
    /// Feedback strings, referenced by id.
    pub strings: Vec<String>,
    /// `states[i][j]`: `[feedback id, score delta, won, logic action]` of command j from the
    /// state after trace line i.
    pub states: Vec<Vec<ProbeRow>>,
}

/// Why a conformance case could not be replayed.
#[derive(Debug, Error)]
pub enum TraceError {
    /// A file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The game file is bad.
    #[error("{path}: {source}")]
    Game {
        /// The file.
        path: String,
        /// The cause.
        source: GameError,
    },
    /// The trace file is not a TextWorld conformance trace.
    #[error("{path} is not a TextWorld conformance trace (line {line}: {why}); give the `.trace.jsonl` recorded by scripts/record-textworld-traces.sh")]
    NotATrace {
        /// The file.
        path: String,
        /// The 1-based line.
        line: usize,
        /// What is wrong.
        why: String,
    },
    /// The probe file is not a TextWorld probe file.
    #[error("{path} is not a TextWorld probe file ({why})")]
    NotProbes {
        /// The file.
        path: String,
        /// What is wrong.
        why: String,
    },
}

/// A game with its trace and (optionally) probes.
#[derive(Clone, Debug)]
pub struct Case {
    /// A display name (`g1`).
    pub name: String,
    /// The game.
    pub game: Arc<Game>,
    /// The trace lines, reset first.
    pub trace: Vec<TraceLine>,
    /// The probes.
    pub probes: Option<Probes>,
}

/// Parses a `.trace.jsonl`.
pub fn parse_trace(text: &str, path: &str) -> Result<Vec<TraceLine>, TraceError> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let l: TraceLine = serde_json::from_str(line).map_err(|e| TraceError::NotATrace {
            path: path.to_string(),
            line: i + 1,
            why: e.to_string(),
        })?;
        out.push(l);
    }
    if out.is_empty() {
        return Err(TraceError::NotATrace {
            path: path.to_string(),
            line: 1,
            why: "the file is empty".into(),
        });
    }
    if out[0].command.is_some() {
        return Err(TraceError::NotATrace {
            path: path.to_string(),
            line: 1,
            why: "the first line is not the reset".into(),
        });
    }
    Ok(out)
}

/// Parses a gzipped probe file.
pub fn parse_probes(gz: &[u8], path: &str) -> Result<Probes, TraceError> {
    let mut text = String::new();
    flate2::read::GzDecoder::new(gz)
        .read_to_string(&mut text)
        .map_err(|e| TraceError::NotProbes {
            path: path.to_string(),
            why: format!("not gzip JSON: {e}"),
        })?;
    let p: Probes = serde_json::from_str(&text).map_err(|e| TraceError::NotProbes {
        path: path.to_string(),
        why: e.to_string(),
    })?;
    if p.states.iter().any(|s| s.len() != p.probe_commands.len())
        || p.states.iter().flatten().any(|r| r.0 >= p.strings.len())
    {
        return Err(TraceError::NotProbes {
            path: path.to_string(),
            why: "rows do not match the probe commands or the string table".into(),
        });
    }
    Ok(p)
}

fn read(path: &Path) -> Result<Vec<u8>, TraceError> {
    std::fs::read(path).map_err(|source| TraceError::Io {
        path: path.display().to_string(),
        source,
    })
}

/// The trace and probe files beside a game file `X.game.json`.
pub fn companions(game: &Path) -> (PathBuf, PathBuf) {
    let s = game.to_string_lossy();
    let stem = s.strip_suffix(".game.json").unwrap_or(&s).to_string();
    (
        PathBuf::from(format!("{stem}.trace.jsonl")),
        PathBuf::from(format!("{stem}.probes.json.gz")),
    )
}

/// The games of a folder of traces: its `*.game.json` files, sorted.
pub fn games_in(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut games: Vec<PathBuf> = std::fs::read_dir(dir)?
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.to_string_lossy().ends_with(".game.json"))
        .collect();
    games.sort();
    Ok(games)
}

/// Loads a case from its game file (`X.game.json`), with `X.trace.jsonl` (or
/// `X.trace.jsonl.gz`) and, if present, `X.probes.json.gz` beside it.
pub fn load(game_path: &Path) -> Result<Case, TraceError> {
    let (trace_path, probe_path) = companions(game_path);
    let gtext = String::from_utf8_lossy(&read(game_path)?).into_owned();
    let game = Game::from_json_str(&gtext).map_err(|source| TraceError::Game {
        path: game_path.display().to_string(),
        source,
    })?;
    // `X.trace.jsonl`, or gzipped beside it as `X.trace.jsonl.gz`.
    let gz = PathBuf::from(format!("{}.gz", trace_path.display()));
    let ttext = if !trace_path.exists() && gz.exists() {
        let mut text = String::new();
        flate2::read::GzDecoder::new(&read(&gz)?[..])
            .read_to_string(&mut text)
            .map_err(|e| TraceError::Io {
                path: gz.display().to_string(),
                source: e,
            })?;
        text
    } else {
        String::from_utf8_lossy(&read(&trace_path)?).into_owned()
    };
    let trace = parse_trace(&ttext, &trace_path.display().to_string())?;
    let probes = if probe_path.exists() {
        Some(parse_probes(
            &read(&probe_path)?,
            &probe_path.display().to_string(),
        )?)
    } else {
        None
    };
    let name = game_path
        .file_name()
        .map(|n| {
            n.to_string_lossy()
                .trim_end_matches(".game.json")
                .to_string()
        })
        .unwrap_or_default();
    Ok(Case {
        name,
        game: Arc::new(game),
        trace,
        probes,
    })
}

/// The cases shipped in the crate (recorded from TextWorld 1.7.0, seeds 1-5).
pub fn shipped() -> Vec<(&'static str, &'static str, &'static str, &'static [u8])> {
    macro_rules! case {
        ($n:literal) => {
            (
                $n,
                include_str!(concat!("../conformance/textworld/", $n, ".game.json")),
                include_str!(concat!("../conformance/textworld/", $n, ".trace.jsonl")),
                include_bytes!(concat!("../conformance/textworld/", $n, ".probes.json.gz"))
                    .as_slice(),
            )
        };
    }
    vec![
        case!("g1"),
        case!("g2"),
        case!("g3"),
        case!("g4"),
        case!("g5"),
    ]
}

/// Builds a case from in-memory texts.
pub fn case_from(
    name: &str,
    game_json: &str,
    trace: &str,
    probes: Option<&[u8]>,
) -> Result<Case, TraceError> {
    let game = Game::from_json_str(game_json).map_err(|source| TraceError::Game {
        path: name.to_string(),
        source,
    })?;
    Ok(Case {
        name: name.to_string(),
        game: Arc::new(game),
        trace: parse_trace(trace, name)?,
        probes: probes.map(|p| parse_probes(p, name)).transpose()?,
    })
}

/// One difference.
#[derive(Clone, Debug)]
pub struct Diff {
    /// Where: `step 12 (take key)` or `probe 3 (take key)`.
    pub at: String,
    /// The field.
    pub field: &'static str,
    /// Recorded value.
    pub expected: String,
    /// The engine's value.
    pub got: String,
}

/// Differences of one field: how many, and the first few.
#[derive(Clone, Debug, Default)]
pub struct FieldDiffs {
    /// Number of differences.
    pub count: usize,
    /// The first few.
    pub examples: Vec<Diff>,
}

/// The result of replaying a case.
#[derive(Clone, Debug, Default)]
pub struct Report {
    /// Trace steps compared (reset included).
    pub steps: usize,
    /// Probe outcomes compared.
    pub probes: usize,
    /// Differences in logic fields, per field (any fails the case).
    pub logic: BTreeMap<&'static str, FieldDiffs>,
    /// Differences in text fields and counters, per field.
    pub text: BTreeMap<&'static str, FieldDiffs>,
}

impl Report {
    /// No logic difference.
    pub fn passed(&self) -> bool {
        self.logic.is_empty()
    }
    /// Number of logic differences.
    pub fn logic_count(&self) -> usize {
        self.logic.values().map(|d| d.count).sum()
    }
    /// Number of text differences.
    pub fn text_count(&self) -> usize {
        self.text.values().map(|d| d.count).sum()
    }
}

/// Fields whose differences fail a case: the state, what can be done, and the signals an agent
/// learns from (score, reward, the winning policy and the intermediate reward it gives).
const LOGIC: [&str; 12] = [
    "facts",
    "admissible_commands",
    "policy_commands",
    "intermediate_reward",
    "score",
    "reward",
    "done",
    "won",
    "lost",
    "probe score_delta",
    "probe won",
    "probe logic_action",
];

struct Recorder<'a> {
    report: &'a mut Report,
}

impl Recorder<'_> {
    fn cmp<T: PartialEq + std::fmt::Debug>(
        &mut self,
        at: &dyn Fn() -> String,
        field: &'static str,
        expected: &T,
        got: &T,
    ) {
        if expected == got {
            return;
        }
        let map = if LOGIC.contains(&field) {
            &mut self.report.logic
        } else {
            &mut self.report.text
        };
        let d = map.entry(field).or_default();
        d.count += 1;
        if d.examples.len()
            < std::env::var("AGIR_DIFFS")
                .ok()
                .and_then(|v| v.parse().ok())
                .unwrap_or(3)
        {
            d.examples.push(Diff {
                at: at(),
                field,
                expected: format!("{expected:?}"),
                got: format!("{got:?}"),
            });
        }
    }
}

fn compare_line(
    rec: &mut Recorder,
    s: &Session,
    line: &TraceLine,
    out: Option<&Outcome>,
    feedback: &str,
) {
    let at = || match &line.command {
        Some(c) => format!("step {} ({c})", line.step),
        None => "reset".to_string(),
    };
    let g = s.game();
    rec.cmp(&at, "facts", &line.facts, &s.facts());
    rec.cmp(
        &at,
        "admissible_commands",
        &line.admissible_commands,
        &s.admissible_commands(),
    );
    rec.cmp(&at, "score", &line.score, &s.score());
    // TextWorld's flags say whether this step's text ends the game (`*** The End ***` or
    // `*** You lost! ***` in it): false again for the steps after the end, which Inform answers
    // with its final question.
    let ended_here = out.is_some_and(|o| o.turn_taken);
    let (won, lost) = (s.won() && ended_here, s.lost() && ended_here);
    rec.cmp(&at, "won", &line.won, &won);
    rec.cmp(&at, "done", &line.done, &(won || lost));
    rec.cmp(&at, "lost", &line.lost, &lost);
    if let Some(o) = out {
        rec.cmp(&at, "reward", &line.reward, &o.reward);
        rec.cmp(
            &at,
            "intermediate_reward",
            &line.intermediate_reward,
            &(o.intermediate_reward as i64),
        );
    }
    rec.cmp(&at, "feedback", &line.feedback.as_str(), &feedback);
    rec.cmp(&at, "description", &line.description, &s.description());
    rec.cmp(&at, "inventory", &line.inventory, &s.inventory());
    rec.cmp(
        &at,
        "policy_commands",
        &line.policy_commands,
        &s.policy_commands(),
    );
    rec.cmp(&at, "moves", &line.moves, &s.moves());
    rec.cmp(
        &at,
        "last_action",
        &line.last_action,
        &s.last_action().map(|a| g.action_string(&a)),
    );
    // On the winning turn the status line is not redrawn, so it still shows the turn before.
    if !s.won() || out.map(|o| !o.won).unwrap_or(false) {
        rec.cmp(
            &at,
            "status turns",
            &line.i7_status_score_turns[1],
            &(s.turns() as i64),
        );
    }
}

/// Replays a case.
pub fn replay(case: &Case) -> Report {
    let mut report = Report::default();
    let mut rec = Recorder {
        report: &mut report,
    };
    let mut s = Session::new(case.game.clone());
    let opening = s.reset();
    compare_line(&mut rec, &s, &case.trace[0], None, &opening);
    let mut steps = 1;
    let mut probes = 0;
    for (i, line) in case.trace.iter().enumerate().skip(1) {
        if let Some(p) = &case.probes {
            if let Some(rows) = p.states.get(i - 1) {
                for (cmd, row) in p.probe_commands.iter().zip(rows) {
                    let mut c = s.clone();
                    let o = c.step(cmd);
                    let at = || format!("probe state {} ({cmd})", i - 1);
                    rec.cmp(
                        &at,
                        "probe feedback",
                        &p.strings[row.0].as_str(),
                        &o.feedback.as_str(),
                    );
                    // The recorder read the score off Inform's status line, which is not redrawn
                    // on the winning turn: a winning probe records a delta of 0.
                    let status_delta = if o.won { 0 } else { o.reward };
                    rec.cmp(&at, "probe score_delta", &row.1, &status_delta);
                    rec.cmp(&at, "probe won", &(row.2 != 0), &o.won);
                    let la = o.logic_action.map(|a| case.game.action_string(&a));
                    rec.cmp(&at, "probe logic_action", &row.3, &la);
                    probes += 1;
                }
            }
        }
        let cmd = line.command.clone().unwrap_or_default();
        let o = s.step(&cmd);
        compare_line(&mut rec, &s, line, Some(&o), &o.feedback);
        steps += 1;
    }
    report.steps = steps;
    report.probes = probes;
    report
}
