//! The error type of the motion crate: every failure a user can cause.

use std::path::PathBuf;

/// Anything that can go wrong when reading, converting or validating motion.
///
/// Every variant carries what a user needs to fix the input: the file, the
/// line, the joint.
#[derive(Debug, thiserror::Error)]
pub enum MotionError {
    /// The BVH text is malformed.
    #[error("{}line {line}: {message}", path_prefix(.path))]
    Bvh {
        path: Option<PathBuf>,
        line: usize,
        message: String,
    },
    /// The ASF skeleton or AMC motion text is malformed (`path` is the file
    /// the line is in: the `.asf` or the `.amc`).
    #[error("{}line {line}: {message}", path_prefix(.path))]
    Asf {
        path: Option<PathBuf>,
        line: usize,
        message: String,
    },
    /// A file could not be read or written.
    #[error("{}: {error}", .path.display())]
    Io {
        path: PathBuf,
        /// Kept in the message, not as a chained source, so that `{:#}` prints it once.
        error: std::io::Error,
    },
    /// A bone map names a joint that does not exist, or misses a required one.
    #[error("bone map: {0}")]
    BoneMap(String),
    /// Arrays or values that do not fit together (wrong length, NaN, zero frames…).
    #[error("invalid motion: {0}")]
    Invalid(String),
    /// A data set (split list, cache) problem.
    #[error("data set: {0}")]
    Dataset(String),
}

fn path_prefix(path: &Option<PathBuf>) -> String {
    match path {
        Some(p) => format!("{}: ", p.display()),
        None => String::new(),
    }
}

impl MotionError {
    pub(crate) fn io(path: impl Into<PathBuf>, error: std::io::Error) -> Self {
        MotionError::Io {
            path: path.into(),
            error,
        }
    }
}

pub type Result<T, E = MotionError> = std::result::Result<T, E>;
