//! Mirror averaging: a window is completed as it is and as its left–right
//! mirror image (the network was trained on both), the second answer is
//! mirrored back, and the two are averaged. The network's errors on the two
//! differ, so their mean is nearer the truth than either (test-time
//! augmentation); it costs a second window in the same batch.

use glam::Vec3;
use phasemp_motion::blend::blend_global;
use phasemp_motion::mirror::{mirror_pairs, mirrored};
use phasemp_motion::Motion;

use crate::error::Result;
use crate::infer::Completer;
use crate::observed::{Observed, JOINTS};

/// `obs` mirrored left–right: its motion by [`mirrored`], every per-joint
/// mask and observed position moved to the joint's partner, positions
/// reflected through `x = 0`.
pub fn mirrored_observed(obs: &Observed) -> Result<Observed> {
    let motion = mirrored(&obs.motion)?;
    let pairs = mirror_pairs(&obs.motion.skeleton);
    let frames = obs.frames();
    let mut out = Observed {
        motion,
        rotation_seen: obs.rotation_seen.clone(),
        root_seen: obs.root_seen.clone(),
        noisy: obs.noisy.clone(),
        positions: obs.positions.clone(),
        position_seen: obs.position_seen.clone(),
    };
    for f in 0..frames {
        let base = f * JOINTS;
        for j in 0..JOINTS {
            let p = base + pairs[j];
            out.rotation_seen[base + j] = obs.rotation_seen[p];
            out.position_seen[base + j] = obs.position_seen[p];
            let q = obs.positions[p];
            out.positions[base + j] = Vec3::new(-q.x, q.y, q.z);
        }
    }
    Ok(out)
}

/// The mean of two motions of the same skeleton and length: halfway by
/// [`blend_global`] (each joint's *global* rotation SLERPed, back to local
/// rotations on `a`'s side of the sphere). Global, not local: where positions
/// leave a bone's twist open (trackers), the two answers may twist a bone and
/// untwist its child in opposite ways, and a local mean would bend the chain
/// (six trackers on the sample clips: 159.7 mm summed against 667.1 by local
/// SLERP). The twists such a mean leaves are not a prior's, though: see
/// `phasemp_fit::learned::NetworkConfig::mirror_average` for where it is used.
pub fn average(a: &Motion, b: &Motion) -> Result<Motion> {
    Ok(blend_global(a, b, 0.5)?)
}

impl Completer {
    /// [`Completer::complete`] averaged with the completion of `obs`'s mirror
    /// image mirrored back. Frames observed as whole exact poses come back
    /// bit for bit, as there. A skeleton that is not its own mirror image
    /// (no canonical one is) is completed once.
    pub fn complete_mirror_averaged(&self, obs: &Observed) -> Result<Motion> {
        let Ok(mirror) = mirrored_observed(obs) else {
            return self.complete(obs);
        };
        let (direct, other) = if obs.frames() >= crate::infer::MIN_PHASE_FRAMES
            && obs.frames() <= self.max_frames()
        {
            // One batch of two windows.
            let mut both = self.complete_windows(&[obs.clone(), mirror])?;
            let other = both.pop().expect("two windows");
            (both.pop().expect("two windows"), other)
        } else {
            (self.complete(obs)?, self.complete(&mirror)?)
        };
        let mut out = average(&direct, &mirrored(&other)?)?;
        obs.restore_exact(&mut out);
        Ok(out)
    }
}
