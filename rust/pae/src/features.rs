//! The PAE's input: joint velocities in the root's heading frame.
//!
//! Per frame `t` and joint `j` of [`INPUT_JOINTS`] (the 21 evaluation joints,
//! Bandai's skeleton without `joint_Root`):
//! `v_tj = R_y(−θ_t) · (p_tj − p_(t−1)j) · fps` in m/s, where `p` are global
//! positions from forward kinematics and `θ_t` is the heading of frame `t`
//! ([`phasemp_motion::heading`]); frame 0 repeats frame 1's velocity so that
//! there is one feature row per frame. Rotating or moving the whole motion on
//! the ground leaves the features unchanged.
//!
//! # Shapes
//! Features are `[frames * 63]`, row-major: frame, then joint, then x/y/z.

use glam::{Quat, Vec3};
use phasemp_motion::heading::try_heading_from_positions;
use phasemp_motion::Motion;

use crate::error::{PaeError, Result};

/// The joints the PAE reads, in feature order: the canonical skeleton's joints
/// ([`phasemp_motion::retarget::canonical::JOINT_NAMES`], Bandai's order).
pub const INPUT_JOINTS: [&str; 21] = phasemp_motion::retarget::canonical::JOINT_NAMES;

/// Features per frame (3 per input joint).
pub const INPUT_FEATURES: usize = 3 * INPUT_JOINTS.len();

/// Joint velocities of a motion in the heading frame, `[frames * 63]`, m/s.
///
/// Errors: a joint of [`INPUT_JOINTS`] is missing ([`PaeError::MissingJoint`]),
/// a velocity is not finite ([`PaeError::NonFinite`]). A motion of one frame
/// gives zero velocities. A frame whose heading is undefined (vertical hip and
/// shoulder lines) keeps the previous frame's heading.
pub fn joint_velocities(motion: &Motion) -> Result<Vec<f32>> {
    let skeleton = &motion.skeleton;
    let idx: Vec<usize> = INPUT_JOINTS
        .iter()
        .map(|n| {
            skeleton
                .index_of(n)
                .ok_or_else(|| PaeError::MissingJoint(n.to_string()))
        })
        .collect::<Result<_>>()?;
    let frames = motion.frames();
    let joints = motion.joints();
    let positions = motion.global_positions(); // [frames * joints]
    let mut out = vec![0.0f32; frames * INPUT_FEATURES];
    let mut heading = 0.0f32;
    for t in 0..frames {
        let pose = &positions[t * joints..(t + 1) * joints];
        if let Some(h) = try_heading_from_positions(pose, skeleton) {
            heading = h;
        }
        if t == 0 {
            continue;
        }
        let prev = &positions[(t - 1) * joints..t * joints];
        let r = Quat::from_rotation_y(-heading);
        let row = &mut out[t * INPUT_FEATURES..(t + 1) * INPUT_FEATURES];
        for (k, &j) in idx.iter().enumerate() {
            let v: Vec3 = r * (pose[j] - prev[j]) * motion.fps;
            row[3 * k..3 * k + 3].copy_from_slice(&v.to_array());
        }
    }
    if frames > 1 {
        let (first, rest) = out.split_at_mut(INPUT_FEATURES);
        first.copy_from_slice(&rest[..INPUT_FEATURES]);
    }
    check_finite(&out, INPUT_FEATURES, "joint velocity")?;
    Ok(out)
}

/// Errors with the first non-finite value of `[frames * features]`.
pub fn check_finite(x: &[f32], features: usize, what: &str) -> Result<()> {
    match x.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(PaeError::NonFinite {
            frame: i / features,
            feature: i % features,
            what: what.to_string(),
        }),
    }
}

/// Pads `[frames * features]` with `pad` rows at both ends by reflection about
/// the first and last rows (the edge row itself is not repeated:
/// `x[−k] = x[k]`, `x[T−1+k] = x[T−1−k]`), giving `[(frames + 2·pad) * features]`.
///
/// Velocities are reflected, not positions: the body keeps moving the way it
/// moved at the edge (a forward walk stays a forward walk, so the offsets and
/// amplitudes at the ends stay those of the motion), where mirroring the poses
/// in time would flip every velocity's sign. Needs `frames > pad`.
pub fn reflect_pad(x: &[f32], features: usize, pad: usize) -> Vec<f32> {
    let frames = x.len() / features;
    assert!(
        frames > pad,
        "reflect_pad: {frames} frames cannot be reflected by {pad}"
    );
    let mut out = Vec::with_capacity((frames + 2 * pad) * features);
    let row = |t: usize| &x[t * features..(t + 1) * features];
    for k in (1..=pad).rev() {
        out.extend_from_slice(row(k));
    }
    out.extend_from_slice(x);
    for k in 1..=pad {
        out.extend_from_slice(row(frames - 1 - k));
    }
    out
}

/// `[frames * features]` (row-major) to `[features * frames]` (channel-major),
/// the layout of a `[channels, frames]` tensor.
pub fn to_channel_major(x: &[f32], features: usize) -> Vec<f32> {
    let frames = x.len() / features;
    let mut out = vec![0.0; x.len()];
    for t in 0..frames {
        for c in 0..features {
            out[c * frames + t] = x[t * features + c];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reflection_mirrors_rows_about_the_edges() {
        let x: Vec<f32> = (0..5).map(|v| v as f32).collect(); // 5 frames, 1 feature
        assert_eq!(
            reflect_pad(&x, 1, 2),
            vec![2., 1., 0., 1., 2., 3., 4., 3., 2.]
        );
        let y = vec![0., 10., 1., 11., 2., 12.]; // 3 frames, 2 features
        assert_eq!(
            reflect_pad(&y, 2, 1),
            vec![1., 11., 0., 10., 1., 11., 2., 12., 1., 11.]
        );
    }

    #[test]
    fn channel_major_transposes() {
        let y = vec![0., 10., 1., 11., 2., 12.];
        assert_eq!(to_channel_major(&y, 2), vec![0., 1., 2., 10., 11., 12.]);
    }
}

#[cfg(test)]
mod motion_tests {
    use super::*;
    use crate::synthetic::walking_motion;

    #[test]
    fn velocities_ignore_where_the_motion_is_and_which_way_it_faces() {
        let m = walking_motion(40, 30.0, 1.0, 0.4);
        let a = joint_velocities(&m).unwrap();
        let mut turned = m.clone();
        let q = Quat::from_rotation_y(1.3);
        for t in 0..m.frames() {
            let i = t * m.joints();
            turned.rotations[i] = q * m.rotations[i];
            turned.translations[i] = q * m.translations[i] + Vec3::new(3.0, 0.0, -2.0);
        }
        let b = joint_velocities(&turned).unwrap();
        assert_eq!(a.len(), 40 * INPUT_FEATURES);
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-3, "{x} vs {y}");
        }
        // Walking forward at 1.2 m/s: the hips move along +Z of the heading frame.
        let hips_z = a[10 * INPUT_FEATURES + 2];
        assert!((hips_z - 1.2).abs() < 0.1, "{hips_z}");
        // Frame 0 repeats frame 1.
        assert_eq!(a[..INPUT_FEATURES], a[INPUT_FEATURES..2 * INPUT_FEATURES]);
    }
}
