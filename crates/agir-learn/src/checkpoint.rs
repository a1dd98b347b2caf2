//! Model checkpoints as safetensors, written atomically (burn-store builds the file beside the
//! target and renames it into place).

use std::path::Path;

use burn::module::Module;
use burn_store::{ModuleSnapshot, SafetensorsStore};

/// Saves a module's parameters to `path` (safetensors).
pub fn save_module<M: Module>(module: &M, path: &Path) -> Result<(), String> {
    let mut store = SafetensorsStore::from_file(path).overwrite(true);
    module
        .save_into(&mut store)
        .map_err(|e| format!("cannot save {}: {e}", path.display()))
}

/// Loads parameters saved by [`save_module`] into `module` (same architecture).
pub fn load_module<M: Module>(module: &mut M, path: &Path) -> Result<(), String> {
    if !path.exists() {
        return Err(format!("no checkpoint at {}", path.display()));
    }
    let mut store = SafetensorsStore::from_file(path);
    module
        .load_from(&mut store)
        .map(|_| ())
        .map_err(|e| format!("cannot load {}: {e}", path.display()))
}

/// Writes `value` as JSON to `path` atomically ([`crate::atomic::write_atomic`]).
pub fn write_json<S: serde::Serialize + ?Sized>(path: &Path, value: &S) -> Result<(), String> {
    let json = serde_json::to_string(value).map_err(|e| e.to_string())?;
    crate::atomic::write_atomic(path, json.as_bytes())
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// Reads JSON written by [`write_json`], saying which file is missing or corrupt.
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("corrupt {}: {e}", path.display()))
}

/// Writes a checkpoint directory atomically: `fill` writes the files into a fresh sibling
/// directory, `loop_state` goes beside them as `loop.json`, then the new directory is swapped into
/// place, so that a crash leaves either the old checkpoint or the new one, never a mix.
pub fn write_dir_atomic<S: serde::Serialize>(
    dir: &Path,
    loop_state: &S,
    fill: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), String> {
    let tmp = dir.with_extension("tmp");
    let old = dir.with_extension("old");
    let _ = std::fs::remove_dir_all(&tmp);
    fill(&tmp)?;
    write_json(&tmp.join("loop.json"), loop_state)?;
    let _ = std::fs::remove_dir_all(&old);
    if dir.exists() {
        std::fs::rename(dir, &old).map_err(|e| format!("cannot move {}: {e}", dir.display()))?;
    }
    std::fs::rename(&tmp, dir).map_err(|e| format!("cannot move {}: {e}", tmp.display()))?;
    let _ = std::fs::remove_dir_all(&old);
    Ok(())
}
