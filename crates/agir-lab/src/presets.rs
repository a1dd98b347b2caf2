//! The shipped presets and the overrides applied to them.
//!
//! A preset is a TOML file of `experiments/` whose `algorithm` key names the algorithm that
//! reads the rest (`dqn`, `impala`, `ppo`). The files are embedded in the binary, so `agir
//! train dqn-f-grid` works from any directory; a path to a TOML file works too.

use std::path::Path;

use crate::error::LabError;

/// A shipped preset.
#[derive(Clone, Copy, Debug)]
pub struct Preset {
    /// Its name (the file stem), e.g. `dqn-f-grid`.
    pub name: &'static str,
    /// The file's text.
    pub text: &'static str,
}

impl Preset {
    /// The first line of the file's opening comment.
    pub fn description(&self) -> &'static str {
        self.text
            .lines()
            .find_map(|l| l.strip_prefix('#'))
            .map_or("", str::trim)
    }
}

macro_rules! preset {
    ($name:literal) => {
        Preset {
            name: $name,
            text: include_str!(concat!("../../../experiments/", $name, ".toml")),
        }
    };
}

/// Every shipped preset, in `agir presets` order.
pub const PRESETS: [Preset; 11] = [
    preset!("dqn-grid"),
    preset!("dqn-f-grid"),
    preset!("dqn-text"),
    preset!("dqn-f-text"),
    preset!("impala-none"),
    preset!("impala-dowham"),
    preset!("impala-count"),
    preset!("impala-rnd"),
    preset!("impala-ride"),
    preset!("impala-amigo"),
    preset!("ppo-dowham"),
];

/// The shipped preset `name`.
pub fn shipped(name: &str) -> Option<&'static Preset> {
    PRESETS.iter().find(|p| p.name == name)
}

/// Reads a preset file, or a shipped preset by name; returns its name (the file stem) and
/// text.
pub fn read(path: &Path) -> Result<(String, String), LabError> {
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("run")
        .to_string();
    match std::fs::read_to_string(path) {
        Ok(text) => Ok((stem, text)),
        Err(e) if e.kind() != std::io::ErrorKind::NotFound || path.exists() => {
            Err(LabError::io(path, e))
        }
        Err(_) => shipped(&stem)
            .filter(|_| path.extension().is_none() || path.parent() == Some(Path::new("")))
            .map(|p| (stem.clone(), p.text.to_string()))
            .ok_or_else(|| {
                LabError::Preset(format!(
                    "cannot read {}: give a TOML file or a shipped preset ({}; `agir presets` \
                     lists them)",
                    path.display(),
                    PRESETS.map(|p| p.name).join(", ")
                ))
            }),
    }
}

/// Applies `key=value` overrides (dotted keys for tables, values in TOML syntax, bare words as
/// strings) to a TOML document and returns the document.
pub fn apply_sets(text: &str, sets: &[String]) -> Result<String, LabError> {
    let mut doc: toml::Table = toml::from_str(text)
        .map_err(|e| LabError::Preset(format!("the config is not valid TOML: {e}")))?;
    for s in sets {
        let Some((key, value)) = s.split_once('=') else {
            return Err(LabError::Preset(format!(
                "--set takes key=value, got `{s}`"
            )));
        };
        let value: toml::Value = toml::from_str::<toml::Table>(&format!("v = {value}"))
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| toml::Value::String(value.to_string()));
        let mut table = &mut doc;
        let parts: Vec<&str> = key.trim().split('.').collect();
        for p in &parts[..parts.len() - 1] {
            table = table
                .entry(p.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                .as_table_mut()
                .ok_or_else(|| LabError::Preset(format!("--set {key}: `{p}` is not a table")))?;
        }
        table.insert(parts[parts.len() - 1].to_string(), value);
    }
    toml::to_string(&doc).map_err(|e| LabError::Preset(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_names_its_algorithm_and_says_what_it_is() {
        for p in PRESETS {
            assert!(!p.description().is_empty(), "{}", p.name);
            let table: toml::Table = toml::from_str(p.text).unwrap();
            let algo = table["algorithm"].as_str().unwrap();
            assert!(
                ["dqn", "impala", "ppo"].contains(&algo),
                "{}: {algo}",
                p.name
            );
        }
    }

    #[test]
    fn sets_reach_nested_tables_and_bad_ones_say_why() {
        let t = apply_sets("a = 1\n[b]\nc = 2\n", &["b.c=3".into(), "d=word".into()]).unwrap();
        let t: toml::Table = toml::from_str(&t).unwrap();
        assert_eq!(t["b"]["c"].as_integer(), Some(3));
        assert_eq!(t["d"].as_str(), Some("word"));
        let e = apply_sets("a = 1", &["a.b=2".into()]).unwrap_err();
        assert!(e.to_string().contains("not a table"), "{e}");
        let e = apply_sets("a = 1", &["nothing".into()]).unwrap_err();
        assert!(e.to_string().contains("key=value"), "{e}");
    }

    #[test]
    fn names_and_paths() {
        let (name, text) = read(Path::new("dqn-f-grid")).unwrap();
        assert_eq!(name, "dqn-f-grid");
        assert!(text.contains("[frontier]"));
        let e = read(Path::new("no-such-preset")).unwrap_err().to_string();
        assert!(
            e.contains("agir presets") && e.contains("impala-dowham"),
            "{e}"
        );
    }
}
