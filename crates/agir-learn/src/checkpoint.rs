//! Model checkpoints as safetensors, written atomically (burn-store builds the file beside the
//! target and renames it into place).

use std::path::{Path, PathBuf};

use burn::module::Module;
use burn::optim::ModuleOptimizer;
use burn_store::{ModuleSnapshot, SafetensorsStore};

/// Why a checkpoint (or a file of a run: a config, a dataset) could not be written or read.
/// Each message names the file and, where a user can act, what to do.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// The system refused to read, write, create, list or move a file.
    // The system's error is part of the message, not a `source`: a chain printer would repeat
    // it.
    #[error("cannot {action} {}: {cause}", .path.display())]
    Io {
        /// What was being done (`read`, `write`, `create`, `list`, `move`).
        action: &'static str,
        /// The file or directory.
        path: PathBuf,
        /// What the system said.
        cause: std::io::Error,
    },
    /// A file is there but its content is not what was written (bad JSON, a truncated file).
    #[error("corrupt {}: {reason}", .path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What the parser said.
        reason: String,
    },
    /// No checkpoint where one was expected.
    #[error("no checkpoint at {}", .path.display())]
    Missing {
        /// Where it was looked for.
        path: PathBuf,
    },
    /// burn could not save or load a module's parameters or an optimiser's state (a file of
    /// another architecture, a disk error).
    #[error("cannot {action} {what}: {reason}")]
    Model {
        /// `save` or `load`.
        action: &'static str,
        /// The module or file.
        what: String,
        /// What burn said.
        reason: String,
    },
    /// A checkpoint file whose checksum differs from its manifest's.
    #[error(
        "the checkpoint file {} is corrupt (its checksum differs from {}): remove {} to \
         restart the run from the beginning",
        .dir.join(.file).display(), .dir.join(CHECKSUMS).display(), .dir.display()
    )]
    Checksum {
        /// The checkpoint directory.
        dir: PathBuf,
        /// The file.
        file: String,
    },
    /// A checkpoint without a file its manifest lists.
    #[error(
        "the checkpoint {} lacks {file}, which its manifest lists: remove it to restart the run \
         from the beginning",
        .dir.display()
    )]
    Incomplete {
        /// The checkpoint directory.
        dir: PathBuf,
        /// The missing file.
        file: String,
    },
    /// A checkpoint that does not fit the run restoring it (another shape, another number of
    /// environments): the message says which and what to do.
    #[error("{0}")]
    Mismatch(String),
}

impl CheckpointError {
    /// The system's error `cause` while doing `action` on `path`.
    pub fn io(action: &'static str, path: &Path, cause: std::io::Error) -> CheckpointError {
        CheckpointError::Io {
            action,
            path: path.to_path_buf(),
            cause,
        }
    }

    /// `path` holds something that does not parse.
    pub fn corrupt(path: &Path, reason: impl std::fmt::Display) -> CheckpointError {
        CheckpointError::Corrupt {
            path: path.to_path_buf(),
            reason: reason.to_string(),
        }
    }

    /// burn failed to `action` (save or load) `what`.
    pub fn model(
        action: &'static str,
        what: impl std::fmt::Display,
        reason: impl std::fmt::Debug,
    ) -> CheckpointError {
        CheckpointError::Model {
            action,
            what: what.to_string(),
            reason: format!("{reason:?}"),
        }
    }
}

/// Saves a module's parameters to `path` (safetensors).
pub fn save_module<M: Module>(module: &M, path: &Path) -> Result<(), CheckpointError> {
    let mut store = SafetensorsStore::from_file(path).overwrite(true);
    module
        .save_into(&mut store)
        .map_err(|e| CheckpointError::Model {
            action: "save",
            what: path.display().to_string(),
            reason: e.to_string(),
        })
}

/// Loads parameters saved by [`save_module`] into `module` (same architecture).
pub fn load_module<M: Module>(module: &mut M, path: &Path) -> Result<(), CheckpointError> {
    if !path.exists() {
        return Err(CheckpointError::Missing {
            path: path.to_path_buf(),
        });
    }
    let mut store = SafetensorsStore::from_file(path);
    module
        .load_from(&mut store)
        .map(|_| ())
        .map_err(|e| CheckpointError::Model {
            action: "load",
            what: path.display().to_string(),
            reason: e.to_string(),
        })
}

/// A training state that a checkpoint holds: everything needed to continue a run exactly
/// (networks as training records, optimiser moments, replay, counters, random streams).
///
/// Every algorithm's state implements it the same way, so a train loop checkpoints with one
/// call inside [`write_dir_atomic`] and resumes with one after [`verify_dir`]. The parts of a
/// state (an intrinsic reward inside IMPALA's learner, the instruction generator beside
/// HIGhER's agent) are `Checkpoint`s too and write their own files into the same directory,
/// under names of their own.
pub trait Checkpoint {
    /// Writes the state's files into `dir`, created if missing.
    fn save_checkpoint(&self, dir: &Path) -> Result<(), CheckpointError>;

    /// Restores what [`Checkpoint::save_checkpoint`] wrote into a value built from the same
    /// config.
    fn load_checkpoint(&mut self, dir: &Path) -> Result<(), CheckpointError>;
}

/// Saves a training module as the burnpack record `name.bpk` in `dir` (records keep the
/// parameter ids an optimiser's state is keyed by; [`save_module`] is the exported model).
pub fn save_record<M: Module>(module: &M, dir: &Path, name: &str) -> Result<(), CheckpointError> {
    module
        .clone()
        .save_file(dir.join(format!("{name}.bpk")))
        .map_err(|e| CheckpointError::model("save", dir.join(format!("{name}.bpk")).display(), e))
}

/// Loads the record [`save_record`] wrote into `module` (same architecture).
pub fn load_record<M: Module>(module: M, dir: &Path, name: &str) -> Result<M, CheckpointError> {
    module
        .try_load_file(dir.join(format!("{name}.bpk")))
        .map_err(|e| CheckpointError::model("load", dir.join(format!("{name}.bpk")).display(), e))
}

/// Saves a training module and its optimiser as `name.bpk` and `name_optim.bin` in `dir`.
pub fn save_trained<M: Module>(
    module: &M,
    optim: &ModuleOptimizer,
    dir: &std::path::Path,
    name: &str,
) -> Result<(), CheckpointError> {
    std::fs::create_dir_all(dir).map_err(|e| CheckpointError::io("create", dir, e))?;
    save_record(module, dir, name)?;
    optim
        .save(dir.join(format!("{name}_optim.bin")))
        .map_err(|e| CheckpointError::model("save", format!("the {name} optimiser"), e))
}

/// Loads what [`save_trained`] wrote into `module` and `optim`.
pub fn load_trained<M: Module>(
    module: &mut M,
    optim: &mut ModuleOptimizer,
    dir: &std::path::Path,
    name: &str,
) -> Result<(), CheckpointError> {
    *module = load_record(module.clone(), dir, name)?;
    // A placeholder while the optimiser's state is read into the one given.
    let placeholder =
        crate::optim::OptimizerConfig::default().build(0.0, crate::optim::ClipMode::Global);
    let old = std::mem::replace(optim, placeholder);
    *optim = old
        .load(dir.join(format!("{name}_optim.bin")))
        .map_err(|e| CheckpointError::model("load", format!("the {name} optimiser"), e))?;
    Ok(())
}

/// Writes `value` as JSON to `path` atomically ([`crate::atomic::write_atomic`]).
pub fn write_json<S: serde::Serialize + ?Sized>(
    path: &Path,
    value: &S,
) -> Result<(), CheckpointError> {
    let json = serde_json::to_string(value).map_err(|e| CheckpointError::corrupt(path, e))?;
    crate::atomic::write_atomic(path, json.as_bytes())
        .map_err(|e| CheckpointError::io("write", path, e))
}

/// [`write_json`], indented for a reader (result files).
pub fn write_json_pretty<S: serde::Serialize + ?Sized>(
    path: &Path,
    value: &S,
) -> Result<(), CheckpointError> {
    let json =
        serde_json::to_string_pretty(value).map_err(|e| CheckpointError::corrupt(path, e))?;
    write_file(path, json.as_bytes())
}

/// Reads JSON written by [`write_json`], saying which file is missing or corrupt.
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, CheckpointError> {
    let text = std::fs::read_to_string(path).map_err(|e| CheckpointError::io("read", path, e))?;
    serde_json::from_str(&text).map_err(|e| CheckpointError::corrupt(path, e))
}

/// Writes `value` as gzip-compressed JSON to `path` atomically (replay buffers, datasets).
pub fn write_json_gz<S: serde::Serialize + ?Sized>(
    path: &Path,
    value: &S,
) -> Result<(), CheckpointError> {
    use std::io::Write;
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    serde_json::to_writer(&mut gz, value).map_err(|e| CheckpointError::corrupt(path, e))?;
    gz.flush()
        .map_err(|e| CheckpointError::io("compress", path, e))?;
    let bytes = gz
        .finish()
        .map_err(|e| CheckpointError::io("compress", path, e))?;
    write_file(path, &bytes)
}

/// Writes `bytes` to `path` atomically ([`crate::atomic::write_atomic`]), naming the file in
/// the error.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), CheckpointError> {
    crate::atomic::write_atomic(path, bytes).map_err(|e| CheckpointError::io("write", path, e))
}

/// Reads what [`write_json_gz`] wrote, saying which file is missing or corrupt.
pub fn read_json_gz<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, CheckpointError> {
    let file = std::fs::File::open(path).map_err(|e| CheckpointError::io("read", path, e))?;
    serde_json::from_reader(std::io::BufReader::new(flate2::read::GzDecoder::new(file)))
        .map_err(|e| CheckpointError::corrupt(path, e))
}

/// Writes a checkpoint directory atomically: `fill` writes the files into a fresh sibling
/// directory, `loop_state` goes beside them as `loop.json`, then the new directory is swapped into
/// place, so that a crash leaves either the old checkpoint or the new one, never a mix.
pub fn write_dir_atomic<S: serde::Serialize>(
    dir: &Path,
    loop_state: &S,
    fill: impl FnOnce(&Path) -> Result<(), CheckpointError>,
) -> Result<(), CheckpointError> {
    let tmp = dir.with_extension("tmp");
    let old = dir.with_extension("old");
    let _ = std::fs::remove_dir_all(&tmp);
    fill(&tmp)?;
    write_json(&tmp.join("loop.json"), loop_state)?;
    write_json(&tmp.join(CHECKSUMS), &checksums(&tmp)?)?;
    let _ = std::fs::remove_dir_all(&old);
    if dir.exists() {
        std::fs::rename(dir, &old).map_err(|e| CheckpointError::io("move", dir, e))?;
    }
    std::fs::rename(&tmp, dir).map_err(|e| CheckpointError::io("move", &tmp, e))?;
    let _ = std::fs::remove_dir_all(&old);
    Ok(())
}

/// The manifest of a checkpoint directory: the CRC-32C of every file in it.
pub const CHECKSUMS: &str = "checksums.json";

/// The CRC-32C of every file of `dir` but the manifest, by file name.
fn checksums(dir: &Path) -> Result<std::collections::BTreeMap<String, u32>, CheckpointError> {
    let entries = std::fs::read_dir(dir).map_err(|e| CheckpointError::io("list", dir, e))?;
    let mut sums = std::collections::BTreeMap::new();
    for entry in entries {
        let path = entry
            .map_err(|e| CheckpointError::io("list", dir, e))?
            .path();
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default();
        if name == CHECKSUMS || !path.is_file() {
            continue;
        }
        let bytes = std::fs::read(&path).map_err(|e| CheckpointError::io("read", &path, e))?;
        sums.insert(name.to_string(), crc32c::crc32c(&bytes));
    }
    Ok(sums)
}

/// Checks every file of a checkpoint directory against its manifest, so that a corrupt or
/// truncated file is reported instead of loaded. Checkpoints written before manifests existed
/// have none and are accepted as they are.
pub fn verify_dir(dir: &Path) -> Result<(), CheckpointError> {
    let manifest = dir.join(CHECKSUMS);
    if !manifest.exists() {
        return Ok(());
    }
    let want: std::collections::BTreeMap<String, u32> = read_json(&manifest)?;
    let got = checksums(dir)?;
    for (name, sum) in &want {
        match got.get(name) {
            Some(s) if s == sum => {}
            Some(_) => {
                return Err(CheckpointError::Checksum {
                    dir: dir.to_path_buf(),
                    file: name.clone(),
                })
            }
            None => {
                return Err(CheckpointError::Incomplete {
                    dir: dir.to_path_buf(),
                    file: name.clone(),
                })
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flipped_bit_in_a_checkpoint_file_is_caught() {
        let dir = std::env::temp_dir()
            .join(format!("agir-ckpt-{}", std::process::id()))
            .join("checkpoint");
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.parent().unwrap()).unwrap();
        write_dir_atomic(&dir, &serde_json::json!({"frame": 3}), |tmp| {
            std::fs::create_dir_all(tmp).map_err(|e| CheckpointError::io("create", tmp, e))?;
            let q = tmp.join("q.safetensors");
            std::fs::write(&q, [7u8; 64]).map_err(|e| CheckpointError::io("write", &q, e))
        })
        .unwrap();
        verify_dir(&dir).unwrap();
        let path = dir.join("q.safetensors");
        let mut bytes = std::fs::read(&path).unwrap();
        bytes[10] ^= 0x10;
        std::fs::write(&path, &bytes).unwrap();
        let e = verify_dir(&dir).unwrap_err().to_string();
        assert!(e.contains("q.safetensors") && e.contains("corrupt"), "{e}");
        std::fs::remove_file(&path).unwrap();
        assert!(verify_dir(&dir)
            .unwrap_err()
            .to_string()
            .contains("lacks q.safetensors"));
    }
}
