//! COUNT (Strehl & Littman 2008, as the RIDE baselines use it; thesis 3.5.2.2): the bonus
//! `1 / sqrt(N(s_{t+1}))`, with `N` the visits of the full state `s_{t+1}` over all of training,
//! this one included. The counts are shared by all actors (RIDE kept one dict per actor
//! process, copied at fork and never merged; see the module docs of [`super`]).

use std::collections::HashMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{IntrinsicError, IntrinsicReward, TransitionBatch};
use crate::checkpoint::{Checkpoint, CheckpointError};

/// COUNT's settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CountConfig {
    /// beta, the weight of the bonus (0.005: the RIDE sweep the DoWhaM runs compare with).
    pub coef: f32,
}

impl Default for CountConfig {
    fn default() -> Self {
        CountConfig { coef: 0.005 }
    }
}

/// The state counts over training.
#[derive(Clone, Debug, Default)]
pub struct Count {
    counts: HashMap<u64, u64>,
}

impl Count {
    /// Zero counts.
    pub fn new() -> Count {
        Count::default()
    }

    /// Visits of the state with key `key` so far.
    pub fn visits(&self, key: u64) -> u64 {
        self.counts.get(&key).copied().unwrap_or(0)
    }

    /// Distinct states seen.
    pub fn states(&self) -> usize {
        self.counts.len()
    }
}

impl IntrinsicReward for Count {
    fn name(&self) -> &'static str {
        "count"
    }

    fn rewards(&mut self, batch: &TransitionBatch<'_>) -> Result<Vec<f32>, IntrinsicError> {
        batch.check()?;
        Ok(batch
            .next_state_key
            .iter()
            .map(|&k| {
                let n = self.counts.entry(k).or_insert(0);
                *n += 1;
                (1.0 / (*n as f64).sqrt()) as f32
            })
            .collect())
    }
}

impl Checkpoint for Count {
    fn save_checkpoint(&self, dir: &Path) -> Result<(), CheckpointError> {
        std::fs::create_dir_all(dir).map_err(|e| CheckpointError::io("create", dir, e))?;
        // Sorted pairs: the same counts always write the same file.
        let mut pairs: Vec<(u64, u64)> = self.counts.iter().map(|(&k, &v)| (k, v)).collect();
        pairs.sort_unstable();
        crate::checkpoint::write_json(&dir.join("count.json"), &pairs)
    }

    fn load_checkpoint(&mut self, dir: &Path) -> Result<(), CheckpointError> {
        let pairs: Vec<(u64, u64)> = crate::checkpoint::read_json(&dir.join("count.json"))?;
        self.counts = pairs.into_iter().collect();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::Owned;
    use super::*;

    #[test]
    fn bonus_is_one_over_root_of_the_training_count() {
        let mut c = Count::new();
        // State 9 seen 1st, 2nd, 3rd, 4th time; state 5 once.
        let o = Owned::new(&[0; 5], &[true; 5], &[9, 9, 5, 9, 9], &[1; 5]);
        let r = c.rewards(&o.batch()).unwrap();
        let want = [1.0, 1.0 / 2f32.sqrt(), 1.0, 1.0 / 3f32.sqrt(), 0.5];
        for (x, y) in r.iter().zip(want) {
            assert!((x - y).abs() < 1e-6, "{r:?}");
        }
        // Counts carry over to the next batch.
        let o = Owned::new(&[0], &[false], &[5], &[1]);
        assert!((c.rewards(&o.batch()).unwrap()[0] - 1.0 / 2f32.sqrt()).abs() < 1e-6);
        assert_eq!(c.visits(9), 4);

        let dir = std::env::temp_dir().join(format!("agir-count-{}", std::process::id()));
        c.save_checkpoint(&dir).unwrap();
        let mut d = Count::new();
        d.load_checkpoint(&dir).unwrap();
        assert_eq!((d.visits(9), d.visits(5), d.states()), (4, 2, 2));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
