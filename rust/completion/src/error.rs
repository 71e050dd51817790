//! The error type of the completion crate: every failure a caller can cause.

use std::path::PathBuf;

/// Anything that can go wrong when preparing a window, training, loading or predicting.
#[derive(Debug, thiserror::Error)]
pub enum CompletionError {
    /// The observed window cannot be completed as given (empty, NaN, nothing
    /// observed, not on the canonical skeleton, …); the message says what to change.
    #[error("observation: {0}")]
    Observation(String),
    /// Weights or statistics that do not fit the config or the feature layout.
    #[error("config mismatch: {0}")]
    ConfigMismatch(String),
    /// An invalid config or setting.
    #[error("invalid setting: {0}")]
    Invalid(String),
    /// Training data problem (too short, empty split, non-finite loss…).
    #[error("data: {0}")]
    Data(String),
    /// A file could not be read or written.
    #[error("{}: {error}", .path.display())]
    Io {
        path: PathBuf,
        /// Kept in the message, not as a chained source, so that `{:#}` prints it once.
        error: std::io::Error,
    },
    /// A JSON file could not be parsed.
    #[error("{}: {message}", .path.display())]
    Json { path: PathBuf, message: String },
    /// A burn record (weights, optimiser state) could not be read or written.
    #[error("{}: {message}", .path.display())]
    Record { path: PathBuf, message: String },
    /// The phase model failed.
    #[error(transparent)]
    Pae(#[from] phasemp_pae::PaeError),
    /// A motion-crate error.
    #[error(transparent)]
    Motion(#[from] phasemp_motion::MotionError),
}

impl CompletionError {
    pub(crate) fn io(path: impl Into<PathBuf>, error: std::io::Error) -> Self {
        CompletionError::Io {
            path: path.into(),
            error,
        }
    }

    pub(crate) fn record(path: impl Into<PathBuf>, e: impl std::fmt::Display) -> Self {
        CompletionError::Record {
            path: path.into(),
            message: e.to_string(),
        }
    }

    pub(crate) fn json(path: impl Into<PathBuf>, e: impl std::fmt::Display) -> Self {
        CompletionError::Json {
            path: path.into(),
            message: e.to_string(),
        }
    }
}

pub type Result<T, E = CompletionError> = std::result::Result<T, E>;
