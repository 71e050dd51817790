//! Foot skating.

use glam::Vec3;
use phasemp_motion::contacts;
use phasemp_motion::Skeleton;

use super::{check_mask, check_pair, counted, joint_index, Mean, MM};
use crate::error::Result;

/// The toe joints whose sliding is measured.
pub const FOOT_SKATING_JOINTS: [&str; 2] = ["Toes_L", "Toes_R"];

/// Foot skating, mm/frame: mean horizontal (XZ) speed of the predicted toe joints
/// ([`FOOT_SKATING_JOINTS`]) over the frames where the *ground truth* toe is in
/// contact ([`phasemp_motion::contacts`]: height < 4 cm and speed < 1 cm/frame).
///
/// Contacts are labelled on the whole ground-truth window; the speed at frame `t`
/// is `|xz(p[t] − p[t−1])|` (frame 0: to frame 1, as the contact labels do), so a
/// first predicted frame measures its step from the observed frame before it.
///
/// `pred`, `gt`: `[frames * joints]`, metres; `frames`: frame mask `[frames]` of
/// the frames counted (`None`: all). Item: one (frame, toe) pair in contact; a
/// window without contact returns an empty [`Mean`].
pub fn foot_skating(
    pred: &[Vec3],
    gt: &[Vec3],
    skeleton: &Skeleton,
    frames: Option<&[bool]>,
) -> Result<Mean> {
    let joints = skeleton.len();
    let n = check_pair(pred, gt, joints, "foot_skating")?;
    check_mask(frames, n, "foot_skating")?;
    let toes = FOOT_SKATING_JOINTS
        .iter()
        .map(|name| joint_index(skeleton, name))
        .collect::<Result<Vec<_>>>()?;
    let contact = contacts::foot_contacts(gt, joints, &toes);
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
