//! The error type of the fit: every failure a caller can cause.

/// What can go wrong when fitting.
#[derive(Debug, thiserror::Error)]
pub enum FitError {
    /// Observations or settings the fit cannot use (too few keys, keys
    /// outside the motion, nothing observed, NaN, a camera behind the subject…).
    #[error("input: {0}")]
    Input(String),
    /// The caller cancelled.
    #[error("cancelled")]
    Cancelled,
    #[error(transparent)]
    Prior(#[from] phasemp_prior::error::PriorError),
    #[error(transparent)]
    Pae(#[from] phasemp_pae::PaeError),
    #[error(transparent)]
    Motion(#[from] phasemp_motion::MotionError),
    /// The completion network failed (its input, or its weights).
    #[error(transparent)]
    Completion(#[from] phasemp_completion::CompletionError),
}

pub type Result<T> = std::result::Result<T, FitError>;
