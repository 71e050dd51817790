//! Progress callbacks and cancellation for the long-running functions.
//!
//! Every long function takes `progress: Callable[[float], None] | None` (called
//! with a fraction in `[0, 1]`, from the thread that called the function, with
//! the GIL re-taken for the call) and `cancel: CancelToken | None`. Setting the
//! token from any thread makes the function raise `phasemp.Cancelled` at its
//! next check; nothing is returned.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use pyo3::prelude::*;

use crate::errors::{Error, Result};

/// A flag that asks running work to stop. Thread-safe; cheap to check.
#[pyclass(module = "phasemp._native", frozen)]
#[derive(Clone, Default)]
pub struct CancelToken {
    flag: Arc<AtomicBool>,
}

#[pymethods]
impl CancelToken {
    #[new]
    fn new() -> Self {
        CancelToken::default()
    }

    /// Asks the work that holds this token to stop (it raises `Cancelled`).
    fn cancel(&self) {
        self.flag.store(true, Ordering::SeqCst);
    }

    /// True once `cancel()` was called.
    #[getter]
    fn cancelled(&self) -> bool {
        self.flag.load(Ordering::SeqCst)
    }

    fn __repr__(&self) -> String {
        format!(
            "CancelToken(cancelled={})",
            if self.cancelled() { "True" } else { "False" }
        )
    }
}

/// The progress callback and cancel flag of one call, usable without the GIL.
pub struct Progress {
    callback: Option<Py<PyAny>>,
    cancel: Option<Arc<AtomicBool>>,
}

impl Progress {
    pub fn new(callback: Option<Py<PyAny>>, cancel: Option<&CancelToken>) -> Progress {
        Progress {
            callback,
            cancel: cancel.map(|c| c.flag.clone()),
        }
    }

    /// `Err(Cancelled)` when the token is set.
    pub fn check(&self) -> Result<()> {
        match &self.cancel {
            Some(f) if f.load(Ordering::SeqCst) => Err(Error::Cancelled),
            _ => Ok(()),
        }
    }

    /// Checks the token, then reports `fraction` (clamped to `[0, 1]`) to the
    /// callback. An exception raised by the callback stops the work and
    /// propagates unchanged.
    pub fn report(&self, fraction: f64) -> Result<()> {
        self.check()?;
        if let Some(cb) = &self.callback {
            Python::attach(|py| cb.call1(py, (fraction.clamp(0.0, 1.0),)).map(drop))?;
        }
        Ok(())
    }

    /// Runs `f` between a 0 and a 1 report, checking the token on both sides:
    /// a cancel that arrives while `f` runs discards its result.
    pub fn step<T>(&self, f: impl FnOnce() -> Result<T>) -> Result<T> {
        self.report(0.0)?;
        let out = f()?;
        self.report(1.0)?;
        Ok(out)
    }
}

impl Progress {
    /// Runs a fit with a [`phasemp_fit::Control`] wired to this progress: the
    /// fit's `(done, total)` iterations are reported as a fraction, the
    /// caller's token (checked at each report) cancels the fit, and an
    /// exception raised by the callback stops the fit and is what the caller gets.
    pub fn fit<T>(
        &self,
        f: impl FnOnce(&mut phasemp_fit::Control) -> phasemp_fit::Result<T>,
    ) -> Result<T> {
        self.report(0.0)?;
        let token = phasemp_fit::CancelToken::new();
        let mut failure: Option<Error> = None;
        let mut tick = |done: usize, total: usize| {
            if failure.is_some() {
                return;
            }
            if let Err(e) = self.report(done as f64 / total.max(1) as f64) {
                failure = Some(e);
                token.cancel();
            }
        };
        let out = f(&mut phasemp_fit::Control {
            cancel: Some(&token),
            progress: Some(&mut tick),
        });
        if let Some(e) = failure {
            return Err(e);
        }
        let out = out?;
        self.report(1.0)?;
        Ok(out)
    }
}
