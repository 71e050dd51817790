//! Cancelling and progress: a flag the fit checks every iteration and a
//! callback it reports to.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use crate::error::{FitError, Result};

/// A cancel flag shared with the caller (a UI thread, a signal handler…).
#[derive(Clone, Debug, Default)]
pub struct CancelToken(Arc<AtomicBool>);

impl CancelToken {
    pub fn new() -> CancelToken {
        CancelToken::default()
    }

    pub fn cancel(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// Where a fit reports to: `progress(done, total)` in iterations over the
/// whole fit, and the cancel flag.
pub struct Control<'a> {
    pub cancel: Option<&'a CancelToken>,
    pub progress: Option<&'a mut dyn FnMut(usize, usize)>,
}

impl<'a> Control<'a> {
    /// No cancelling, no progress.
    pub fn none() -> Control<'static> {
        Control {
            cancel: None,
            progress: None,
        }
    }

    pub(crate) fn tick(&mut self, done: usize, total: usize) -> Result<()> {
        if self.cancel.is_some_and(|c| c.is_cancelled()) {
            return Err(FitError::Cancelled);
        }
        if let Some(p) = self.progress.as_mut() {
            p(done, total);
        }
        Ok(())
    }
}
