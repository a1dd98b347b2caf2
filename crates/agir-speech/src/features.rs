//! A feature matrix: one row of `dim` coefficients per frame, stored row-major.

use serde::{Deserialize, Serialize};

/// Frames of coefficients (MFCC, mel energies, ...), row-major.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Features {
    dim: usize,
    data: Vec<f64>,
}

impl Features {
    /// `frames` rows of `dim` zeros.
    pub fn zeros(frames: usize, dim: usize) -> Self {
        Features {
            dim,
            data: vec![0.0; frames * dim],
        }
    }

    /// A matrix from its rows (all of length `dim`); `None` if a row has another length.
    pub fn from_rows(dim: usize, rows: &[Vec<f64>]) -> Option<Self> {
        if rows.iter().any(|r| r.len() != dim) {
            return None;
        }
        Some(Features {
            dim,
            data: rows.concat(),
        })
    }

    /// Coefficients per frame.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.data.len().checked_div(self.dim).unwrap_or(0)
    }

    /// Frame `t`.
    pub fn frame(&self, t: usize) -> &[f64] {
        &self.data[t * self.dim..(t + 1) * self.dim]
    }

    /// Frame `t`, mutably.
    pub fn frame_mut(&mut self, t: usize) -> &mut [f64] {
        &mut self.data[t * self.dim..(t + 1) * self.dim]
    }

    /// Frames `range`, as a new matrix (a word cut out of an utterance).
    pub fn slice(&self, range: std::ops::Range<usize>) -> Features {
        Features {
            dim: self.dim,
            data: self.data[range.start * self.dim..range.end * self.dim].to_vec(),
        }
    }

    /// The rows, one `Vec` each (for JSON output).
    pub fn rows(&self) -> Vec<Vec<f64>> {
        self.data
            .chunks(self.dim.max(1))
            .map(<[f64]>::to_vec)
            .collect()
    }

    /// All coefficients, row-major.
    pub fn as_slice(&self) -> &[f64] {
        &self.data
    }
}
