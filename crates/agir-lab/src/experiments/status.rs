//! Where a running (or stopped) experiment stands, read from its run directories without
//! locking or writing anything: frames done per run, the last logged return, the rate, and the
//! time left. `agir repro dowham --status` prints it while the experiment trains.

use std::path::{Path, PathBuf};

use agir_learn::metrics::METRICS_FILE;

use crate::run_dir::LOCK_FILE;

/// One run's progress, as its `metrics.csv` says.
#[derive(Clone, Debug, PartialEq)]
pub struct RunStatus {
    /// The method's key.
    pub method: String,
    /// The run seed.
    pub seed: u64,
    /// The run directory.
    pub dir: PathBuf,
    /// Frames of the last logged row (0 before the first).
    pub frames: u64,
    /// The run's budget.
    pub total_frames: u64,
    /// `charts/episodic_return` of the last logged row.
    pub last_return: Option<f64>,
    /// `charts/SPS` of the last logged row (frames per second of that invocation).
    pub sps: Option<f64>,
}

impl RunStatus {
    /// Reads `dir/metrics.csv` (its last complete row: a row being written is skipped).
    pub fn read(method: &str, seed: u64, dir: &Path, total_frames: u64) -> RunStatus {
        let mut st = RunStatus {
            method: method.to_string(),
            seed,
            dir: dir.to_path_buf(),
            frames: 0,
            total_frames,
            last_return: None,
            sps: None,
        };
        let Ok(text) = std::fs::read_to_string(dir.join(METRICS_FILE)) else {
            return st;
        };
        let complete = match text.rfind('\n') {
            Some(end) => &text[..end],
            None => return st,
        };
        let mut lines = complete.lines();
        let Some(header) = lines.next() else {
            return st;
        };
        let Some(last) = lines.rfind(|l| !l.trim().is_empty()) else {
            return st;
        };
        let names: Vec<&str> = header.split(',').collect();
        let values: Vec<&str> = last.split(',').collect();
        let get = |name: &str| -> Option<f64> {
            let i = names.iter().position(|n| *n == name)?;
            values.get(i)?.trim().parse::<f64>().ok()
        };
        st.frames = get("frames").map_or(0, |f| f.max(0.0) as u64);
        st.last_return = get("charts/episodic_return");
        st.sps = get("charts/SPS");
        st
    }

    /// Whether the run reached its budget.
    pub fn done(&self) -> bool {
        self.frames >= self.total_frames
    }
}

/// The status report: a summary line (runs done, under way, waiting; the time left at the
/// current rate, one run at a time; who holds the experiment's lock) and one line per run.
pub fn report(out: &Path, runs: &[RunStatus]) -> Vec<String> {
    let done = runs.iter().filter(|r| r.done()).count();
    let started = runs.iter().filter(|r| !r.done() && r.frames > 0).count();
    let waiting = runs.len() - done - started;
    // The rate: the run under way, else the mean of the finished ones.
    let rate = runs
        .iter()
        .find(|r| !r.done() && r.frames > 0)
        .and_then(|r| r.sps)
        .or_else(|| {
            let rates: Vec<f64> = runs
                .iter()
                .filter(|r| r.done())
                .filter_map(|r| r.sps)
                .collect();
            (!rates.is_empty()).then(|| rates.iter().sum::<f64>() / rates.len() as f64)
        })
        .filter(|r| *r > 0.0);
    let left: u64 = runs
        .iter()
        .map(|r| r.total_frames.saturating_sub(r.frames))
        .sum();
    let eta = match rate {
        _ if left == 0 => "nothing left".to_string(),
        Some(r) => format!(
            "about {} left at {:.0} frames/s, one run at a time",
            duration(left as f64 / r),
            r
        ),
        None => format!("{} frames left, no rate logged yet", thousands(left)),
    };
    let mut lines = vec![
        format!(
            "{}: {done} of {} runs done, {started} under way, {waiting} not started; {eta}",
            out.display(),
            runs.len()
        ),
        lock_line(out),
        format!(
            "{:<8} {:>4} {:>25} {:>6} {:>12} {:>9}  {}",
            "method", "seed", "frames", "done", "last return", "frames/s", "left"
        ),
    ];
    for r in runs {
        let share = if r.total_frames == 0 {
            100.0
        } else {
            100.0 * r.frames as f64 / r.total_frames as f64
        };
        let left = match (r.done(), r.sps) {
            (true, _) => "done".to_string(),
            (false, _) if r.frames == 0 => "not started".to_string(),
            (false, Some(s)) if s > 0.0 => {
                duration(r.total_frames.saturating_sub(r.frames) as f64 / s)
            }
            _ => "?".to_string(),
        };
        lines.push(format!(
            "{:<8} {:>4} {:>25} {:>5.1}% {:>12} {:>9}  {}",
            r.method,
            r.seed,
            format!("{}/{}", thousands(r.frames), thousands(r.total_frames)),
            share,
            r.last_return.map_or("-".into(), |x| format!("{x:.3}")),
            r.sps.map_or("-".into(), |x| format!("{x:.0}")),
            left
        ));
    }
    lines
}

/// Who holds the experiment's lock, from the pid the holder wrote into it.
fn lock_line(out: &Path) -> String {
    let pid = std::fs::read_to_string(out.join(LOCK_FILE))
        .ok()
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty());
    match pid {
        None => "no process has written here yet".to_string(),
        // Linux names live processes in /proc; elsewhere say what the lock file says.
        Some(pid) if Path::new("/proc/self").exists() => {
            if Path::new("/proc").join(&pid).exists() {
                format!("being written by process {pid}")
            } else {
                format!("not being written (last by process {pid}, which has ended)")
            }
        }
        Some(pid) => format!("last written by process {pid}"),
    }
}

fn thousands(n: u64) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

fn duration(seconds: f64) -> String {
    let s = seconds.max(0.0).round() as u64;
    match s {
        s if s < 60 => format!("{s}s"),
        s if s < 3600 => format!("{}m{:02}s", s / 60, s % 60),
        s => format!("{}h{:02}m", s / 3600, (s % 3600) / 60),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("agir-status-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn the_last_complete_row_is_read_and_a_partial_one_skipped() {
        let d = dir("rows");
        std::fs::write(
            d.join(METRICS_FILE),
            "frames,charts/episodic_return,charts/SPS\n1000,0.1,500\n2000,0.25,800\n3000,0.",
        )
        .unwrap();
        let st = RunStatus::read("dowham", 0, &d, 10_000);
        assert_eq!(st.frames, 2000);
        assert_eq!(st.last_return, Some(0.25));
        assert_eq!(st.sps, Some(800.0));
        assert!(!st.done());
        let missing = RunStatus::read("count", 1, &d.join("nothing"), 10_000);
        assert_eq!((missing.frames, missing.last_return), (0, None));
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn the_report_counts_runs_and_estimates_the_time_left() {
        let d = dir("report");
        let mk = |m: &str, frames, sps| RunStatus {
            method: m.into(),
            seed: 0,
            dir: d.clone(),
            frames,
            total_frames: 1000,
            last_return: Some(0.5),
            sps,
        };
        let runs = [
            mk("dowham", 1000, Some(100.0)),
            mk("count", 500, Some(50.0)),
            mk("rnd", 0, None),
        ];
        let lines = report(&d, &runs);
        // 500 + 1000 frames left at the running run's 50 frames/s: 30 s.
        assert!(
            lines[0].contains("1 of 3 runs done, 1 under way, 1 not started"),
            "{}",
            lines[0]
        );
        assert!(
            lines[0].contains("about 30s left at 50 frames/s"),
            "{}",
            lines[0]
        );
        assert!(lines[1].contains("no process"), "{}", lines[1]);
        assert!(lines[3].contains("1,000/1,000") && lines[3].ends_with("done"));
        assert!(
            lines[4].contains("50.0%") && lines[4].ends_with("10s"),
            "{}",
            lines[4]
        );
        assert!(lines[5].ends_with("not started"));
        let _ = std::fs::remove_dir_all(&d);
    }
}
