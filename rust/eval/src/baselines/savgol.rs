//! `savgol`: Savitzky–Golay smoothing, window 9, polynomial order 3.
//!
//! The coefficients come from the least-squares fit itself, for any odd window
//! `w = 2m + 1` and order `p < w`: with the design matrix
//! `A[i][k] = ((i − m)/m)^k` (`i < w`, `k ≤ p`; the scaling only helps
//! conditioning), the hat matrix `H = A · A⁺` (`A⁺` the pseudo-inverse) maps a
//! window of samples to the fitted polynomial's values at the window's
//! positions. Row `m` is the classic smoothing kernel (for `w = 9, p = 3`:
//! `(−21, 14, 39, 54, 59, 54, 39, 14, −21) / 231`).
//!
//! Edges as `scipy.signal.savgol_filter(mode='interp')`: the first `m` and the
//! last `m` outputs are the polynomial fitted to the first (last) full window,
//! evaluated at those positions (rows `0…m−1` and `m+1…w−1` of `H`). A signal
//! shorter than the window is fitted with the largest odd window that fits and
//! an order reduced below it (scipy would refuse).
//!
//! On a [`Motion`] the channels are those of the other denoisers: root
//! translation and the four components of each joint's hemisphere-continuous
//! local quaternion, normalised after.

use nalgebra::DMatrix;
use phasemp_motion::Motion;

use super::{filter_channels, noisy};
use crate::error::{EvalError, Result};
use crate::task::{Method, Observation, Prediction, TaskKind};

/// Benchmark window.
pub const DEFAULT_WINDOW: usize = 9;
/// Benchmark polynomial order.
pub const DEFAULT_ORDER: usize = 3;

fn check(window: usize, order: usize) -> Result<()> {
    if window == 0 || window % 2 == 0 {
        return Err(EvalError::Invalid(format!(
            "Savitzky–Golay window must be odd and positive, got {window}"
        )));
    }
    if order >= window {
        return Err(EvalError::Invalid(format!(
            "Savitzky–Golay order {order} must be below the window {window}"
        )));
    }
    Ok(())
}

/// The hat matrix `H` (`window × window`): row `r` gives the weights that
/// evaluate the least-squares polynomial of degree `order`, fitted to a window
/// of samples, at position `r` of the window.
///
/// Fails unless `window` is odd and `order < window`.
pub fn savgol_projection(window: usize, order: usize) -> Result<DMatrix<f64>> {
    check(window, order)?;
    let m = (window / 2) as f64;
    let scale = if m > 0.0 { m } else { 1.0 };
    let a = DMatrix::from_fn(window, order + 1, |i, k| {
        ((i as f64 - m) / scale).powi(k as i32)
    });
    let pinv = a
        .clone()
        .pseudo_inverse(1e-12)
        .map_err(|e| EvalError::Invalid(format!("Savitzky–Golay fit: {e}")))?;
    Ok(a * pinv)
}

/// The smoothing kernel (centre row of [`savgol_projection`]), `[window]`.
pub fn savgol_coefficients(window: usize, order: usize) -> Result<Vec<f64>> {
    let h = savgol_projection(window, order)?;
    let m = window / 2;
    Ok(h.row(m).iter().copied().collect())
}

/// Applies the filter with a precomputed hat matrix (window = its size).
fn apply(h: &DMatrix<f64>, x: &[f64]) -> Vec<f64> {
    let w = h.nrows();
    let n = x.len();
    let m = w / 2;
    let mut y = vec![0.0; n];
    let dot = |row: usize, start: usize| (0..w).map(|i| h[(row, i)] * x[start + i]).sum::<f64>();
    for (f, out) in y.iter_mut().enumerate().take(n - m).skip(m) {
        *out = dot(m, f - m);
    }
    for j in 0..m {
        y[j] = dot(j, 0);
        y[n - w + m + 1 + j] = dot(m + 1 + j, n - w);
    }
    y
}

/// Savitzky–Golay smoothing of one signal with `mode='interp'` edges (see the
/// module documentation).
///
/// Fails unless `window` is odd and `order < window`.
pub fn savgol_filter(x: &[f64], window: usize, order: usize) -> Result<Vec<f64>> {
    check(window, order)?;
    let h = fitting_projection(x.len(), window, order)?;
    Ok(match h {
        Some(h) => apply(&h, x),
        None => x.to_vec(),
    })
}

/// The hat matrix for a signal of `n` samples (window shrunk to fit), or `None`
/// when there is nothing to smooth.
fn fitting_projection(n: usize, window: usize, order: usize) -> Result<Option<DMatrix<f64>>> {
    if n == 0 {
        return Ok(None);
    }
    let w = if window <= n {
        window
    } else if n % 2 == 1 {
        n
    } else {
        n - 1
    };
    let p = order.min(w - 1);
    if w == 1 {
        return Ok(None);
    }
    Ok(Some(savgol_projection(w, p)?))
}

/// Savitzky–Golay smoothing of a motion's root translation and
/// hemisphere-continuous quaternion components (normalised after).
///
/// Fails unless `window` is odd and `order < window`.
pub fn savgol_motion(m: &Motion, window: usize, order: usize) -> Result<Motion> {
    check(window, order)?;
    match fitting_projection(m.frames(), window, order)? {
        Some(h) => Ok(filter_channels(m, |x| apply(&h, x))),
        None => Ok(m.clone()),
    }
}

/// The `savgol` baseline (denoise). `Default` is the benchmark's window 9, order 3.
#[derive(Clone, Copy, Debug)]
pub struct SavGol {
    pub window: usize,
    pub order: usize,
}

impl Default for SavGol {
    fn default() -> Self {
        SavGol {
            window: DEFAULT_WINDOW,
            order: DEFAULT_ORDER,
        }
    }
}

impl Method for SavGol {
    fn name(&self) -> &str {
        "savgol"
    }

    fn supports(&self, task: TaskKind) -> bool {
        task == TaskKind::Denoise
    }

    fn predict(&self, task: TaskKind, observation: &Observation) -> Result<Prediction> {
        let motion = noisy(self, task, observation)?;
        Ok(Prediction::from_motion(savgol_motion(
            motion,
            self.window,
            self.order,
        )?))
    }
}
