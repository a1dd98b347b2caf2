//! Model checkpoints as safetensors, written atomically (burn-store builds the file beside the
//! target and renames it into place).

use std::path::Path;

use burn::module::Module;
use burn::optim::ModuleOptimizer;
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

/// Saves a training module and its optimiser as `name.bpk` and `name_optim.bin` in `dir`.
pub fn save_trained<M: Module>(
    module: &M,
    optim: &ModuleOptimizer,
    dir: &std::path::Path,
    name: &str,
) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    module
        .clone()
        .save_file(dir.join(format!("{name}.bpk")))
        .map_err(|e| format!("cannot save {name}: {e:?}"))?;
    optim
        .save(dir.join(format!("{name}_optim.bin")))
        .map_err(|e| format!("cannot save the {name} optimiser: {e:?}"))
}

/// Loads what [`save_trained`] wrote into `module` and `optim`.
pub fn load_trained<M: Module>(
    module: &mut M,
    optim: &mut ModuleOptimizer,
    dir: &std::path::Path,
    name: &str,
) -> Result<(), String> {
    *module = module
        .clone()
        .try_load_file(dir.join(format!("{name}.bpk")))
        .map_err(|e| format!("cannot load {name}: {e:?}"))?;
    // A placeholder while the optimiser's state is read into the one given.
    let placeholder =
        crate::optim::OptimizerConfig::default().build(0.0, crate::optim::ClipMode::Global);
    let old = std::mem::replace(optim, placeholder);
    *optim = old
        .load(dir.join(format!("{name}_optim.bin")))
        .map_err(|e| format!("cannot load the {name} optimiser: {e:?}"))?;
    Ok(())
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

/// Writes `value` as gzip-compressed JSON to `path` atomically (replay buffers, datasets).
pub fn write_json_gz<S: serde::Serialize + ?Sized>(path: &Path, value: &S) -> Result<(), String> {
    use std::io::Write;
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    serde_json::to_writer(&mut gz, value).map_err(|e| e.to_string())?;
    gz.flush().map_err(|e| e.to_string())?;
    let bytes = gz.finish().map_err(|e| e.to_string())?;
    crate::atomic::write_atomic_at(path, &bytes)
}

/// Reads what [`write_json_gz`] wrote, saying which file is missing or corrupt.
pub fn read_json_gz<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, String> {
    let file =
        std::fs::File::open(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    serde_json::from_reader(std::io::BufReader::new(flate2::read::GzDecoder::new(file)))
        .map_err(|e| format!("corrupt {}: {e}", path.display()))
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
    write_json(&tmp.join(CHECKSUMS), &checksums(&tmp)?)?;
    let _ = std::fs::remove_dir_all(&old);
    if dir.exists() {
        std::fs::rename(dir, &old).map_err(|e| format!("cannot move {}: {e}", dir.display()))?;
    }
    std::fs::rename(&tmp, dir).map_err(|e| format!("cannot move {}: {e}", tmp.display()))?;
    let _ = std::fs::remove_dir_all(&old);
    Ok(())
}

/// The manifest of a checkpoint directory: the CRC-32C of every file in it.
pub const CHECKSUMS: &str = "checksums.json";

/// The CRC-32C of every file of `dir` but the manifest, by file name.
fn checksums(dir: &Path) -> Result<std::collections::BTreeMap<String, u32>, String> {
    let entries =
        std::fs::read_dir(dir).map_err(|e| format!("cannot list {}: {e}", dir.display()))?;
    let mut sums = std::collections::BTreeMap::new();
    for entry in entries {
        let path = entry
            .map_err(|e| format!("cannot list {}: {e}", dir.display()))?
            .path();
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default();
        if name == CHECKSUMS || !path.is_file() {
            continue;
        }
        let bytes =
            std::fs::read(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        sums.insert(name.to_string(), crc32c::crc32c(&bytes));
    }
    Ok(sums)
}

/// Checks every file of a checkpoint directory against its manifest, so that a corrupt or
/// truncated file is reported instead of loaded. Checkpoints written before manifests existed
/// have none and are accepted as they are.
pub fn verify_dir(dir: &Path) -> Result<(), String> {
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
                return Err(format!(
                    "the checkpoint file {} is corrupt (its checksum differs from {}): \
                     remove {} to restart the run from the beginning",
                    dir.join(name).display(),
                    manifest.display(),
                    dir.display()
                ))
            }
            None => {
                return Err(format!(
                    "the checkpoint {} lacks {name}, which its manifest lists: remove it to \
                     restart the run from the beginning",
                    dir.display()
                ))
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
            std::fs::create_dir_all(tmp).map_err(|e| e.to_string())?;
            std::fs::write(tmp.join("q.safetensors"), [7u8; 64]).map_err(|e| e.to_string())
        })
        .unwrap();
        verify_dir(&dir).unwrap();
        let path = dir.join("q.safetensors");
        let mut bytes = std::fs::read(&path).unwrap();
        bytes[10] ^= 0x10;
        std::fs::write(&path, &bytes).unwrap();
        let e = verify_dir(&dir).unwrap_err();
        assert!(e.contains("q.safetensors") && e.contains("corrupt"), "{e}");
        std::fs::remove_file(&path).unwrap();
        assert!(verify_dir(&dir)
            .unwrap_err()
            .contains("lacks q.safetensors"));
    }
}
