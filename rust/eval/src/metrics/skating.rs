//! Foot skating, on any rig (BENCHMARKS.md): contact is judged from each
//! clip's own lowest toe height, not from a fixed height above Y = 0.

use glam::Vec3;
use phasemp_motion::Skeleton;

use super::{check_mask, check_pair, counted, joint_index, Mean, MM};
use crate::error::{EvalError, Result};

/// The toe joints whose sliding is measured.
pub const FOOT_SKATING_JOINTS: [&str; 2] = ["Toes_L", "Toes_R"];

/// A toe is in contact when it is within this height (metres) of the lowest
/// height it reaches in its clip…
pub const CONTACT_ABOVE_LOWEST: f32 = 0.02;
/// …and its horizontal speed is below this (metres per frame).
pub const CONTACT_SPEED: f32 = 0.01;

fn toe_indices(skeleton: &Skeleton) -> Result<Vec<usize>> {
    FOOT_SKATING_JOINTS
        .iter()
        .map(|name| joint_index(skeleton, name))
        .collect()
}

/// Horizontal (XZ) distance between two points, metres.
fn horizontal(a: Vec3, b: Vec3) -> f32 {
    (a.x - b.x).hypot(a.z - b.z)
}

/// The lowest height each toe of [`FOOT_SKATING_JOINTS`] reaches in
/// `positions` (`[frames * joints]`, metres): the floor its contacts are
/// judged from. Pass a whole clip's positions for a window cut from it.
pub fn lowest_toe_heights(positions: &[Vec3], skeleton: &Skeleton) -> Result<Vec<f32>> {
    let joints = skeleton.len();
    if positions.is_empty() || positions.len() % joints != 0 {
        return Err(EvalError::Invalid(format!(
            "lowest_toe_heights: {} positions is not a whole number of {joints}-joint frames",
            positions.len()
        )));
    }
    let toes = toe_indices(skeleton)?;
    Ok(toes
        .iter()
        .map(|&j| {
            positions
                .iter()
                .skip(j)
                .step_by(joints)
                .map(|p| p.y)
                .fold(f32::INFINITY, f32::min)
        })
        .collect())
}

/// Contact labels `[frames * toes]` (frame-major) of the toes of `gt`: within
/// [`CONTACT_ABOVE_LOWEST`] of `lowest` and slower than [`CONTACT_SPEED`]
/// horizontally (frame 0: its step to frame 1).
fn contacts(gt: &[Vec3], joints: usize, toes: &[usize], lowest: &[f32]) -> Vec<bool> {
    let n = gt.len() / joints;
    let mut out = Vec::with_capacity(n * toes.len());
    for t in 0..n {
        for (k, &j) in toes.iter().enumerate() {
            let speed = if n < 2 {
                0.0
            } else {
                let (a, b) = if t == 0 { (1, 0) } else { (t, t - 1) };
                horizontal(gt[a * joints + j], gt[b * joints + j])
            };
            out.push(
                gt[t * joints + j].y < lowest[k] + CONTACT_ABOVE_LOWEST && speed < CONTACT_SPEED,
            );
        }
    }
    out
}

/// Foot skating, mm/frame, with contacts judged from the window itself (its
/// own lowest toe heights); [`foot_skating_above`] with a clip's.
pub fn foot_skating(
    pred: &[Vec3],
    gt: &[Vec3],
    skeleton: &Skeleton,
    frames: Option<&[bool]>,
) -> Result<Mean> {
    let joints = skeleton.len();
    check_pair(pred, gt, joints, "foot_skating")?;
    let lowest = lowest_toe_heights(gt, skeleton)?;
    foot_skating_above(pred, gt, skeleton, frames, &lowest)
}

/// Foot skating, mm/frame (BENCHMARKS.md): mean horizontal (XZ) speed of the
/// predicted toe joints ([`FOOT_SKATING_JOINTS`]) over the frames where the
/// *ground truth* toe is in contact: within [`CONTACT_ABOVE_LOWEST`] (2 cm) of
/// `lowest` (the lowest height that toe reaches in the clip, from
/// [`lowest_toe_heights`]; each rig and clip has its own floor and toe height)
/// and horizontally slower than [`CONTACT_SPEED`] (1 cm/frame).
///
/// The speed at frame `t` is `|xz(p[t] − p[t−1])|` (frame 0: to frame 1, as
/// the contact labels do), so a first predicted frame measures its step from
/// the observed frame before it. `foot_skating_above(gt, gt, …)` is the
/// capture's own figure.
///
/// `pred`, `gt`: `[frames * joints]`, metres; `frames`: frame mask `[frames]` of
/// the frames counted (`None`: all). Item: one (frame, toe) pair in contact; a
/// window without contact returns an empty [`Mean`].
pub fn foot_skating_above(
    pred: &[Vec3],
    gt: &[Vec3],
    skeleton: &Skeleton,
    frames: Option<&[bool]>,
    lowest: &[f32],
) -> Result<Mean> {
    let joints = skeleton.len();
    let n = check_pair(pred, gt, joints, "foot_skating")?;
    check_mask(frames, n, "foot_skating")?;
    let toes = toe_indices(skeleton)?;
    if lowest.len() != toes.len() || lowest.iter().any(|h| !h.is_finite()) {
        return Err(EvalError::Invalid(format!(
            "foot_skating: expected {} finite lowest toe heights, got {lowest:?}",
            toes.len()
        )));
    }
    let contact = contacts(gt, joints, &toes, lowest);
    let mut m = Mean::EMPTY;
    if n < 2 {
        return Ok(m);
    }
    for t in 0..n {
        if !counted(frames, t) {
            continue;
        }
        for (k, &j) in toes.iter().enumerate() {
            if contact[t * toes.len() + k] {
                let (a, b) = if t == 0 { (1, 0) } else { (t, t - 1) };
                let d = pred[a * joints + j].as_dvec3() - pred[b * joints + j].as_dvec3();
                m.push(d.x.hypot(d.z) * MM);
            }
        }
    }
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use phasemp_motion::Joint;

    fn skeleton() -> Skeleton {
        let j = |name: &str, parent| Joint {
            name: name.into(),
            parent,
            offset: Vec3::ZERO,
            channels: vec![],
            end_site: None,
        };
        Skeleton::new(vec![
            j("Hips", None),
            j("Toes_L", Some(0)),
            j("Toes_R", Some(0)),
        ])
        .unwrap()
    }

    /// Frames of (hips, left toe, right toe) positions.
    fn frames(toes: &[(Vec3, Vec3)]) -> Vec<Vec3> {
        toes.iter().flat_map(|&(l, r)| [Vec3::Y, l, r]).collect()
    }

    #[test]
    fn contact_follows_each_clips_own_floor() {
        let s = skeleton();
        // A planted toe 4.2 cm up (Bandai's), the other on a floor at y = −0.3
        // (another rig's origin): both count; the fixed 4 cm height counted neither.
        let gt = frames(&[
            (Vec3::new(0.0, 0.042, 0.0), Vec3::new(0.0, -0.3, 0.0)),
            (Vec3::new(0.002, 0.042, 0.0), Vec3::new(0.0, -0.29, 0.0)),
            (Vec3::new(0.004, 0.10, 0.0), Vec3::new(0.0, -0.30, 0.003)),
        ]);
        assert_eq!(lowest_toe_heights(&gt, &s).unwrap(), vec![0.042, -0.3]);
        let m = foot_skating(&gt, &gt, &s, None).unwrap();
        // Left: frames 0, 1 (2 mm/frame; frame 2 is 5.8 cm up); right: all three.
        assert_eq!(m.count, 5);
        // A vertical step is not horizontal speed: the right toe's frame 1 counts 0.
        let v = m.value().unwrap();
        assert!(
            (v - (2.0 + 2.0 + 0.0 + 0.0 + 3.0) / 5.0).abs() < 1e-3,
            "{v}"
        );
        // The clip's floor decides, not the window's: from a floor 5 cm lower
        // the left toe is never in contact.
        let m = foot_skating_above(&gt, &gt, &s, None, &[-0.01, -0.3]).unwrap();
        assert_eq!(m.count, 3);
        assert!(foot_skating_above(&gt, &gt, &s, None, &[0.0]).is_err());
    }
}
