//! NPSS, the normalised power spectrum similarity of LaFAN1.
//!
//! For every feature (each of the 4 components of each joint's global
//! quaternion) over the counted frames of a window, in frame order:
//! 1. power spectrum `P[k] = Re(FFT(x)[k])²`, `k = 0..T` (the full, two-sided
//!    spectrum; LaFAN1 takes the real part of the FFT before squaring);
//! 2. normalise to sum 1 and take the cumulative sum;
//! 3. EMD = L1 distance of the predicted and ground-truth cumulative spectra.
//!
//! NPSS is the average of the EMDs weighted by each ground-truth feature's total
//! power `Σ_k P_gt[k]`. Over a batch, the average runs over every feature of
//! every window at once ([`Npss`]), as LaFAN1's `fast_npss` does on its batch.
//!
//! Signs: the ground-truth quaternions of each joint are made hemisphere-continuous
//! over the counted frames (as LaFAN1's data are), and each predicted quaternion
//! takes the sign that agrees with the ground truth's at that frame; so NPSS does
//! not depend on the sign of any input quaternion.
//!
//! Degenerate features: a ground-truth feature with zero total power has zero
//! weight and is skipped; a predicted feature with zero total power has an
//! all-zero normalised spectrum (its EMD is then the sum of the ground truth's
//! cumulative spectrum, not NaN).

use glam::{Quat, Vec4};
use rustfft::num_complex::Complex;
use rustfft::FftPlanner;
use serde::{Deserialize, Serialize};

use super::l2::aligned;
use super::{check_mask, check_pair, counted};
use crate::error::{EvalError, Result};

/// NPSS accumulated over windows: `Σ w·EMD / Σ w` over all features seen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Npss {
    /// `Σ` over features of ground-truth power × EMD.
    pub weighted_emd: f64,
    /// `Σ` over features of ground-truth power.
    pub power: f64,
    /// Features with non-zero ground-truth power.
    pub features: u64,
    /// Windows added.
    pub windows: u64,
}

impl Npss {
    pub fn new() -> Npss {
        Npss::default()
    }

    /// Adds one window.
    ///
    /// `pred`, `gt`: `[frames * joints]` global rotations; `frames`: frame mask
    /// `[frames]` of the frames whose spectrum is taken (`None`: all), taken in
    /// order as one time series (for in-betweening: the predicted frames).
    pub fn add(
        &mut self,
        pred: &[Quat],
        gt: &[Quat],
        joints: usize,
        frames: Option<&[bool]>,
    ) -> Result<()> {
        let n = check_pair(pred, gt, joints, "npss")?;
        check_mask(frames, n, "npss")?;
        let sel: Vec<usize> = (0..n).filter(|&f| counted(frames, f)).collect();
        let t = sel.len();
        if t == 0 {
            return Err(EvalError::Invalid("npss: no frames counted".into()));
        }
        let fft = FftPlanner::<f64>::new().plan_fft_forward(t);
        let mut buf_g = vec![Complex::new(0.0, 0.0); t];
        let mut buf_p = vec![Complex::new(0.0, 0.0); t];
        let mut gt_series = vec![Vec4::ZERO; t];
        let mut pred_series = vec![Vec4::ZERO; t];
        for j in 0..joints {
            let mut prev: Option<Quat> = None;
            for (k, &f) in sel.iter().enumerate() {
                let mut g = gt[f * joints + j].normalize();
                if let Some(p) = prev {
                    if g.dot(p) < 0.0 {
                        g = -g;
                    }
                }
                prev = Some(g);
                gt_series[k] = Vec4::from(g);
                pred_series[k] = Vec4::from(aligned(pred[f * joints + j], g));
            }
            for c in 0..4 {
                for k in 0..t {
                    buf_g[k] = Complex::new(gt_series[k][c] as f64, 0.0);
                    buf_p[k] = Complex::new(pred_series[k][c] as f64, 0.0);
                }
                fft.process(&mut buf_g);
                fft.process(&mut buf_p);
                let total_g: f64 = buf_g.iter().map(|z| z.re * z.re).sum();
                let total_p: f64 = buf_p.iter().map(|z| z.re * z.re).sum();
                if total_g <= 0.0 {
                    continue;
                }
                let (mut cg, mut cp, mut emd) = (0.0, 0.0, 0.0);
                for k in 0..t {
                    cg += buf_g[k].re * buf_g[k].re / total_g;
                    if total_p > 0.0 {
                        cp += buf_p[k].re * buf_p[k].re / total_p;
                    }
                    emd += (cp - cg).abs();
                }
                self.weighted_emd += total_g * emd;
                self.power += total_g;
                self.features += 1;
            }
        }
        self.windows += 1;
        Ok(())
    }

    /// Combines accumulators (e.g. filled in parallel).
    pub fn merge(&mut self, other: &Npss) {
        self.weighted_emd += other.weighted_emd;
        self.power += other.power;
        self.features += other.features;
        self.windows += other.windows;
    }

    /// NPSS over everything added, or `None` when no feature had power.
    pub fn value(&self) -> Option<f64> {
        (self.power > 0.0).then(|| self.weighted_emd / self.power)
    }
}

/// NPSS of one window (shapes as [`Npss::add`]); `None` when no ground-truth
/// feature has power.
pub fn npss(
    pred: &[Quat],
    gt: &[Quat],
    joints: usize,
    frames: Option<&[bool]>,
) -> Result<Option<f64>> {
    let mut n = Npss::new();
    n.add(pred, gt, joints, frames)?;
    Ok(n.value())
}
