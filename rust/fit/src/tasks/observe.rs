//! Observations of full poses (keys, noisy mocap) for the energies, and an
//! anchor: a predicted motion observed with a small weight beside them.

use phasemp_motion::Motion;
use phasemp_prior::state::{encode, JOINTS};

use crate::energy::{Observations, ROTATIONS};
use crate::error::{FitError, Result};

/// World positions of every joint and the rotation slices of the state at
/// the frames where `weight[t] > 0` (canonical skeleton).
pub fn full_poses(motion: &Motion, weight: &[f32]) -> Result<Observations> {
    let frames = motion.frames();
    let positions = motion.global_positions();
    if positions.iter().any(|p| !p.is_finite()) || motion.rotations.iter().any(|q| !q.is_finite()) {
        return Err(FitError::Input(
            "the observed poses contain NaN or infinite values".into(),
        ));
    }
    let (states, _) = encode(motion)?;
    let n = ROTATIONS.len();
    let mut rotations = vec![0.0; frames * n];
    for t in 0..frames {
        rotations[t * n..(t + 1) * n].copy_from_slice(&states.frame(t)[ROTATIONS]);
    }
    let mut weights = vec![0.0; frames * JOINTS];
    for t in 0..frames {
        weights[t * JOINTS..(t + 1) * JOINTS].fill(weight[t]);
    }
    Ok(Observations {
        positions,
        weights,
        rotations,
        rotation_weights: weight.to_vec(),
        keypoints: None,
    })
}

/// A motion a fit is also drawn towards at every frame and joint, with
/// `weight` relative to an observation's 1: a prediction one trusts a little
/// (quality mode's completion network).
#[derive(Clone, Copy, Debug)]
pub struct Anchor<'a> {
    /// Canonical skeleton, the frames of the fit.
    pub motion: &'a Motion,
    pub weight: f32,
}

/// `obs` and the full poses of `anchor` as one set of observations with the
/// same quadratic energy up to a constant: per joint (and per frame for the
/// rotation slices) the weighted mean of the targets, weighted by the sum of
/// the weights. Keypoints stay `obs`'s.
pub fn anchored(obs: &Observations, anchor: &Anchor) -> Result<Observations> {
    let frames = obs.frames();
    if anchor.motion.frames() != frames {
        return Err(FitError::Input(format!(
            "the anchor has {} frames, the observations {frames}",
            anchor.motion.frames()
        )));
    }
    let a = full_poses(anchor.motion, &vec![anchor.weight; frames])?;
    let mut out = obs.clone();
    for k in 0..out.positions.len() {
        let (w0, w1) = (obs.weights[k], a.weights[k]);
        if w0 + w1 > 0.0 {
            out.positions[k] = (obs.positions[k] * w0 + a.positions[k] * w1) / (w0 + w1);
            out.weights[k] = w0 + w1;
        }
    }
    let n = ROTATIONS.len();
    for t in 0..frames {
        let (w0, w1) = (obs.rotation_weights[t], a.rotation_weights[t]);
        if w0 + w1 > 0.0 {
            for i in t * n..(t + 1) * n {
                out.rotations[i] = (obs.rotations[i] * w0 + a.rotations[i] * w1) / (w0 + w1);
            }
            out.rotation_weights[t] = w0 + w1;
        }
    }
    Ok(out)
}
