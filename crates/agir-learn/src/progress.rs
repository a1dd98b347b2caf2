//! Progress of a long run: frames done out of the budget, steps per second, latest mean return.
//!
//! On a terminal this is an `indicatif` bar on stderr. When stderr is not a terminal (a run
//! redirected to `runs/NAME.log`, CI) the bar would be noise, so a plain line is printed every
//! few seconds instead:
//!
//! ```text
//! [dqn_f seed 0] frames 12000/20000 (60.0%) | SPS 1543 | return 0.420 | elapsed 8s | eta 5s
//! ```
//!
//! Steps per second count only the frames of this process, so a resumed run reports its own
//! speed (see [`Progress::starting_at`]), the same number as `charts/SPS` in the metrics.

use std::io::{self, IsTerminal, Write};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// How often the plain line is printed by default.
pub const DEFAULT_PLAIN_EVERY: Duration = Duration::from_secs(10);

/// The bar's message is rebuilt at most this often: [`Progress::update`] may be called every
/// environment step.
const MESSAGE_EVERY: Duration = Duration::from_millis(200);

/// Where progress goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ProgressMode {
    /// A bar when stderr is a terminal, else plain lines on stderr.
    #[default]
    Auto,
    /// Always the bar (hidden by `indicatif` itself when stderr is not a terminal).
    Bar,
    /// Always plain lines on stderr.
    Plain,
    /// Nothing.
    Hidden,
}

impl ProgressMode {
    /// Says on stderr that a stage of long work begins or ended (a greedy evaluation after
    /// training, a large render), unless progress is hidden, so that no long stage is silent.
    pub fn stage(self, message: &str) {
        if self != ProgressMode::Hidden {
            eprintln!("{message}");
        }
    }
}

enum Output {
    Bar(ProgressBar),
    Plain(Box<dyn Write + Send>),
    Hidden,
}

/// Progress display of one run. Call [`Progress::update`] as frames advance and
/// [`Progress::set_return`] when an episode's mean return is known.
pub struct Progress {
    label: String,
    total_frames: u64,
    start_frames: u64,
    frames: u64,
    latest_return: Option<f64>,
    started: Instant,
    last_plain: Instant,
    last_message: Option<Instant>,
    plain_every: Duration,
    out: Output,
}

impl std::fmt::Debug for Progress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Progress")
            .field("label", &self.label)
            .field("frames", &self.frames)
            .field("total_frames", &self.total_frames)
            .finish()
    }
}

impl Progress {
    /// Progress of a run called `label` (for example `dqn_f seed 0`) with a budget of
    /// `total_frames`, shown as [`ProgressMode::Auto`] decides.
    pub fn new(label: impl Into<String>, total_frames: u64) -> Self {
        Self::with_mode(label, total_frames, ProgressMode::Auto)
    }

    /// Progress shown in the given mode.
    pub fn with_mode(label: impl Into<String>, total_frames: u64, mode: ProgressMode) -> Self {
        let label = label.into();
        let mode = match mode {
            ProgressMode::Auto if io::stderr().is_terminal() => ProgressMode::Bar,
            ProgressMode::Auto => ProgressMode::Plain,
            m => m,
        };
        let out = match mode {
            ProgressMode::Bar => Output::Bar(make_bar(&label, total_frames)),
            ProgressMode::Plain => Output::Plain(Box::new(io::stderr())),
            _ => Output::Hidden,
        };
        Self::from_output(label, total_frames, out)
    }

    /// Progress printed as plain lines to `writer` every `every` (a log file, or a buffer in a
    /// test; `Duration::ZERO` prints at each update).
    pub fn plain_to(
        label: impl Into<String>,
        total_frames: u64,
        writer: Box<dyn Write + Send>,
        every: Duration,
    ) -> Self {
        Self::from_output(label.into(), total_frames, Output::Plain(writer)).plain_every(every)
    }

    fn from_output(label: String, total_frames: u64, out: Output) -> Self {
        let now = Instant::now();
        Self {
            label,
            total_frames,
            start_frames: 0,
            frames: 0,
            latest_return: None,
            started: now,
            last_plain: now,
            last_message: None,
            plain_every: DEFAULT_PLAIN_EVERY,
            out,
        }
    }

    /// For a resumed run: `frames` were done before this process started; they count towards
    /// the budget but not towards steps per second.
    pub fn starting_at(mut self, frames: u64) -> Self {
        self.start_frames = frames;
        self.frames = frames;
        if let Output::Bar(bar) = &self.out {
            bar.set_position(frames);
            bar.reset_eta();
        }
        self
    }

    /// Sets how often the plain line is printed.
    pub fn plain_every(mut self, every: Duration) -> Self {
        self.plain_every = every;
        self
    }

    /// Records that `frames` frames are done in all (not a delta).
    pub fn update(&mut self, frames: u64) {
        self.frames = frames;
        match &mut self.out {
            Output::Bar(bar) => {
                bar.set_position(frames);
                let now = Instant::now();
                if self
                    .last_message
                    .is_none_or(|t| now.duration_since(t) >= MESSAGE_EVERY)
                {
                    self.last_message = Some(now);
                    let msg = self.message();
                    if let Output::Bar(bar) = &self.out {
                        bar.set_message(msg);
                    }
                }
            }
            Output::Plain(_) => {
                let now = Instant::now();
                if now.duration_since(self.last_plain) >= self.plain_every {
                    self.last_plain = now;
                    self.print_plain();
                }
            }
            Output::Hidden => {}
        }
    }

    /// Records the latest mean episodic return (shown from the next update).
    pub fn set_return(&mut self, mean_return: f64) {
        self.latest_return = Some(mean_return);
        self.last_message = None;
    }

    /// Frames done in all.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Frames per second of this process since it started.
    pub fn sps(&self) -> f64 {
        let secs = self.started.elapsed().as_secs_f64();
        if secs > 0.0 {
            self.frames.saturating_sub(self.start_frames) as f64 / secs
        } else {
            0.0
        }
    }

    /// Prints `line` above the bar (or as its own line in plain mode) without garbling it.
    pub fn println(&mut self, line: &str) {
        match &mut self.out {
            Output::Bar(bar) => bar.println(line),
            Output::Plain(w) => {
                let _ = writeln!(w, "{line}");
                let _ = w.flush();
            }
            Output::Hidden => {}
        }
    }

    /// The plain status line: frames, percentage, SPS, latest return, elapsed time and ETA.
    pub fn status_line(&self) -> String {
        let pct = if self.total_frames > 0 {
            100.0 * self.frames as f64 / self.total_frames as f64
        } else {
            0.0
        };
        let sps = self.sps();
        let left = self.total_frames.saturating_sub(self.frames);
        let eta = if sps > 0.0 {
            format_duration(Duration::from_secs_f64(left as f64 / sps))
        } else {
            "?".to_string()
        };
        format!(
            "[{}] frames {}/{} ({pct:.1}%) | {} | elapsed {} | eta {eta}",
            self.label,
            self.frames,
            self.total_frames,
            self.message(),
            format_duration(self.started.elapsed()),
        )
    }

    fn message(&self) -> String {
        match self.latest_return {
            Some(r) => format!("SPS {:.0} | return {r:.3}", self.sps()),
            None => format!("SPS {:.0} | return -", self.sps()),
        }
    }

    fn print_plain(&mut self) {
        let line = self.status_line();
        if let Output::Plain(w) = &mut self.out {
            let _ = writeln!(w, "{line}");
            let _ = w.flush();
        }
    }

    /// Ends the display: the bar stays on screen with its final numbers; plain mode prints a
    /// last line.
    pub fn finish(mut self) {
        self.close();
    }

    fn close(&mut self) {
        match &self.out {
            Output::Bar(bar) => {
                bar.set_message(self.message());
                // `finish` would jump to the full budget; a run stopped early shows where it is.
                bar.abandon();
            }
            Output::Plain(_) => self.print_plain(),
            Output::Hidden => {}
        }
        self.out = Output::Hidden;
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        if let Output::Bar(bar) = &self.out {
            bar.abandon();
        }
    }
}

fn make_bar(label: &str, total_frames: u64) -> ProgressBar {
    let style = ProgressStyle::with_template(
        "{prefix} {wide_bar} {pos}/{len} frames ({percent}%) | {msg} | {elapsed_precise} eta {eta}",
    )
    .expect("valid progress template")
    .progress_chars("=> ");
    ProgressBar::with_draw_target(Some(total_frames), ProgressDrawTarget::stderr())
        .with_style(style)
        .with_prefix(label.to_string())
        .with_message("SPS - | return -")
}

/// `1h02m03s`, `2m03s` or `3s`.
fn format_duration(d: Duration) -> String {
    let s = d.as_secs();
    let (h, m, s) = (s / 3600, (s / 60) % 60, s % 60);
    if h > 0 {
        format!("{h}h{m:02}m{s:02}s")
    } else if m > 0 {
        format!("{m}m{s:02}s")
    } else {
        format!("{s}s")
    }
}
