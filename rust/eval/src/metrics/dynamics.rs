//! Finite-difference metrics: acceleration error and jitter.

use glam::{DVec3, Vec3};

use super::{check_pair, Mean, MM};
use crate::error::{EvalError, Result};

/// Second difference at interior frame `t`: `p[t+1] − 2 p[t] + p[t−1]`.
fn second(p: &[Vec3], joints: usize, t: usize, j: usize) -> DVec3 {
    let at = |f: usize| p[f * joints + j].as_dvec3();
    at(t + 1) - 2.0 * at(t) + at(t - 1)
}

/// Acceleration error, mm/frame²: mean over interior frames `t = 1..frames-1`
/// and all joints of `|a_pred − a_gt|`, with `a[t] = p[t+1] − 2 p[t] + p[t−1]`
/// on global positions.
///
/// `pred`, `gt`: `[frames * joints]`, metres. Item: one (frame, joint) pair, so
/// a window has `(frames − 2) · joints` items (none below 3 frames).
pub fn accel_error(pred: &[Vec3], gt: &[Vec3], joints: usize) -> Result<Mean> {
    let frames = check_pair(pred, gt, joints, "accel_error")?;
    let mut m = Mean::EMPTY;
    for t in 1..frames.saturating_sub(1) {
        for j in 0..joints {
            m.push((second(pred, joints, t, j) - second(gt, joints, t, j)).length() * MM);
        }
    }
    Ok(m)
}

/// Jitter, mm/frame³: mean over `t = 0..frames-3` and all joints of
/// `|p[t+3] − 3 p[t+2] + 3 p[t+1] − p[t]|` (third difference of global positions).
///
/// `positions`: `[frames * joints]`, metres (the prediction; pass the ground
/// truth for its own jitter). Item: one (frame, joint) pair, `(frames − 3) · joints`
/// per window.
pub fn jitter(positions: &[Vec3], joints: usize) -> Result<Mean> {
    if joints == 0 || positions.len() % joints != 0 {
        return Err(EvalError::Invalid(format!(
            "jitter: {} positions is not frames × {joints}",
            positions.len()
        )));
    }
    let frames = positions.len() / joints;
    let at = |f: usize, j: usize| positions[f * joints + j].as_dvec3();
    let mut m = Mean::EMPTY;
    for t in 0..frames.saturating_sub(3) {
        for j in 0..joints {
            let d = at(t + 3, j) - 3.0 * at(t + 2, j) + 3.0 * at(t + 1, j) - at(t, j);
            m.push(d.length() * MM);
        }
    }
    Ok(m)
}
