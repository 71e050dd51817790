//! Errors of the evaluation harness.

/// What can go wrong while evaluating.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    #[error(transparent)]
    Motion(#[from] phasemp_motion::MotionError),
    /// The method does not run this task or variant.
    #[error("method '{method}' does not support task '{task}'")]
    Unsupported { method: String, task: String },
    /// A bad argument (unknown variant, no windows, …).
    #[error("{0}")]
    Invalid(String),
    #[error("{path}: {message}")]
    Output { path: String, message: String },
}

pub type Result<T, E = EvalError> = std::result::Result<T, E>;
