//! Goal features: what a prior conditioned on the next key reads in place of
//! the PAE's phase (an experiment, `TrainingConfig::goal_every`; not the
//! seed's method and not shipped).
//!
//! For frame `t` and the next key `k ≥ t` among `keys`, the
//! [`PHASE_FEATURES`] = 24 values are:
//!
//! | values | what | unit |
//! |---|---|---|
//! | 0..21 | the key's positions of [`GOAL_JOINTS`], relative to its ground point, in its own heading frame (the state's `POSITIONS` slice) | m |
//! | 21 | `τ = (k − t) / every`, time to the key in key intervals | — |
//! | 22..24 | the key's ground point relative to frame `t − 1`'s (frame 0's for `t = 0`), in that frame's heading frame, `(x, z)` | m |
//!
//! Frame `t − 1` is the one the prior reads, so nothing of `x_t` leaks in.
//! After the last key the values are 0 with `τ = 2`.

use glam::{Quat, Vec3};
use phasemp_motion::retarget::canonical;
use phasemp_motion::rotation::heading_angle;
use phasemp_motion::Motion;

use crate::config::PHASE_FEATURES;
use crate::error::{PriorError, Result};
use crate::state::{check_skeleton, JOINTS};

/// The joints whose key positions the goal features carry.
pub const GOAL_JOINTS: [&str; 7] = [
    "Head",
    "Hand_L",
    "Hand_R",
    "LowerLeg_L",
    "Foot_L",
    "LowerLeg_R",
    "Foot_R",
];

/// `τ` after the last key.
pub const NO_KEY_TAU: f32 = 2.0;

/// Goal features `[frames * PHASE_FEATURES]` of `motion` (canonical
/// skeleton) for `keys` (sorted frame indices) spaced about `every` frames.
/// Only the key frames' poses and every frame's ground point and heading are
/// read, so a key curve through the same keys gives the same key part.
pub fn goal_features(motion: &Motion, keys: &[usize], every: usize) -> Result<Vec<f32>> {
    check_skeleton(&motion.skeleton)?;
    if every == 0 || keys.windows(2).any(|w| w[0] >= w[1]) {
        return Err(PriorError::Invalid(
            "goal features need sorted keys and an interval ≥ 1".into(),
        ));
    }
    let frames = motion.frames();
    let positions = motion.global_positions();
    let globals = motion.global_rotations();
    let heading = |t: usize| heading_angle(globals[t * JOINTS]);
    let ground = |t: usize| {
        let p = positions[t * JOINTS];
        Vec3::new(p.x, 0.0, p.z)
    };
    let joints: Vec<usize> = GOAL_JOINTS
        .iter()
        .map(|n| canonical::index_of(n).expect("a canonical joint"))
        .collect();
    let mut out = vec![0.0f32; frames * PHASE_FEATURES];
    for t in 0..frames {
        let g = &mut out[t * PHASE_FEATURES..(t + 1) * PHASE_FEATURES];
        let Some(&k) = keys.iter().find(|&&k| k >= t) else {
            g[21] = NO_KEY_TAU;
            continue;
        };
        if k >= frames {
            return Err(PriorError::Invalid(format!(
                "key {k} lies past the motion's {frames} frames"
            )));
        }
        let key_frame = Quat::from_rotation_y(heading(k)).inverse();
        for (i, &j) in joints.iter().enumerate() {
            let p = key_frame * (positions[k * JOINTS + j] - ground(k));
            g[3 * i..3 * i + 3].copy_from_slice(&p.to_array());
        }
        g[21] = (k - t) as f32 / every as f32;
        let r = t.saturating_sub(1);
        let d = Quat::from_rotation_y(heading(r)).inverse() * (ground(k) - ground(r));
        g[22] = d.x;
        g[23] = d.z;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use phasemp_motion::keyed;

    fn walking(frames: usize) -> Motion {
        let mut m = Motion::rest(canonical::skeleton(), 30.0, frames);
        let n = m.joints();
        for f in 0..frames {
            m.translations[f * n] = Vec3::new(0.0, 0.9, f as f32 * 0.04);
            m.rotations[f * n + 14] = Quat::from_rotation_x((f as f32 * 0.3).sin() * 0.5);
        }
        m
    }

    #[test]
    fn goal_features_count_down_to_the_key_and_read_only_the_keys_poses() {
        let m = walking(31);
        let keys = [0, 30];
        let g = goal_features(&m, &keys, 30).unwrap();
        let p = PHASE_FEATURES;
        assert_eq!(g.len(), 31 * p);
        // τ counts down; at a key it is 0.
        assert_eq!(g[21], 0.0);
        assert!((g[p + 21] - 29.0 / 30.0).abs() < 1e-6);
        assert_eq!(g[30 * p + 21], 0.0);
        // The key lies ahead along +Z: 1.2 m from frame 0, 0.04 m from frame 29.
        assert!((g[p + 23] - 1.2).abs() < 1e-4, "{}", g[p + 23]);
        assert!((g[30 * p + 23] - 0.04).abs() < 1e-4);
        // The key curve through the same keys has the same key part.
        let c = keyed::interpolate(&m, &keys);
        let gc = goal_features(&c, &keys, 30).unwrap();
        for t in 1..31 {
            assert_eq!(&g[t * p..t * p + 21], &gc[t * p..t * p + 21]);
        }
        // After the last key: zeros and τ = 2.
        let g = goal_features(&m, &[0, 20], 20).unwrap();
        assert_eq!(g[25 * p + 21], NO_KEY_TAU);
        assert!(g[25 * p..25 * p + 21].iter().all(|v| *v == 0.0));
        assert!(goal_features(&m, &[20, 10], 10).is_err());
        assert!(goal_features(&m, &[0, 40], 10).is_err());
    }
}
