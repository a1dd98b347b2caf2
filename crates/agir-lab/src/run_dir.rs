//! Run directories: a new run refuses a directory that already holds one, a resumed run must
//! have been started with the same config, a directory has one writer at a time
//! ([`DirLock`]); result files are written atomically.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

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

/// The name of the lock file of a run or experiment directory.
pub const LOCK_FILE: &str = ".agir.lock";

/// An advisory lock on a run or experiment directory, held by the process writing it: a second
/// writer is refused with the holder's pid before it touches any of the directory's files. The
/// lock goes with the process (the operating system releases it when the process ends, even by
/// a crash or SIGKILL), so a stale lock file never blocks anyone.
#[derive(Debug)]
pub struct DirLock {
    _file: File,
    path: PathBuf,
}

impl DirLock {
    /// Locks `dir` (created if needed) or says who holds it.
    pub fn acquire(dir: &Path) -> Result<DirLock, LabError> {
        std::fs::create_dir_all(dir).map_err(|e| LabError::io(dir, e))?;
        let path = dir.join(LOCK_FILE);
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(|e| LabError::io(&path, e))?;
        match file.try_lock() {
            Ok(()) => {
                let pid = std::process::id().to_string();
                file.set_len(0)
                    .and_then(|()| file.rewind())
                    .and_then(|()| file.write_all(pid.as_bytes()))
                    .map_err(|e| LabError::io(&path, e))?;
                Ok(DirLock { _file: file, path })
            }
            Err(TryLockError::WouldBlock) => {
                let mut holder = String::new();
                let _ = file.read_to_string(&mut holder);
                let holder = match holder.trim() {
                    "" => "another process".to_string(),
                    pid => format!("process {pid}"),
                };
                Err(LabError::RunDir(format!(
                    "{} is being written by {holder} (lock {}): wait for it to finish, or give \
                     another --out",
                    dir.display(),
                    path.display()
                )))
            }
            Err(TryLockError::Error(e)) => Err(LabError::io(&path, e)),
        }
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_writer_is_refused_with_the_holders_pid_until_the_first_ends() {
        let dir = std::env::temp_dir().join(format!("agir-lock-{}", std::process::id()));
        let first = DirLock::acquire(&dir).unwrap();
        let e = DirLock::acquire(&dir).unwrap_err().to_string();
        assert!(
            e.contains(&format!("process {}", std::process::id())) && e.contains("--out"),
            "{e}"
        );
        drop(first);
        let again = DirLock::acquire(&dir).unwrap();
        assert!(again.path().ends_with(LOCK_FILE));
    }
}
