//! Position errors: MPJPE, root-relative MPJPE, root trajectory error.

use glam::Vec3;
use phasemp_motion::Skeleton;

use super::{check_mask, check_pair, counted, dist_mm, joint_index, Mean};
use crate::error::Result;

/// MPJPE, mm: mean Euclidean distance of global joint positions.
///
/// `pred`, `gt`: `[frames * joints]`, metres. `mask`: joint mask
/// `[frames * joints]` of the (frame, joint) pairs counted (`None`: all).
/// Item: one (frame, joint) pair.
pub fn mpjpe(pred: &[Vec3], gt: &[Vec3], joints: usize, mask: Option<&[bool]>) -> Result<Mean> {
    check_pair(pred, gt, joints, "mpjpe")?;
    check_mask(mask, gt.len(), "mpjpe")?;
    let mut m = Mean::EMPTY;
    for i in 0..gt.len() {
        if counted(mask, i) {
            m.push(dist_mm(pred[i], gt[i]));
        }
    }
    Ok(m)
}

/// Root-relative MPJPE, mm: MPJPE after subtracting each frame's `Hips` position
/// from every joint of that frame (in prediction and ground truth separately).
/// `Hips` itself then has zero error and is counted when the mask counts it.
///
/// Shapes as [`mpjpe`]; `skeleton` gives the joint count and `Hips`.
pub fn mpjpe_root_relative(
    pred: &[Vec3],
    gt: &[Vec3],
    skeleton: &Skeleton,
    mask: Option<&[bool]>,
) -> Result<Mean> {
    let joints = skeleton.len();
    check_pair(pred, gt, joints, "mpjpe_root_relative")?;
    check_mask(mask, gt.len(), "mpjpe_root_relative")?;
    let hips = joint_index(skeleton, "Hips")?;
    let mut m = Mean::EMPTY;
    for i in 0..gt.len() {
        if counted(mask, i) {
            let r = i - i % joints + hips;
            m.push(dist_mm(pred[i] - pred[r], gt[i] - gt[r]));
        }
    }
    Ok(m)
}

/// Root trajectory error, mm: mean distance of the `Hips` global positions.
///
/// `pred`, `gt`: `[frames * joints]`, metres; `frames`: frame mask `[frames]`
/// (`None`: all). Item: one frame.
pub fn root_error(
    pred: &[Vec3],
    gt: &[Vec3],
    skeleton: &Skeleton,
    frames: Option<&[bool]>,
) -> Result<Mean> {
    let joints = skeleton.len();
    let n = check_pair(pred, gt, joints, "root_error")?;
    check_mask(frames, n, "root_error")?;
    let hips = joint_index(skeleton, "Hips")?;
    let mut m = Mean::EMPTY;
    for f in 0..n {
        if counted(frames, f) {
            let i = f * joints + hips;
            m.push(dist_mm(pred[i], gt[i]));
        }
    }
    Ok(m)
}
