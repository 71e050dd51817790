//! The error type of the prior crate: every failure a caller can cause.

use std::path::PathBuf;

/// Anything that can go wrong when preparing data, training, loading or sampling.
#[derive(Debug, thiserror::Error)]
pub enum PriorError {
    /// The motion is not on the skeleton the prior works on.
    #[error("skeleton: {0}")]
    Skeleton(String),
    /// Weights, statistics or a phase track that do not fit the config or layout.
    #[error("config mismatch: {0}")]
    ConfigMismatch(String),
    /// An invalid config or setting.
    #[error("invalid setting: {0}")]
    Invalid(String),
    /// Training or input data problem (too short, empty split, non-finite values…).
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

impl PriorError {
    pub(crate) fn io(path: impl Into<PathBuf>, error: std::io::Error) -> Self {
        PriorError::Io {
            path: path.into(),
            error,
        }
    }

    pub(crate) fn record(path: impl Into<PathBuf>, e: impl std::fmt::Display) -> Self {
        PriorError::Record {
            path: path.into(),
            message: e.to_string(),
        }
    }

    pub(crate) fn json(path: impl Into<PathBuf>, e: impl std::fmt::Display) -> Self {
        PriorError::Json {
            path: path.into(),
            message: e.to_string(),
        }
    }
}

pub type Result<T, E = PriorError> = std::result::Result<T, E>;
