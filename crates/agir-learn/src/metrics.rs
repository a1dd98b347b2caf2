//! Per-run metrics as CSV: one row per logging step, stable namespaced columns.
//!
//! A run directory holds `metrics.csv` (MISSION.md, "Runs and results"). Its columns are fixed
//! when the run starts, CleanRL style: `global_step`, `frames`, `charts/episodic_return`,
//! `charts/success_rate`, `charts/forbidden_actions`, `charts/SPS`, `losses/td`, ... A row
//! leaves a cell empty when that value was not measured at that step (a loss before learning
//! starts, a return before the first episode ends).
//!
//! Every row is flushed to the operating system as it is written, so a run that is killed keeps
//! all its rows but possibly a last, half-written one; [`read_metrics`] and
//! [`MetricsWriter::resume`] drop such a line. A resumed run reopens the file with
//! [`MetricsWriter::resume`], which first drops the rows logged after the checkpoint it resumes
//! from, so the file never holds the same step twice.
//!
//! Every row also goes to the run's TensorBoard event file under the same tags
//! ([`crate::tensorboard`]), trimmed the same way on resume.

use std::collections::HashMap;
use std::fs::{self, File, OpenOptions};
use std::io;
use std::path::{Path, PathBuf};

use crate::atomic::write_atomic;
use crate::tensorboard::EventWriter;

/// Name of the metrics file inside a run directory.
pub const METRICS_FILE: &str = "metrics.csv";

/// Columns renamed since runs were first written, `(old, new)`: a run resumed from a file with
/// an old name gets the new one (IMPALA's `losses/pg` and `losses/baseline` became the keys PPO
/// uses for the same concepts).
pub const RENAMED: [(&str, &str); 2] = [
    ("losses/pg", "losses/policy_loss"),
    ("losses/baseline", "losses/value_loss"),
];

/// The column every metrics file has: the environment step the row was logged at. Resuming
/// relies on it.
pub const GLOBAL_STEP: &str = "global_step";

/// What can go wrong writing or reading metrics.
#[derive(Debug, thiserror::Error)]
pub enum MetricsError {
    /// A row named a column the file does not have.
    #[error(
        "unknown metrics column `{column}`; this run's columns are: {known}. Declare every \
         column when the MetricsWriter is created"
    )]
    UnknownColumn {
        /// The unknown name.
        column: String,
        /// The declared columns, comma separated.
        known: String,
    },
    /// A row gave the same column twice.
    #[error("metrics column `{column}` given twice in one row")]
    DuplicateValue {
        /// The repeated name.
        column: String,
    },
    /// A row has no `global_step`.
    #[error("every metrics row needs a `global_step` value")]
    MissingGlobalStep,
    /// The declared columns are unusable.
    #[error("bad metrics columns: {0}")]
    BadColumns(String),
    /// The file exists and a fresh run would overwrite it.
    #[error(
        "{0} already exists: resume that run (MetricsWriter::resume) or give the new run its own \
         directory"
    )]
    AlreadyExists(PathBuf),
    /// A resumed run declares other columns than the file it appends to.
    #[error(
        "{path} has columns [{found}] but the resumed run declares [{expected}]: resume with the \
         run's original configuration"
    )]
    ColumnMismatch {
        /// The file.
        path: PathBuf,
        /// Columns in the file.
        found: String,
        /// Columns declared by the run.
        expected: String,
    },
    /// A cell is not a number.
    #[error("{path}, line {line}: cell `{cell}` of column `{column}` is not a number")]
    BadCell {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: u64,
        /// The column.
        column: String,
        /// The cell's text.
        cell: String,
    },
    /// The CSV itself is malformed.
    #[error("{path}: malformed metrics CSV: {source}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: csv::Error,
    },
    /// Reading or writing the file failed.
    #[error("cannot {action} {path}: {source}")]
    Io {
        /// What was being done.
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: io::Error,
    },
}

fn io_err<'p>(action: &'static str, path: &'p Path) -> impl FnOnce(io::Error) -> MetricsError + 'p {
    move |source| MetricsError::Io {
        action,
        path: path.to_path_buf(),
        source,
    }
}

/// Writes a run's `metrics.csv`, one flushed row per [`MetricsWriter::log`].
pub struct MetricsWriter {
    path: PathBuf,
    columns: Vec<String>,
    index: HashMap<String, usize>,
    writer: csv::Writer<File>,
    cells: Vec<String>,
    rows: u64,
    events: EventWriter,
}

impl std::fmt::Debug for MetricsWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MetricsWriter")
            .field("path", &self.path)
            .field("columns", &self.columns)
            .field("rows", &self.rows)
            .finish()
    }
}

fn check_columns(columns: &[&str]) -> Result<HashMap<String, usize>, MetricsError> {
    let mut index = HashMap::new();
    for (i, c) in columns.iter().enumerate() {
        if c.is_empty() || c.trim() != *c || c.contains(['\n', '\r', ',', '"']) {
            return Err(MetricsError::BadColumns(format!(
                "`{c}` is not a usable column name (non-empty, no spaces around it, no comma, \
                 quote or newline)"
            )));
        }
        if index.insert(c.to_string(), i).is_some() {
            return Err(MetricsError::BadColumns(format!("`{c}` declared twice")));
        }
    }
    if !index.contains_key(GLOBAL_STEP) {
        return Err(MetricsError::BadColumns(format!(
            "no `{GLOBAL_STEP}` column; every metrics file needs one"
        )));
    }
    Ok(index)
}

impl MetricsWriter {
    /// Starts `run_dir/metrics.csv` for a fresh run with these columns (which must include
    /// [`GLOBAL_STEP`]) and writes the header, creating `run_dir` if needed. Refuses to
    /// overwrite an existing file.
    pub fn create(run_dir: impl AsRef<Path>, columns: &[&str]) -> Result<Self, MetricsError> {
        let index = check_columns(columns)?;
        let run_dir = run_dir.as_ref();
        fs::create_dir_all(run_dir).map_err(io_err("create", run_dir))?;
        let path = run_dir.join(METRICS_FILE);
        let file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&path)
            .map_err(|e| {
                if e.kind() == io::ErrorKind::AlreadyExists {
                    MetricsError::AlreadyExists(path.clone())
                } else {
                    io_err("create", &path)(e)
                }
            })?;
        let mut writer = csv::Writer::from_writer(file);
        writer
            .write_record(columns)
            .and_then(|()| writer.flush().map_err(csv::Error::from))
            .map_err(|source| MetricsError::Csv {
                path: path.clone(),
                source,
            })?;
        let events = EventWriter::create(run_dir).map_err(io_err("create", run_dir))?;
        Ok(Self::from_parts(path, columns, index, writer, 0, events))
    }

    /// Reopens `run_dir/metrics.csv` for a run resumed from the checkpoint at `global_step`:
    /// rows logged after that step (by the run that was interrupted) are dropped, as is a
    /// half-written last line, and new rows are appended. The file's header must equal
    /// `columns`. With no file yet, this is [`MetricsWriter::create`].
    pub fn resume(
        run_dir: impl AsRef<Path>,
        columns: &[&str],
        global_step: u64,
    ) -> Result<Self, MetricsError> {
        let index = check_columns(columns)?;
        let path = run_dir.as_ref().join(METRICS_FILE);
        if !path.exists() {
            return Self::create(run_dir, columns);
        }
        let mut table = read_metrics(&path)?;
        for c in &mut table.columns {
            if let Some((_, new)) = RENAMED.iter().find(|(old, _)| old == c) {
                *c = new.to_string();
            }
        }
        if table.columns != columns {
            return Err(MetricsError::ColumnMismatch {
                path,
                found: table.columns.join(", "),
                expected: columns.join(", "),
            });
        }
        let step_col = index[GLOBAL_STEP];
        let kept: Vec<&Vec<Option<f64>>> = table
            .rows
            .iter()
            .filter(|row| row[step_col].is_some_and(|s| s <= global_step as f64))
            .collect();
        let mut rewritten = csv::Writer::from_writer(Vec::new());
        let csv_err = |source| MetricsError::Csv {
            path: path.clone(),
            source,
        };
        rewritten.write_record(columns).map_err(csv_err)?;
        for row in &kept {
            rewritten
                .write_record(row.iter().map(|c| format_cell(*c)))
                .map_err(csv_err)?;
        }
        let bytes = rewritten
            .into_inner()
            .map_err(|e| io_err("write", &path)(e.into_error()))?;
        write_atomic(&path, &bytes).map_err(io_err("write", &path))?;
        let file = OpenOptions::new()
            .append(true)
            .open(&path)
            .map_err(io_err("open", &path))?;
        let writer = csv::Writer::from_writer(file);
        let run_dir = run_dir.as_ref();
        let events =
            EventWriter::resume(run_dir, global_step).map_err(io_err("rewrite", run_dir))?;
        Ok(Self::from_parts(
            path,
            columns,
            index,
            writer,
            kept.len() as u64,
            events,
        ))
    }

    fn from_parts(
        path: PathBuf,
        columns: &[&str],
        index: HashMap<String, usize>,
        writer: csv::Writer<File>,
        rows: u64,
        events: EventWriter,
    ) -> Self {
        Self {
            path,
            columns: columns.iter().map(|c| c.to_string()).collect(),
            index,
            writer,
            cells: vec![String::new(); columns.len()],
            rows,
            events,
        }
    }

    /// Writes one row and flushes it. Columns not named stay empty; `global_step` is required;
    /// an unknown or repeated column is an error and writes nothing.
    pub fn log(&mut self, values: &[(&str, f64)]) -> Result<(), MetricsError> {
        let mut given = vec![false; self.columns.len()];
        for cell in &mut self.cells {
            cell.clear();
        }
        for &(name, value) in values {
            let Some(&i) = self.index.get(name) else {
                return Err(MetricsError::UnknownColumn {
                    column: name.to_string(),
                    known: self.columns.join(", "),
                });
            };
            if given[i] {
                return Err(MetricsError::DuplicateValue {
                    column: name.to_string(),
                });
            }
            given[i] = true;
            self.cells[i] = format_cell(Some(value));
        }
        let Some(&(_, step)) = values.iter().find(|(name, _)| *name == GLOBAL_STEP) else {
            return Err(MetricsError::MissingGlobalStep);
        };
        let path = &self.path;
        self.writer
            .write_record(&self.cells)
            .and_then(|()| self.writer.flush().map_err(csv::Error::from))
            .map_err(|source| MetricsError::Csv {
                path: path.clone(),
                source,
            })?;
        self.rows += 1;
        let scalars: Vec<(&str, f64)> = values
            .iter()
            .copied()
            .filter(|(name, _)| *name != GLOBAL_STEP)
            .collect();
        let written = self.events.scalars(step.max(0.0) as u64, &scalars);
        written.map_err(io_err("write", self.events.path()))
    }

    /// A row to fill value by value, then [`Row::write`].
    pub fn row(&mut self, global_step: u64) -> Row<'_> {
        Row {
            writer: self,
            values: vec![(GLOBAL_STEP.to_string(), global_step as f64)],
        }
    }

    /// The declared columns, in file order.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Rows in the file, including those kept from before a resume.
    pub fn rows(&self) -> u64 {
        self.rows
    }
}

/// A row being built for [`MetricsWriter::row`].
#[must_use = "a row is written only by Row::write"]
pub struct Row<'w> {
    writer: &'w mut MetricsWriter,
    values: Vec<(String, f64)>,
}

impl Row<'_> {
    /// Sets `column` to `value`.
    pub fn set(mut self, column: &str, value: f64) -> Self {
        self.values.push((column.to_string(), value));
        self
    }

    /// Sets `column` to `value` when there is one, else leaves the cell empty.
    pub fn set_opt(self, column: &str, value: Option<f64>) -> Self {
        match value {
            Some(v) => self.set(column, v),
            None => self,
        }
    }

    /// Writes and flushes the row (see [`MetricsWriter::log`]).
    pub fn write(self) -> Result<(), MetricsError> {
        let values: Vec<(&str, f64)> = self.values.iter().map(|(c, v)| (c.as_str(), *v)).collect();
        self.writer.log(&values)
    }
}

/// Rust's `Display` for `f64` is the shortest text that parses back to the same value, and
/// writes integers (steps, frames) without a fraction.
fn format_cell(value: Option<f64>) -> String {
    value.map(|v| v.to_string()).unwrap_or_default()
}

/// A metrics file read back: column names and rows of optional values (an empty cell is
/// `None`).
#[derive(Debug, Clone, PartialEq)]
pub struct MetricsTable {
    /// Column names, in file order.
    pub columns: Vec<String>,
    /// Rows in file order, each with one cell per column.
    pub rows: Vec<Vec<Option<f64>>>,
}

impl MetricsTable {
    /// Position of `column`.
    pub fn index(&self, column: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == column)
    }

    /// Every cell of `column`, row by row.
    pub fn column(&self, column: &str) -> Option<Vec<Option<f64>>> {
        let i = self.index(column)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }

    /// The rows where both `x` and `y` have a value, as two aligned vectors: the curve of `y`
    /// against `x` (for example `global_step` and `charts/success_rate`).
    pub fn xy(&self, x: &str, y: &str) -> Option<(Vec<f64>, Vec<f64>)> {
        let (ix, iy) = (self.index(x)?, self.index(y)?);
        Some(
            self.rows
                .iter()
                .filter_map(|r| Some((r[ix]?, r[iy]?)))
                .unzip(),
        )
    }
}

/// Reads a metrics CSV; `path` is the file or a run directory holding [`METRICS_FILE`]. A
/// last line without its newline (a run killed while writing it) is dropped.
pub fn read_metrics(path: impl AsRef<Path>) -> Result<MetricsTable, MetricsError> {
    let mut path = path.as_ref().to_path_buf();
    if path.is_dir() {
        path.push(METRICS_FILE);
    }
    let mut bytes = fs::read(&path).map_err(io_err("read", &path))?;
    if !bytes.ends_with(b"\n") {
        let keep = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
        bytes.truncate(keep);
    }
    let csv_err = |source| MetricsError::Csv {
        path: path.clone(),
        source,
    };
    let mut reader = csv::Reader::from_reader(bytes.as_slice());
    let columns: Vec<String> = reader
        .headers()
        .map_err(csv_err)?
        .iter()
        .map(str::to_string)
        .collect();
    let mut rows = Vec::new();
    for record in reader.records() {
        let record = record.map_err(csv_err)?;
        let line = record.position().map_or(0, |p| p.line());
        let row = record
            .iter()
            .zip(&columns)
            .map(|(cell, column)| {
                if cell.is_empty() {
                    Ok(None)
                } else {
                    cell.parse::<f64>()
                        .map(Some)
                        .map_err(|_| MetricsError::BadCell {
                            path: path.clone(),
                            line,
                            column: column.clone(),
                            cell: cell.to_string(),
                        })
                }
            })
            .collect::<Result<Vec<_>, _>>()?;
        rows.push(row);
    }
    Ok(MetricsTable { columns, rows })
}
