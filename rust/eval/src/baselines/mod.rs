//! The classical baselines of BENCHMARKS.md, one file each.
//!
//! | name          | tasks                 | what it does                                            |
//! |---------------|-----------------------|---------------------------------------------------------|
//! | `zerovel`     | transition, keys      | holds the last known pose over every unknown span       |
//! | `interp`      | transition, keys      | root LERP, local rotation SLERP between known frames    |
//! | `bezier`      | keys, transition      | per channel Bézier with Blender's auto-clamped handles  |
//! | `noisy`       | denoise               | the input itself                                        |
//! | `butterworth` | denoise               | zero-phase Butterworth, order 4, 3 Hz                   |
//! | `savgol`      | denoise               | Savitzky–Golay, window 9, order 3                       |
//! | `linear`      | occlusion             | per joint linear interpolation of positions             |
//!
//! Every baseline is a pure function on [`Motion`] or on arrays (usable from the
//! Python API and Blender: [`zerovel_motion`], [`interp_motion`], [`bezier_motion`],
//! [`butterworth_motion`], [`savgol_motion`], [`linear_positions`], …) and a
//! struct implementing [`Method`] for the harness. [`all`] lists them with the
//! benchmark parameters, [`by_name`] finds one.
//!
//! Conventions shared by the pose baselines (`zerovel`, `interp`, `bezier`):
//! known frames come back bit-for-bit; the root (joint 0) translation is the
//! global position and is interpolated; the other joints' translations are their
//! (near constant) offsets and are copied from the nearest known frame before
//! (or, before the first known frame, after) each unknown frame. Frames outside
//! the range of known frames hold the nearest known pose (constant extrapolation).

use glam::{Quat, Vec3};
use phasemp_motion::{rotation, Motion};

use crate::error::{EvalError, Result};
use crate::task::{Method, Observation, TaskKind};

pub mod bezier;
pub mod butterworth;
pub mod interp;
pub mod linear;
pub mod noisy;
pub mod savgol;
pub mod zerovel;

pub use bezier::{
    auto_clamped_handles, bezier_channel, bezier_motion, eval_bezier, Bezier, BezierKey,
};
pub use butterworth::{butterworth_motion, butterworth_sections, filtfilt, Butterworth};
pub use interp::{interp_motion, Interp};
pub use linear::{linear_fill, linear_positions, Linear};
pub use noisy::{noisy_motion, Noisy};
pub use savgol::{savgol_coefficients, savgol_filter, savgol_motion, savgol_projection, SavGol};
pub use zerovel::{zerovel_motion, ZeroVel};

/// Every classical baseline with the parameters of BENCHMARKS.md.
pub fn all() -> Vec<Box<dyn Method>> {
    vec![
        Box::new(ZeroVel),
        Box::new(Interp),
        Box::new(Bezier),
        Box::new(Noisy),
        Box::new(Butterworth::default()),
        Box::new(SavGol::default()),
        Box::new(Linear),
    ]
}

/// The baseline called `name` (as [`Method::name`] spells it), with the
/// benchmark parameters.
pub fn by_name(name: &str) -> Option<Box<dyn Method>> {
    all().into_iter().find(|m| m.name() == name)
}

// ---------------------------------------------------------------------------
// Helpers shared by the baselines.
// ---------------------------------------------------------------------------

/// The error for a task a method does not run.
pub(crate) fn unsupported(method: &str, task: TaskKind) -> EvalError {
    EvalError::Unsupported {
        method: method.to_string(),
        task: task.name().to_string(),
    }
}

/// The error for an observation of the wrong kind.
pub(crate) fn wrong_observation(method: &str, expected: &str) -> EvalError {
    EvalError::Invalid(format!(
        "method '{method}' expects an observation of {expected}"
    ))
}

/// Unpacks `Observation::Poses` after checking the task.
pub(crate) fn poses<'a>(
    method: &dyn Method,
    task: TaskKind,
    observation: &'a Observation,
) -> Result<(&'a Motion, &'a [bool])> {
    if !method.supports(task) {
        return Err(unsupported(method.name(), task));
    }
    match observation {
        Observation::Poses { motion, known } => Ok((motion, known.as_slice())),
        _ => Err(wrong_observation(method.name(), "known poses")),
    }
}

/// Unpacks `Observation::Noisy` after checking the task.
pub(crate) fn noisy<'a>(
    method: &dyn Method,
    task: TaskKind,
    observation: &'a Observation,
) -> Result<&'a Motion> {
    if !method.supports(task) {
        return Err(unsupported(method.name(), task));
    }
    match observation {
        Observation::Noisy { motion } => Ok(motion),
        _ => Err(wrong_observation(method.name(), "noisy poses")),
    }
}

/// Indices of the known frames; checks the mask length and that one frame is known.
pub(crate) fn known_frames(m: &Motion, known: &[bool]) -> Result<Vec<usize>> {
    if known.len() != m.frames() {
        return Err(EvalError::Invalid(format!(
            "known mask has {} entries for {} frames",
            known.len(),
            m.frames()
        )));
    }
    let keys: Vec<usize> = (0..known.len()).filter(|&f| known[f]).collect();
    if keys.is_empty() {
        return Err(EvalError::Invalid(
            "no known frame to interpolate from".into(),
        ));
    }
    Ok(keys)
}

pub(crate) use phasemp_motion::keyed::hold_known;

/// Applies a 1D filter to the denoising channels of a motion: the root
/// translation (x, y, z) and the four components of every joint's local
/// quaternion, made hemisphere-continuous over time first and normalised after.
/// The other joints' translations (their offsets) are kept. Channels are
/// filtered in `f64`.
#[allow(clippy::needless_range_loop)]
pub(crate) fn filter_channels(m: &Motion, filter: impl Fn(&[f64]) -> Vec<f64>) -> Motion {
    let n = m.joints();
    let frames = m.frames();
    let mut out = m.clone();

    // Root translation.
    for axis in 0..3 {
        let x: Vec<f64> = (0..frames)
            .map(|f| m.translation(f, 0)[axis] as f64)
            .collect();
        let y = filter(&x);
        for (f, v) in y.iter().enumerate() {
            out.translations[f * n][axis] = *v as f32;
        }
    }

    // Rotations, joint by joint.
    for j in 0..n {
        let mut q: Vec<Quat> = (0..frames).map(|f| m.rotation(f, j)).collect();
        rotation::make_continuous(&mut q, 1);
        let comps: Vec<Vec<f64>> = (0..4)
            .map(|c| {
                let x: Vec<f64> = q.iter().map(|q| q.to_array()[c] as f64).collect();
                filter(&x)
            })
            .collect();
        for f in 0..frames {
            let v = [comps[0][f], comps[1][f], comps[2][f], comps[3][f]];
            let norm = v.iter().map(|c| c * c).sum::<f64>().sqrt();
            out.rotations[f * n + j] = if norm > 1e-12 && norm.is_finite() {
                Quat::from_xyzw(
                    (v[0] / norm) as f32,
                    (v[1] / norm) as f32,
                    (v[2] / norm) as f32,
                    (v[3] / norm) as f32,
                )
            } else {
                m.rotation(f, j)
            };
        }
    }
    out
}

/// Horizontal unit vector, or `None` when `v` has no horizontal extent.
pub(crate) fn horizontal(v: Vec3) -> Option<Vec3> {
    let h = Vec3::new(v.x, 0.0, v.z);
    let l = h.length();
    (l > 1e-6).then(|| h / l)
}
