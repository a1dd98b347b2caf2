//! The one error type of agir-speech: every failure names the file it is about and says what to do.

use std::path::{Path, PathBuf};

/// What went wrong reading a corpus, a waveform or a configuration.
#[derive(Debug, thiserror::Error)]
pub enum SpeechError {
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// A file was read but its content is not what it should be.
    #[error("{}: {reason}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong with it, and what to do.
        reason: String,
    },
    /// A parameter out of its range (a front-end or generator setting).
    #[error("{0}")]
    Invalid(String),
    /// The espeak-ng library could not be loaded or refused a call.
    #[error("espeak-ng: {0}")]
    Espeak(String),
}

/// agir-speech's result.
pub type Result<T> = std::result::Result<T, SpeechError>;

impl SpeechError {
    /// An I/O error on `path`.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        SpeechError::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    /// A content error on `path`.
    pub fn format(path: &Path, reason: impl Into<String>) -> Self {
        SpeechError::Format {
            path: path.to_path_buf(),
            reason: reason.into(),
        }
    }
}
