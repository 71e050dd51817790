//! Retargeting onto the canonical skeleton by bone map.
//!
//! * [`canonical`] — the canonical skeleton (Bandai's joints in a clean T-pose,
//!   Bandai's bone lengths) and the Bandai → canonical corrections.
//! * [`BoneMap`] — `(source joint → target joint)` pairs, validation, JSON.
//! * [`Preset`] — bone maps for Bandai, LAFAN1, CMU, Mixamo, Rigify and SMPL
//!   skeletons, and their detection from joint names.
//! * [`retarget`], [`RetargetPlan`] — global rotation transfer with a constant
//!   correction per joint (see the `transfer` module doc), onto any target.
//! * [`to_canonical`] — detect the preset and retarget onto the canonical skeleton;
//!   [`from_canonical`] — back onto a skeleton a preset knows.
//!
//! Lengths are metres; a motion keeps its frame rate and frame count.

pub mod canonical;

mod bone_map;
mod presets;
mod rig_map;
mod transfer;

pub use bone_map::BoneMap;
pub use presets::{Preset, PresetScore};
pub use rig_map::RigMap;
pub use transfer::{retarget, RetargetPlan};

use crate::error::{MotionError, Result};
use crate::motion::Motion;
use crate::skeleton::Skeleton;
use std::sync::Arc;

/// Detects the source's preset ([`Preset::detect`]) and retargets it onto
/// [`canonical::skeleton`]. Errors with [`MotionError::BoneMap`] when no preset
/// fits, listing how every preset scored and what it lacked.
pub fn to_canonical(source: &Motion) -> Result<Motion> {
    match Preset::detect(&source.skeleton) {
        Some(p) => to_canonical_with(source, p),
        None => {
            let tried: Vec<String> = Preset::scores(&source.skeleton)
                .iter()
                .map(|s| s.to_string())
                .collect();
            Err(MotionError::BoneMap(format!(
                "no preset fits the skeleton (root '{}', {} joints); tried {}",
                source.skeleton.joints[0].name,
                source.skeleton.len(),
                tried.join("; ")
            )))
        }
    }
}

/// The way back from [`to_canonical`]: retargets `motion` (on the canonical
/// skeleton) onto `target`, by the detected preset's map read backwards.
/// Errors with [`MotionError::BoneMap`] when no preset fits `target`.
pub fn from_canonical(motion: &Motion, target: Arc<Skeleton>) -> Result<Motion> {
    let Some(preset) = Preset::detect(&target) else {
        return Err(MotionError::BoneMap(format!(
            "no preset fits the target skeleton (root '{}', {} joints)",
            target.joints[0].name,
            target.len()
        )));
    };
    let back = preset.bone_map_for(&target).inverse();
    retarget(motion, &back, target)
}

/// Retargets `source` onto [`canonical::skeleton`] with `preset`'s map, spelled
/// as the source skeleton spells its joints ([`Preset::bone_map_for`]).
pub fn to_canonical_with(source: &Motion, preset: Preset) -> Result<Motion> {
    let map = preset.bone_map_for(&source.skeleton);
    retarget(source, &map, canonical::skeleton())
}
