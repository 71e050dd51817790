//! Window normalisation (BENCHMARKS.md): translate so that the `Hips` XZ position
//! at the reference frame is the origin (Y unchanged), and rotate about +Y so that
//! the `Hips` heading there faces +Z.
//!
//! The heading comes from geometry, not from joint axes (Bandai's zero pose has
//! baked orientations, so a joint's local +Z says nothing about where the body
//! faces): the body's left-to-right vectors across the hips and the shoulders,
//! `(UpperLeg_L − UpperLeg_R) + (UpperArm_L − UpperArm_R)` (the shoulders only
//! when the skeleton has them), crossed with up (+Y), point forward; the heading
//! is the yaw of that vector's horizontal projection. Summing the raw vectors
//! weights each line by its width (Bandai: shoulders ≈ 2× hips); this is the same
//! definition as `phasemp_motion::heading::try_heading_from_positions`, so the
//! training data and the benchmark windows face the same way. Y is up, and a
//! character facing +Z has its left at +X.
//!
//! Rotating a motion rotates only its root joint: its local rotation is
//! left-multiplied by the yaw and its translation (its global position) is
//! rotated, so every global position `p` becomes `R_y (p − origin)`.

use glam::{Quat, Vec3};
use phasemp_motion::heading::try_heading_from_positions;
use phasemp_motion::{Motion, Skeleton};

use crate::error::{EvalError, Result};
use crate::metrics::joint_index;

/// Heading of one frame, radians in `(−π, π]`: the yaw about +Y that turns +Z onto the body's
/// horizontal forward direction (`atan2(f.x, f.z)`; 0 = facing +Z, π/2 = facing +X), as
/// [`phasemp_motion::heading::try_heading_from_positions`] defines it.
///
/// `positions`: global positions of one frame, `[joints]`, metres.
/// Needs `UpperLeg_L` and `UpperLeg_R`; uses `UpperArm_L`/`UpperArm_R` too when
/// present. Errors on missing joints or a (nearly) vertical left-to-right vector.
pub fn try_heading(positions: &[Vec3], skeleton: &Skeleton) -> Result<f32> {
    if positions.len() != skeleton.len() {
        return Err(EvalError::Invalid(format!(
            "heading: {} positions for {} joints",
            positions.len(),
            skeleton.len()
        )));
    }
    joint_index(skeleton, "UpperLeg_L")?;
    joint_index(skeleton, "UpperLeg_R")?;
    try_heading_from_positions(positions, skeleton)
        .ok_or_else(|| EvalError::Invalid("heading: the left-to-right vector is vertical".into()))
}

/// [`try_heading`] for the evaluation skeleton.
///
/// # Panics
/// When the skeleton lacks `UpperLeg_L`/`UpperLeg_R` or the left-to-right vector
/// is vertical.
pub fn heading(positions: &[Vec3], skeleton: &Skeleton) -> f32 {
    try_heading(positions, skeleton).expect("heading")
}

/// The rigid map of one window's normalisation: `p ↦ R_y(yaw) (p − origin)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Normalisation {
    /// The `Hips` position at the reference frame with `y = 0`, metres.
    pub origin: Vec3,
    /// Rotation applied about +Y, radians (minus the reference heading).
    pub yaw: f32,
}

impl Normalisation {
    /// The normalisation of `motion` at `reference_frame` (needs `Hips`,
    /// `UpperLeg_L`, `UpperLeg_R`).
    pub fn at(motion: &Motion, reference_frame: usize) -> Result<Normalisation> {
        if reference_frame >= motion.frames() {
            return Err(EvalError::Invalid(format!(
                "normalise: reference frame {reference_frame} is outside 0..{}",
                motion.frames()
            )));
        }
        let pose = motion.global_pose(reference_frame);
        Normalisation::from_pose(&pose.positions, &motion.skeleton)
    }

    /// The normalisation that puts this pose (`[joints]` global positions) at the
    /// origin facing +Z.
    pub fn from_pose(positions: &[Vec3], skeleton: &Skeleton) -> Result<Normalisation> {
        let yaw = -try_heading(positions, skeleton)?;
        let h = positions[joint_index(skeleton, "Hips")?];
        Ok(Normalisation {
            origin: Vec3::new(h.x, 0.0, h.z),
            yaw,
        })
    }

    pub fn rotation(&self) -> Quat {
        Quat::from_rotation_y(self.yaw)
    }

    /// A global position.
    pub fn apply_point(&self, p: Vec3) -> Vec3 {
        self.rotation() * (p - self.origin)
    }

    /// A global rotation (or the root's local rotation).
    pub fn apply_rotation(&self, q: Quat) -> Quat {
        (self.rotation() * q).normalize()
    }

    /// Global positions in place, any shape.
    pub fn apply_positions(&self, positions: &mut [Vec3]) {
        for p in positions {
            *p = self.apply_point(*p);
        }
    }

    /// The whole motion: the root joint's (joint 0) translation and rotation of
    /// every frame are transformed; other joints' local transforms are unchanged.
    pub fn apply(&self, motion: &Motion) -> Motion {
        let mut out = motion.clone();
        let n = motion.joints();
        for f in 0..motion.frames() {
            out.translations[f * n] = self.apply_point(motion.translations[f * n]);
            out.rotations[f * n] = self.apply_rotation(motion.rotations[f * n]);
        }
        out
    }
}

/// Normalises a window at `reference_frame` (see the module docs).
pub fn try_normalise(motion: &Motion, reference_frame: usize) -> Result<Motion> {
    Ok(Normalisation::at(motion, reference_frame)?.apply(motion))
}

/// [`try_normalise`] for the evaluation skeleton.
///
/// # Panics
/// When `reference_frame` is out of range, the skeleton lacks `Hips`,
/// `UpperLeg_L` or `UpperLeg_R`, or the left-to-right vector is vertical.
pub fn normalise(motion: &Motion, reference_frame: usize) -> Motion {
    try_normalise(motion, reference_frame).expect("normalise")
}
