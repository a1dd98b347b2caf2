//! The shipped presets and the overrides applied to them.
//!
//! A preset is a TOML file of `experiments/` whose `algorithm` key names the algorithm that
//! reads the rest (`dqn`, `impala`, `ppo`). The files are embedded in the binary, so `agir
//! train dqn-f-grid` works from any directory; a path to a TOML file works too.
//!
//! Presets are data in layers, resolved on the TOML tree before any config reads them:
//!
//! 1. `extends = "base.toml"`: the base preset (a shipped one by name, or a file beside the
//!    preset), overlaid key by key: tables merge, values of the overlay win;
//! 2. `[scale.NAME]`: the overrides of a scale (`agir repro ... --scale smoke`), applied only
//!    when that scale is asked for (`agir train` uses the preset as it is: the paper's values);
//! 3. `--set key=value`: the user's overrides, last.

use std::path::{Path, PathBuf};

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
pub const PRESETS: [Preset; 13] = [
    preset!("dqn-grid"),
    preset!("dqn-grid-authors"),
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
    preset!("higher"),
];

/// The shipped preset `name`.
pub fn shipped(name: &str) -> Option<&'static Preset> {
    PRESETS.iter().find(|p| p.name == name)
}

/// Reads a preset file, or a shipped preset by name, with its `extends` chain resolved;
/// returns its name (the file stem) and the resolved TOML.
pub fn read(path: &Path) -> Result<(String, String), LabError> {
    let (stem, text) = read_raw(path)?;
    let origin = path
        .exists()
        .then(|| path.parent().unwrap_or(Path::new(".")));
    let table = resolve(&text, origin, 0).map_err(|e| name_syntax_error(e, path))?;
    Ok((stem, to_text(&table)?))
}

/// A TOML syntax error of the preset file `file`, saying which file it is in.
fn name_syntax_error(e: LabError, file: &Path) -> LabError {
    match e {
        LabError::Preset(m) if m.starts_with(SYNTAX) => LabError::Preset(format!(
            "{} is not valid TOML:{}",
            file.display(),
            &m[SYNTAX.len()..]
        )),
        e => e,
    }
}

/// How a TOML syntax error begins before [`name_syntax_error`] names the file.
const SYNTAX: &str = "the config is not valid TOML:";

fn to_text(table: &toml::Table) -> Result<String, LabError> {
    toml::to_string(table).map_err(|e| LabError::Preset(e.to_string()))
}

/// Bases a preset may stack, at most (a loop of `extends` stops here).
const MAX_EXTENDS: usize = 8;

/// Parses `text` and resolves its `extends` chain: a base is a file in `origin` (the directory
/// of the preset that names it) when there is one, else the shipped preset of that name.
pub fn resolve(text: &str, origin: Option<&Path>, depth: usize) -> Result<toml::Table, LabError> {
    let mut table: toml::Table = toml::from_str(text)
        .map_err(|e| LabError::Preset(format!("the config is not valid TOML: {e}")))?;
    let Some(base) = table.remove("extends") else {
        return Ok(table);
    };
    let Some(name) = base.as_str() else {
        return Err(LabError::Preset(format!(
            "extends must name a preset file (extends = \"base.toml\"), got {base}"
        )));
    };
    if depth >= MAX_EXTENDS {
        return Err(LabError::Preset(format!(
            "extends = \"{name}\": more than {MAX_EXTENDS} bases stacked (a loop?)"
        )));
    }
    let path = origin.map(|o| o.join(name));
    let (base_text, base_origin) = match &path {
        Some(p) if p.exists() => (
            std::fs::read_to_string(p).map_err(|e| LabError::io(p, e))?,
            p.parent().map(Path::to_path_buf),
        ),
        _ => {
            let stem = name.strip_suffix(".toml").unwrap_or(name);
            let p = shipped(stem).ok_or_else(|| {
                LabError::Preset(format!(
                    "extends = \"{name}\": no such file{} and no shipped preset `{stem}`",
                    path.as_ref()
                        .map(|p| format!(" ({})", p.display()))
                        .unwrap_or_default()
                ))
            })?;
            (p.text.to_string(), None)
        }
    };
    let shown = path
        .filter(|p| p.exists())
        .unwrap_or_else(|| PathBuf::from(format!("experiments/{name}")));
    let mut merged = resolve(&base_text, base_origin.as_deref(), depth + 1)
        .map_err(|e| name_syntax_error(e, &shown))?;
    merge(&mut merged, table);
    Ok(merged)
}

/// Overlays `over` on `base`: tables merge key by key, any other value of `over` replaces.
pub fn merge(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// Applies the overrides of scale `scale` (`[scale.NAME]`) to `table` and removes every scale
/// table. `None` (the preset as it is) only removes them.
pub fn apply_scale(table: &mut toml::Table, scale: Option<&str>) -> Result<(), LabError> {
    let scales = match table.remove("scale") {
        None => toml::Table::new(),
        Some(toml::Value::Table(t)) => t,
        Some(other) => {
            return Err(LabError::Preset(format!(
                "scale must be tables of overrides ([scale.smoke]), got {other}"
            )))
        }
    };
    let Some(name) = scale else {
        return Ok(());
    };
    match scales.get(name) {
        Some(toml::Value::Table(t)) => {
            merge(table, t.clone());
            Ok(())
        }
        _ if name == "paper" => Ok(()),
        _ => {
            let mut names: Vec<&str> = scales.keys().map(String::as_str).collect();
            names.push("paper");
            Err(LabError::Preset(format!(
                "unknown scale `{name}`: this preset has {}",
                names.join(", ")
            )))
        }
    }
}

/// A shipped preset (with its `extends` chain) at scale `scale`, with `--set` overrides, as
/// TOML text.
pub fn shipped_at(name: &str, scale: Option<&str>, sets: &[String]) -> Result<String, LabError> {
    let p = shipped(name).ok_or_else(|| LabError::Preset(format!("no shipped preset `{name}`")))?;
    let mut table = resolve(p.text, None, 0)?;
    apply_scale(&mut table, scale)?;
    apply_sets(&to_text(&table)?, sets)
}

/// Where a config error about key `key` comes from: the file and line (1-based) of the preset
/// at `path`, or of a base in its `extends` chain, that sets it. Errors from a config are
/// reported on the resolved TOML; this points the user at their own file instead.
pub fn locate(path: &Path, key: &str) -> Option<(String, usize)> {
    let mut file = path.to_path_buf();
    let (_, mut text) = read_raw(path).ok()?;
    let mut shipped_name = !path.exists();
    for _ in 0..MAX_EXTENDS {
        let shown = if shipped_name {
            format!("experiments/{}.toml", file.file_stem()?.to_str()?)
        } else {
            file.display().to_string()
        };
        for (i, line) in text.lines().enumerate() {
            let line = line.trim_start();
            if let Some(rest) = line.strip_prefix(key) {
                if rest.trim_start().starts_with('=') {
                    return Some((shown, i + 1));
                }
            }
        }
        let table: toml::Table = toml::from_str(&text).ok()?;
        let base = table.get("extends")?.as_str()?.to_string();
        let next = file.parent().map(|d| d.join(&base));
        match next {
            Some(n) if !shipped_name && n.exists() => {
                text = std::fs::read_to_string(&n).ok()?;
                file = n;
            }
            _ => {
                let stem = base.strip_suffix(".toml").unwrap_or(&base);
                text = shipped(stem)?.text.to_string();
                file = PathBuf::from(format!("{stem}.toml"));
                shipped_name = true;
            }
        }
    }
    None
}

/// The error `e` of reading the preset at `path` with the `--set` overrides `sets`, pointed at
/// where the key it names was written: the `--set` that gave it (the overrides come last), or
/// the file and line of the preset (or base) that sets it. The key comes from serde's "unknown
/// field `X`" / "for key `X`", or from the line of the resolved config the parser quotes (a
/// value of the wrong type).
pub fn annotate(e: LabError, path: &Path, sets: &[String]) -> LabError {
    let text = e.to_string();
    let key = ["unknown field `", "for key `"]
        .iter()
        .find_map(|p| {
            let start = text.find(p)? + p.len();
            let end = text[start..].find('`')?;
            Some(text[start..start + end].rsplit('.').next()?.to_string())
        })
        .or_else(|| {
            // The parser's excerpt: `9 | gamma = "x"`.
            text.lines().find_map(|l| {
                let (n, rest) = l.split_once(" | ")?;
                n.trim().parse::<u32>().ok()?;
                let (k, _) = rest.split_once('=')?;
                let k = k.trim().trim_matches('"');
                (!k.is_empty()).then(|| k.rsplit('.').next().unwrap_or(k).to_string())
            })
        });
    let parser_excerpt = |l: &str| {
        let t = l.trim_start();
        t.starts_with('|')
            || t.split_once(" |")
                .is_some_and(|(n, _)| n.parse::<u32>().is_ok())
    };
    if let Some(k) = &key {
        let from_set = sets.iter().rev().find(|s| {
            let set_key = s.split('=').next().unwrap_or_default().trim();
            set_key == k || set_key.rsplit('.').next() == Some(k.as_str())
        });
        if let Some(set) = from_set {
            let rest: Vec<&str> = text
                .lines()
                .filter(|l| !parser_excerpt(l) && !l.contains("TOML parse error"))
                .collect();
            let what = text.split(':').next().unwrap_or_default();
            return LabError::Preset(format!("{what}: --set {set}: {}", rest.join("\n").trim()));
        }
    }
    match key.and_then(|k| locate(path, &k).map(|at| (k, at))) {
        Some((k, (file, line))) => {
            // The parser's excerpt shows the resolved TOML, not the user's file: drop it.
            let excerpt = parser_excerpt;
            let what: Vec<&str> = text.lines().filter(|l| !excerpt(l)).collect();
            let what = what
                .join("\n")
                .replace(" TOML parse error at line", " at line")
                .split(" at line")
                .next()
                .unwrap_or_default()
                .to_string();
            let rest: Vec<&str> = text
                .lines()
                .filter(|l| !excerpt(l) && !l.contains("TOML parse error"))
                .collect();
            LabError::Preset(format!(
                "{what} {file} line {line} (`{k}`): {}",
                rest.join("\n").trim()
            ))
        }
        None => e,
    }
}

/// Reads a preset file or a shipped preset by name, as it is written.
fn read_raw(path: &Path) -> Result<(String, String), LabError> {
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
            let table = resolve(p.text, None, 0).unwrap();
            let algo = table["algorithm"].as_str().unwrap();
            assert!(
                ["dqn", "impala", "ppo", "higher"].contains(&algo),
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

#[cfg(test)]
mod layer_tests {
    use super::*;

    #[test]
    fn overlays_merge_tables_and_win_on_values() {
        let dqn_f = resolve(shipped("dqn-f-grid").unwrap().text, None, 0).unwrap();
        let dqn = resolve(shipped("dqn-grid").unwrap().text, None, 0).unwrap();
        assert!(dqn_f.contains_key("frontier") && !dqn.contains_key("frontier"));
        assert_eq!(dqn_f["env"], dqn["env"]);
        // COUNT's entropy cost (1e-3) overrides the base's 5e-4.
        let count = resolve(shipped("impala-count").unwrap().text, None, 0).unwrap();
        assert_eq!(count["entropy_cost"].as_float(), Some(0.001));
        assert_eq!(count["network"]["width"].as_integer(), Some(128));
        assert_eq!(count["algorithm"].as_str(), Some("impala"));
    }

    #[test]
    fn bases_are_files_beside_the_preset_and_loops_stop() {
        let dir = std::env::temp_dir().join(format!("agir-presets-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("base.toml"), "a = 1\n[t]\nx = 1\ny = 2\n").unwrap();
        std::fs::write(
            dir.join("top.toml"),
            "extends = \"base.toml\"\n[t]\ny = 3\n",
        )
        .unwrap();
        let (_, text) = read(&dir.join("top.toml")).unwrap();
        let t: toml::Table = toml::from_str(&text).unwrap();
        assert_eq!(t["a"].as_integer(), Some(1));
        assert_eq!(t["t"]["x"].as_integer(), Some(1));
        assert_eq!(t["t"]["y"].as_integer(), Some(3));
        std::fs::write(dir.join("loop.toml"), "extends = \"loop.toml\"\n").unwrap();
        let e = read(&dir.join("loop.toml")).unwrap_err().to_string();
        assert!(e.contains("loop"), "{e}");
        let e = resolve("extends = \"nothing.toml\"", Some(&dir), 0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("no shipped preset `nothing`"), "{e}");
    }

    #[test]
    fn wrong_types_sets_and_syntax_errors_are_pointed_at_where_they_were_written() {
        let dir = std::env::temp_dir().join(format!("agir-types-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("mine.toml");
        std::fs::write(&path, "extends = \"dqn-grid\"\ngamma = \"x\"\n").unwrap();
        let (_, text) = read(&path).unwrap();
        let e = crate::RunConfig::from_toml(&text).unwrap_err();
        let e = annotate(e, &path, &[]).to_string();
        assert!(e.contains("mine.toml line 2 (`gamma`)"), "{e}");
        // A value given by --set is reported as that --set, not as a line of the file.
        let (_, text) = read(&dir.join("none.toml").with_file_name("dqn-grid")).unwrap();
        let sets = vec!["batch_sise=3".to_string()];
        let e = crate::RunConfig::from_toml(&apply_sets(&text, &sets).unwrap()).unwrap_err();
        let e = annotate(e, Path::new("dqn-grid"), &sets).to_string();
        assert!(
            e.contains("--set batch_sise=3") && !e.contains("line 1"),
            "{e}"
        );
        // A syntax error names its file.
        std::fs::write(&path, "extends = \"dqn-grid\"\ngamma = \n").unwrap();
        let e = read(&path).unwrap_err().to_string();
        assert!(e.contains("mine.toml is not valid TOML"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_typo_is_reported_at_its_own_file_and_line() {
        let dir = std::env::temp_dir().join(format!("agir-typo-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("mine.toml");
        std::fs::write(
            &path,
            "extends = \"impala-none.toml\"\n\nunrol_length = 20\n",
        )
        .unwrap();
        let (_, text) = read(&path).unwrap();
        let e = crate::RunConfig::from_toml(&text).unwrap_err();
        let e = annotate(e, &path, &[]).to_string();
        assert!(
            e.contains("unrol_length") && e.contains("mine.toml line 3"),
            "{e}"
        );
        // A key of the shipped base is found there.
        assert_eq!(
            locate(&path, "policy_lag"),
            Some(("experiments/impala-none.toml".into(), 17))
        );
    }

    #[test]
    fn scales_apply_only_when_asked_and_unknown_ones_are_named() {
        let smoke: toml::Table =
            toml::from_str(&shipped_at("dqn-f-grid", Some("smoke"), &[]).unwrap()).unwrap();
        assert_eq!(smoke["total_frames"].as_integer(), Some(6000));
        assert!(!smoke.contains_key("scale"));
        let paper: toml::Table =
            toml::from_str(&shipped_at("dqn-f-grid", Some("paper"), &[]).unwrap()).unwrap();
        assert_eq!(paper["total_frames"].as_integer(), Some(120_000));
        let set: toml::Table = toml::from_str(
            &shipped_at("dqn-f-grid", Some("smoke"), &["total_frames=7000".into()]).unwrap(),
        )
        .unwrap();
        assert_eq!(
            set["total_frames"].as_integer(),
            Some(7000),
            "--set comes last"
        );
        let e = shipped_at("dqn-f-grid", Some("huge"), &[])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("unknown scale `huge`") && e.contains("smoke"),
            "{e}"
        );
    }
}
