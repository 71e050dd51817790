//! The error type of the PAE crate: every failure a caller can cause.

use std::path::PathBuf;

/// Anything that can go wrong when preparing data, training, loading or extracting.
#[derive(Debug, thiserror::Error)]
pub enum PaeError {
    /// The motion has fewer frames than phase extraction needs.
    #[error(
        "the motion has {frames} frames at {fps} fps; phase extraction needs at least {min} \
         (one {window}-frame analysis window)"
    )]
    MotionTooShort {
        frames: usize,
        fps: f32,
        min: usize,
        window: usize,
    },
    /// A joint velocity (or another input feature) is NaN or infinite.
    #[error("non-finite input at frame {frame}, feature {feature} ({what})")]
    NonFinite {
        frame: usize,
        feature: usize,
        what: String,
    },
    /// The motion's skeleton lacks a joint the PAE reads.
    #[error("the skeleton has no joint '{0}' (the PAE reads the 21 Bandai joints from Hips down)")]
    MissingJoint(String),
    /// Weights, normalisation statistics or features that do not fit the config.
    #[error("config mismatch: {0}")]
    ConfigMismatch(String),
    /// An invalid config or training setting.
    #[error("invalid setting: {0}")]
    Invalid(String),
    /// A file could not be read or written.
    #[error("{}: {error}", .path.display())]
    Io {
        path: PathBuf,
        /// Kept in the message, not as a chained source, so that `{:#}` prints it once.
        error: std::io::Error,
    },
    /// A JSON file (config, model card, checkpoint state) could not be parsed.
    #[error("{}: {message}", .path.display())]
    Json { path: PathBuf, message: String },
    /// A burn record (weights, optimiser state) could not be read or written.
    #[error("{}: {message}", .path.display())]
    Record { path: PathBuf, message: String },
    /// Training data problem (no windows, empty split…).
    #[error("data: {0}")]
    Data(String),
    /// A motion-crate error (loading clips, resampling).
    #[error(transparent)]
    Motion(#[from] phasemp_motion::MotionError),
    /// Drawing a figure failed.
    #[error("plot {}: {message}", .path.display())]
    Plot { path: PathBuf, message: String },
}

impl PaeError {
    pub(crate) fn io(path: impl Into<PathBuf>, error: std::io::Error) -> Self {
        PaeError::Io {
            path: path.into(),
            error,
        }
    }

    pub(crate) fn record(path: impl Into<PathBuf>, e: impl std::fmt::Display) -> Self {
        PaeError::Record {
            path: path.into(),
            message: e.to_string(),
        }
    }

    pub(crate) fn json(path: impl Into<PathBuf>, e: impl std::fmt::Display) -> Self {
        PaeError::Json {
            path: path.into(),
            message: e.to_string(),
        }
    }
}

pub type Result<T, E = PaeError> = std::result::Result<T, E>;
