//! Observations of full poses (keys, noisy mocap) for the energies.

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
