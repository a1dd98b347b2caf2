//! How a training run is driven besides its config, the same for every algorithm.

use std::path::Path;

use crate::progress::ProgressMode;

/// Where a run writes, how it shows progress, whether it resumes and where it stops.
#[derive(Clone, Copy, Debug, Default)]
pub struct RunOptions<'a> {
    /// Where metrics, checkpoints and the run's result files go (none: nothing is written).
    pub run_dir: Option<&'a Path>,
    /// How progress is shown.
    pub progress: ProgressMode,
    /// Continue from `run_dir/checkpoint` if there is one.
    pub resume: bool,
    /// Stop right after the first checkpoint written at or after this frame (to test resume).
    pub stop_at: Option<u64>,
}
