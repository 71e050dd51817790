//! `butterworth`: zero-phase (forward–backward) Butterworth low-pass smoothing,
//! order 4, cutoff 3 Hz at the motion's frame rate — the defaults of Blender's
//! Graph Editor *Butterworth Smooth*.
//!
//! # Coefficients
//!
//! Second-order sections from the `biquad` crate's RBJ low-pass
//! ([`biquad::Type::LowPass`]), which is the bilinear transform of the analogue
//! section `1 / (s² + s/Q + 1)` pre-warped at the cutoff. An order-`N`
//! Butterworth filter is the cascade of `⌊N/2⌋` such sections with
//! `Q_k = 1 / (2 cos θ_k)`, `θ_k = (2k + 1 + N mod 2)·π / (2N)` the angle of the
//! `k`-th pole pair from the negative real axis (for `N = 4`: `Q = 0.5412` and `1.3066`),
//! plus one first-order section ([`biquad::Type::SinglePoleLowPass`], the
//! pre-warped bilinear transform of `1 / (s + 1)`) when `N` is odd. The cascade
//! has the same transfer function as `scipy.signal.butter(N, fc, fs=fps)`.
//!
//! # Edges (what is implemented)
//!
//! As `scipy.signal.filtfilt(b, a)` / `sosfiltfilt` with their defaults, for the
//! whole filter: the signal is extended at both ends by odd reflection
//! (`2·x[0] − x[i]`, `2·x[n−1] − x[n−1−i]`) of `padlen = 3·(N + 1)` samples
//! (3 × the number of taps of the whole filter, 15 for order 4; limited to
//! `n − 1` for short signals, where scipy would refuse); each pass starts from the
//! filter's steady state for a constant input equal to its first sample
//! (scipy's `lfilter_zi`/`sosfilt_zi`, scaled by the first sample); the forward
//! pass runs over the extended signal, the backward pass over the reversed
//! result, and the padding is cut off. (Blender's own operator instead pads
//! with the F-curve's values beyond the selection and blends in/out; it is not
//! reproduced.)
//!
//! On a [`Motion`] the channels are the root translation and the four
//! components of each joint's hemisphere-continuous local quaternion,
//! normalised after; filtering is in `f64`.

use biquad::{Biquad, Coefficients, DirectForm2Transposed, ToHertz, Type, Q_BUTTERWORTH_F64};
use phasemp_motion::Motion;

use super::{filter_channels, noisy};
use crate::error::{EvalError, Result};
use crate::task::{Method, Observation, Prediction, TaskKind};

/// Benchmark order.
pub const DEFAULT_ORDER: usize = 4;
/// Benchmark cutoff, Hz.
pub const DEFAULT_CUTOFF_HZ: f32 = 3.0;

/// The sections of an order-`order` Butterworth low-pass with cutoff
/// `cutoff_hz` at sampling rate `fps` (see the module documentation).
///
/// Fails unless `order ≥ 1` and `0 < cutoff_hz < fps / 2`.
pub fn butterworth_sections(
    order: usize,
    cutoff_hz: f64,
    fps: f64,
) -> Result<Vec<Coefficients<f64>>> {
    if order == 0 {
        return Err(EvalError::Invalid(
            "Butterworth order must be at least 1".into(),
        ));
    }
    if !(fps.is_finite()
        && fps > 0.0
        && cutoff_hz.is_finite()
        && cutoff_hz > 0.0
        && cutoff_hz < 0.5 * fps)
    {
        return Err(EvalError::Invalid(format!(
            "Butterworth cutoff must lie in (0, {}) Hz at {fps} fps, got {cutoff_hz}",
            0.5 * fps
        )));
    }
    let bad = |e| EvalError::Invalid(format!("Butterworth coefficients: {e:?}"));
    let mut sections = Vec::with_capacity(order.div_ceil(2));
    for k in 0..order / 2 {
        // Angle of the k-th pole pair from the negative real axis.
        let theta = (2 * k + 1 + order % 2) as f64 * std::f64::consts::PI / (2 * order) as f64;
        let q = 1.0 / (2.0 * theta.cos());
        sections.push(
            Coefficients::<f64>::from_params(Type::LowPass, fps.hz(), cutoff_hz.hz(), q)
                .map_err(bad)?,
        );
    }
    if order % 2 == 1 {
        sections.push(
            Coefficients::<f64>::from_params(
                Type::SinglePoleLowPass,
                fps.hz(),
                cutoff_hz.hz(),
                Q_BUTTERWORTH_F64,
            )
            .map_err(bad)?,
        );
    }
    Ok(sections)
}

/// Steady-state section states `(s1, s2)` for a unit constant input to the
/// cascade (transposed direct form II), like scipy's `sosfilt_zi`.
fn steady_states(sections: &[Coefficients<f64>]) -> Vec<(f64, f64)> {
    let mut level = 1.0;
    sections
        .iter()
        .map(|c| {
            let gain = (c.b0 + c.b1 + c.b2) / (1.0 + c.a1 + c.a2);
            let (u, y) = (level, level * gain);
            let s2 = c.b2 * u - c.a2 * y;
            let s1 = s2 + c.b1 * u - c.a1 * y;
            level = y;
            (s1, s2)
        })
        .collect()
}

/// One causal pass of the cascade over `x`, starting from the steady state for
/// a constant input `x[0]`.
fn cascade(sections: &[Coefficients<f64>], zi: &[(f64, f64)], x: &[f64]) -> Vec<f64> {
    let x0 = x[0];
    let mut filters: Vec<DirectForm2Transposed<f64>> = sections
        .iter()
        .zip(zi)
        .map(|(c, &(s1, s2))| {
            let mut f = DirectForm2Transposed::<f64>::new(*c);
            f.s1 = s1 * x0;
            f.s2 = s2 * x0;
            f
        })
        .collect();
    x.iter()
        .map(|&v| filters.iter_mut().fold(v, |acc, f| f.run(acc)))
        .collect()
}

/// Zero-phase forward–backward filtering of `x` by the cascade `sections`,
/// with odd-reflection padding and steady-state initial conditions as
/// `scipy.signal.sosfiltfilt` (see the module documentation). Signals of fewer
/// than 2 samples come back unchanged.
pub fn filtfilt(sections: &[Coefficients<f64>], x: &[f64]) -> Vec<f64> {
    let n = x.len();
    if n < 2 || sections.is_empty() {
        return x.to_vec();
    }
    // Taps of the whole filter: 2 per section + 1, less the first-order sections.
    let zero_b2 = sections.iter().filter(|c| c.b2 == 0.0).count();
    let zero_a2 = sections.iter().filter(|c| c.a2 == 0.0).count();
    let ntaps = 2 * sections.len() + 1 - zero_b2.min(zero_a2);
    let pad = (3 * ntaps).min(n - 1);

    let mut ext = Vec::with_capacity(n + 2 * pad);
    ext.extend((1..=pad).rev().map(|i| 2.0 * x[0] - x[i]));
    ext.extend_from_slice(x);
    ext.extend((1..=pad).map(|i| 2.0 * x[n - 1] - x[n - 1 - i]));

    let zi = steady_states(sections);
    let mut y = cascade(sections, &zi, &ext);
    y.reverse();
    let mut y = cascade(sections, &zi, &y);
    y.reverse();
    y[pad..pad + n].to_vec()
}

/// Zero-phase Butterworth smoothing of a motion (root translation and
/// hemisphere-continuous quaternion components, normalised after), order
/// `order`, cutoff `cutoff_hz` at the motion's frame rate.
///
/// Fails unless `order ≥ 1` and `0 < cutoff_hz < fps / 2`.
pub fn butterworth_motion(m: &Motion, cutoff_hz: f32, order: usize) -> Result<Motion> {
    let sections = butterworth_sections(order, cutoff_hz as f64, m.fps as f64)?;
    Ok(filter_channels(m, |x| filtfilt(&sections, x)))
}

/// The `butterworth` baseline (denoise). `Default` is the benchmark's order 4, 3 Hz.
#[derive(Clone, Copy, Debug)]
pub struct Butterworth {
    pub cutoff_hz: f32,
    pub order: usize,
}

impl Default for Butterworth {
    fn default() -> Self {
        Butterworth {
            cutoff_hz: DEFAULT_CUTOFF_HZ,
            order: DEFAULT_ORDER,
        }
    }
}

impl Method for Butterworth {
    fn name(&self) -> &str {
        "butterworth"
    }

    fn supports(&self, task: TaskKind) -> bool {
        task == TaskKind::Denoise
    }

    fn predict(&self, task: TaskKind, observation: &Observation) -> Result<Prediction> {
        let motion = noisy(self, task, observation)?;
        Ok(Prediction::from_motion(butterworth_motion(
            motion,
            self.cutoff_hz,
            self.order,
        )?))
    }
}
