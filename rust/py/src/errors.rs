//! The one place where Rust errors become Python exceptions.
//!
//! ```text
//! phasemp.PhaseMPError          base of everything raised here (and of panics)
//! ├── phasemp.BvhError          a BVH file could not be read, parsed or written
//! ├── phasemp.BoneMapError      unknown / missing / repeated joints in a bone map, no preset fits
//! ├── phasemp.ModelError        model weights missing, corrupt or of the wrong shape
//! ├── phasemp.InputError        arrays or arguments that do not fit (shape, dtype, NaN, range)
//! └── phasemp.Cancelled         the caller's CancelToken was set
//! ```
//!
//! Entry points run their body through [`guard`] (GIL held) or [`run`] (GIL
//! released); both catch panics, so none reaches Python as a `PanicException`.

use std::panic::{catch_unwind, AssertUnwindSafe};

use phasemp_completion::CompletionError;
use phasemp_eval::EvalError;
use phasemp_fit::FitError;
use phasemp_motion::MotionError;
use phasemp_pae::PaeError;
use phasemp_prior::error::PriorError;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::{create_exception, PyErr};

create_exception!(
    phasemp,
    PhaseMPError,
    PyException,
    "Base class of every error raised by phasemp."
);
create_exception!(
    phasemp,
    BvhError,
    PhaseMPError,
    "A BVH file could not be read, parsed or written (the message names the file and line)."
);
create_exception!(
    phasemp,
    BoneMapError,
    PhaseMPError,
    "A bone map names joints a skeleton lacks, misses required joints, or no preset fits."
);
create_exception!(
    phasemp,
    ModelError,
    PhaseMPError,
    "Model weights are missing, corrupt or do not fit the network."
);
create_exception!(
    phasemp,
    InputError,
    PhaseMPError,
    "Arrays or arguments that do not fit: wrong shape or dtype, non-finite values, out of range."
);
create_exception!(
    phasemp,
    Cancelled,
    PhaseMPError,
    "The work was cancelled through its CancelToken; nothing was returned."
);

/// Every failure of a binding, before it becomes a Python exception.
#[derive(Debug)]
pub enum Error {
    Motion(MotionError),
    Eval(EvalError),
    /// Bad arguments detected in the binding layer.
    Input(String),
    /// Model weights that could not be loaded or do not fit.
    Model(String),
    Cancelled,
    /// An exception raised by Python code we called (a progress callback).
    Python(PyErr),
    /// A panic caught at the boundary: a bug, reported as such.
    Panic(String),
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

impl From<MotionError> for Error {
    fn from(e: MotionError) -> Self {
        Error::Motion(e)
    }
}

impl From<EvalError> for Error {
    fn from(e: EvalError) -> Self {
        match e {
            EvalError::Motion(m) => Error::Motion(m),
            other => Error::Eval(other),
        }
    }
}

impl From<FitError> for Error {
    fn from(e: FitError) -> Self {
        match e {
            FitError::Input(msg) => Error::Input(msg),
            FitError::Cancelled => Error::Cancelled,
            FitError::Motion(m) => Error::Motion(m),
            FitError::Prior(p) => p.into(),
            FitError::Pae(p) => p.into(),
            FitError::Completion(c) => c.into(),
        }
    }
}

impl From<CompletionError> for Error {
    /// The network's problems with its input are the caller's; the rest
    /// (files, records, configs) the model's.
    fn from(e: CompletionError) -> Self {
        match e {
            CompletionError::Observation(_)
            | CompletionError::Invalid(_)
            | CompletionError::Data(_) => Error::Input(e.to_string()),
            CompletionError::Motion(m) => Error::Motion(m),
            CompletionError::Pae(p) => p.into(),
            other => Error::Model(other.to_string()),
        }
    }
}

impl From<PriorError> for Error {
    /// A prior's problems with its input (a skeleton it cannot read, bad
    /// values) are the caller's; the rest (files, records, configs) the model's.
    fn from(e: PriorError) -> Self {
        match e {
            PriorError::Skeleton(_) | PriorError::Invalid(_) | PriorError::Data(_) => {
                Error::Input(e.to_string())
            }
            PriorError::Motion(m) => Error::Motion(m),
            PriorError::Pae(p) => p.into(),
            other => Error::Model(other.to_string()),
        }
    }
}

impl From<PaeError> for Error {
    fn from(e: PaeError) -> Self {
        match e {
            PaeError::MotionTooShort { .. }
            | PaeError::NonFinite { .. }
            | PaeError::MissingJoint(_)
            | PaeError::Invalid(_)
            | PaeError::Data(_) => Error::Input(e.to_string()),
            PaeError::Motion(m) => Error::Motion(m),
            other => Error::Model(other.to_string()),
        }
    }
}

impl From<PyErr> for Error {
    fn from(e: PyErr) -> Self {
        Error::Python(e)
    }
}

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        match e {
            Error::Motion(m) => match m {
                MotionError::Bvh { .. } | MotionError::Asf { .. } | MotionError::Io { .. } => {
                    BvhError::new_err(m.to_string())
                }
                MotionError::BoneMap(_) => BoneMapError::new_err(m.to_string()),
                MotionError::Invalid(_) | MotionError::Dataset(_) => {
                    InputError::new_err(m.to_string())
                }
            },
            Error::Eval(e) => match e {
                EvalError::Unsupported { .. } | EvalError::Invalid(_) => {
                    InputError::new_err(e.to_string())
                }
                other => PhaseMPError::new_err(other.to_string()),
            },
            Error::Input(msg) => InputError::new_err(msg),
            Error::Model(msg) => ModelError::new_err(msg),
            Error::Cancelled => Cancelled::new_err("cancelled"),
            Error::Python(e) => e,
            Error::Panic(msg) => {
                PhaseMPError::new_err(format!("internal error (please report it as a bug): {msg}"))
            }
        }
    }
}

/// Shorthand for an [`Error::Input`].
pub fn input(msg: impl Into<String>) -> Error {
    Error::Input(msg.into())
}

fn panic_message(payload: Box<dyn std::any::Any + Send>) -> Error {
    let msg = if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    };
    Error::Panic(msg)
}

/// Runs `f` with the GIL held, turning errors and panics into Python exceptions.
/// For quick entry points (look-ups, conversions).
pub fn guard<T>(f: impl FnOnce() -> Result<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r.map_err(PyErr::from),
        Err(payload) => Err(panic_message(payload).into()),
    }
}

/// Runs `f` with the GIL released (other Python threads, e.g. Blender's UI, go
/// on), turning errors and panics into Python exceptions. For the heavy work.
pub fn run<T: Send>(py: Python<'_>, f: impl FnOnce() -> Result<T> + Send) -> PyResult<T> {
    match py.detach(|| catch_unwind(AssertUnwindSafe(f))) {
        Ok(r) => r.map_err(PyErr::from),
        Err(payload) => Err(panic_message(payload).into()),
    }
}

/// Panics inside the guard (GIL released, like the real work): the test suite
/// checks with it that a panic arrives as `PhaseMPError`, not `PanicException`.
#[pyfunction]
pub fn _panic_for_tests(py: Python<'_>, message: String) -> PyResult<()> {
    run(py, move || -> Result<()> { panic!("{message}") })
}

/// Adds the exception classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("PhaseMPError", py.get_type::<PhaseMPError>())?;
    m.add("BvhError", py.get_type::<BvhError>())?;
    m.add("BoneMapError", py.get_type::<BoneMapError>())?;
    m.add("ModelError", py.get_type::<ModelError>())?;
    m.add("InputError", py.get_type::<InputError>())?;
    m.add("Cancelled", py.get_type::<Cancelled>())?;
    Ok(())
}
