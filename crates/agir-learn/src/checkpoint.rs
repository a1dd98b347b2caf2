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
