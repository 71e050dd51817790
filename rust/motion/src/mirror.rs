//! Left–right mirroring of a motion (the standard augmentation of motion
//! priors: it doubles the data and balances gaits).
//!
//! The mirror is the reflection `M = diag(−1, 1, 1)` through the body's
//! sagittal plane `x = 0` of the skeleton's rest pose, with every joint
//! swapped for its partner (`_L` ⇄ `_R`). For a skeleton whose rest is
//! symmetric under `M` (the canonical skeleton is), joint `j` of the mirrored
//! motion stands where `M` puts joint `π(j)` of the original:
//!
//! * root translation `t' = M·t`;
//! * local rotation `q'_j = M·q_{π(j)}·M`, which for a unit quaternion
//!   `(x, y, z, w)` is `(x, −y, −z, w)` (a rotation axis is a pseudovector: its
//!   component normal to the mirror stays, the others flip).

use crate::error::{MotionError, Result};
use crate::motion::Motion;
use crate::skeleton::Skeleton;
use glam::{Quat, Vec3};

/// Rest offsets may differ from their mirrored partner's by this much, metres.
pub const SYMMETRY_TOLERANCE: f32 = 1e-3;

/// The partner of each joint of `skeleton` (its own index for a joint on the
/// mid-line): `Name_L` ⇄ `Name_R`.
pub fn mirror_pairs(skeleton: &Skeleton) -> Vec<usize> {
    let names: Vec<&str> = skeleton.joints.iter().map(|j| j.name.as_str()).collect();
    names
        .iter()
        .enumerate()
        .map(|(j, name)| {
            let partner = if let Some(stem) = name.strip_suffix("_L") {
                format!("{stem}_R")
            } else if let Some(stem) = name.strip_suffix("_R") {
                format!("{stem}_L")
            } else {
                return j;
            };
            names.iter().position(|n| *n == partner).unwrap_or(j)
        })
        .collect()
}

fn reflect(v: Vec3) -> Vec3 {
    Vec3::new(-v.x, v.y, v.z)
}

fn reflect_rotation(q: Quat) -> Quat {
    Quat::from_xyzw(q.x, -q.y, -q.z, q.w)
}

/// `motion` mirrored left–right. Its skeleton's rest must be symmetric under
/// the mirror (each offset the reflection of its partner's, within
/// [`SYMMETRY_TOLERANCE`]) and partners must hang from partners.
pub fn mirrored(motion: &Motion) -> Result<Motion> {
    let skeleton = &motion.skeleton;
    let pairs = mirror_pairs(skeleton);
    for (j, joint) in skeleton.joints.iter().enumerate() {
        let partner = &skeleton.joints[pairs[j]];
        let parent_ok = match (joint.parent, partner.parent) {
            (None, None) => true,
            (Some(a), Some(b)) => pairs[a] == b,
            _ => false,
        };
        let offset_ok = joint.parent.is_none()
            || (reflect(partner.offset) - joint.offset).length() <= SYMMETRY_TOLERANCE;
        if !parent_ok || !offset_ok {
            return Err(MotionError::Invalid(format!(
                "cannot mirror: joint '{}' is not the mirror image of '{}' in the rest pose",
                joint.name, partner.name
            )));
        }
    }
    let n = skeleton.len();
    let mut translations = motion.translations.clone();
    let mut rotations = motion.rotations.clone();
    for f in 0..motion.frames() {
        let base = f * n;
        for j in 0..n {
            rotations[base + j] = reflect_rotation(motion.rotations[base + pairs[j]]);
            if skeleton.joints[j].parent.is_none() {
                translations[base + j] = reflect(motion.translations[base + j]);
            }
        }
    }
    Motion::new(skeleton.clone(), motion.fps, translations, rotations)
}
