//! Run directories: a new run refuses a directory that already holds one, a resumed run must
//! have been started with the same config; result files are written atomically.

use std::path::Path;

use crate::error::LabError;

/// Writes `bytes` to `path` atomically (a temporary file beside it, then a rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), LabError> {
    agir_learn::atomic::write_atomic(path, bytes).map_err(|e| LabError::io(path, e))
}

/// Writes `value` as pretty JSON to `path`, atomically.
pub fn write_json(path: &Path, value: &serde_json::Value) -> Result<(), LabError> {
    let text = serde_json::to_string_pretty(value).map_err(|e| LabError::Run(e.to_string()))?;
    write_atomic(path, text.as_bytes())
}

/// What a run directory holds before training starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Start {
    /// A new run: the directory was empty or absent and now holds the config.
    Fresh,
    /// A resumed run with a checkpoint to continue from.
    Resume,
    /// `--resume` on a run that stopped before its first checkpoint: it starts over.
    Restart,
}

/// Prepares `dir` for a run whose resolved config is `config` (TOML). `same(saved)` says
/// whether a saved config is the same run; `checkpoint` names the file whose presence means a
/// checkpoint exists.
pub fn prepare(
    dir: &Path,
    config: &str,
    resume: bool,
    same: impl Fn(&str) -> Result<bool, LabError>,
    checkpoint: &str,
) -> Result<Start, LabError> {
    let saved_path = dir.join("config.toml");
    if resume {
        let saved = std::fs::read_to_string(&saved_path).map_err(|_| {
            LabError::RunDir(format!(
                "--resume: {} holds no run (no config.toml); train it first without --resume",
                dir.display()
            ))
        })?;
        if !same(&saved)? {
            return Err(LabError::RunDir(format!(
                "--resume: the config differs from the one {} was started with; resume with \
                 the same preset, --seed and --set values",
                dir.display()
            )));
        }
        if dir.join("checkpoint").join(checkpoint).exists() {
            return Ok(Start::Resume);
        }
        eprintln!(
            "no checkpoint in {} yet: starting from the beginning",
            dir.display()
        );
        let _ = std::fs::remove_file(dir.join("metrics.csv"));
        return Ok(Start::Restart);
    }
    if dir.join("metrics.csv").exists() {
        return Err(LabError::RunDir(format!(
            "{} already holds a run: give another --out, --resume it, or remove it",
            dir.display()
        )));
    }
    std::fs::create_dir_all(dir).map_err(|e| LabError::io(dir, e))?;
    write_atomic(&saved_path, config.as_bytes())?;
    Ok(Start::Fresh)
}
