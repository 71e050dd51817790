//! Synthetic motions on a Bandai-like skeleton, for tests, examples and
//! benchmarks that must run without the data set.

use std::sync::Arc;

use glam::{Quat, Vec3};
use phasemp_motion::{Joint, Motion, Skeleton};

use crate::features::INPUT_JOINTS;

/// The 21 joints of [`INPUT_JOINTS`] in Bandai's hierarchy, in a T-pose facing
/// +Z with the left side at +X (metres).
pub fn bandai_like_skeleton() -> Arc<Skeleton> {
    let spec: [(&str, Option<&str>, [f32; 3]); 21] = [
        ("Hips", None, [0.0, 0.95, 0.0]),
        ("Spine", Some("Hips"), [0.0, 0.1, 0.0]),
        ("Chest", Some("Spine"), [0.0, 0.2, 0.0]),
        ("Neck", Some("Chest"), [0.0, 0.2, 0.0]),
        ("Head", Some("Neck"), [0.0, 0.1, 0.0]),
        ("Shoulder_L", Some("Chest"), [0.05, 0.15, 0.0]),
        ("UpperArm_L", Some("Shoulder_L"), [0.12, 0.0, 0.0]),
        ("LowerArm_L", Some("UpperArm_L"), [0.28, 0.0, 0.0]),
        ("Hand_L", Some("LowerArm_L"), [0.25, 0.0, 0.0]),
        ("Shoulder_R", Some("Chest"), [-0.05, 0.15, 0.0]),
        ("UpperArm_R", Some("Shoulder_R"), [-0.12, 0.0, 0.0]),
        ("LowerArm_R", Some("UpperArm_R"), [-0.28, 0.0, 0.0]),
        ("Hand_R", Some("LowerArm_R"), [-0.25, 0.0, 0.0]),
        ("UpperLeg_L", Some("Hips"), [0.1, -0.05, 0.0]),
        ("LowerLeg_L", Some("UpperLeg_L"), [0.0, -0.45, 0.0]),
        ("Foot_L", Some("LowerLeg_L"), [0.0, -0.42, 0.0]),
        ("Toes_L", Some("Foot_L"), [0.0, -0.05, 0.12]),
        ("UpperLeg_R", Some("Hips"), [-0.1, -0.05, 0.0]),
        ("LowerLeg_R", Some("UpperLeg_R"), [0.0, -0.45, 0.0]),
        ("Foot_R", Some("LowerLeg_R"), [0.0, -0.42, 0.0]),
        ("Toes_R", Some("Foot_R"), [0.0, -0.05, 0.12]),
    ];
    debug_assert!(spec.iter().zip(INPUT_JOINTS).all(|(s, n)| s.0 == n));
    let joints = spec
        .iter()
        .map(|(name, parent, o)| Joint {
            name: name.to_string(),
            parent: parent.map(|p| spec.iter().position(|s| s.0 == p).unwrap()),
            offset: Vec3::from_array(*o),
            channels: vec![],
            end_site: None,
        })
        .collect();
    Arc::new(Skeleton::new(joints).expect("valid synthetic skeleton"))
}

/// A walk: `frames` frames at `fps`, gait cycles at `cycle_hz`, forward speed
/// 1.2 m/s, turning at `turn_rate` rad/s. Legs and arms swing about X, the
/// knees bend, the hips bob twice per cycle.
pub fn walking_motion(frames: usize, fps: f32, cycle_hz: f32, turn_rate: f32) -> Motion {
    let skeleton = bandai_like_skeleton();
    let n = skeleton.len();
    let idx = |name: &str| skeleton.index_of(name).unwrap();
    let (ul, ur, ll, lr) = (
        idx("UpperLeg_L"),
        idx("UpperLeg_R"),
        idx("LowerLeg_L"),
        idx("LowerLeg_R"),
    );
    let (al, ar, fl, fr) = (
        idx("UpperArm_L"),
        idx("UpperArm_R"),
        idx("LowerArm_L"),
        idx("LowerArm_R"),
    );
    let rest = skeleton.rest_translations();
    let mut translations = Vec::with_capacity(frames * n);
    let mut rotations = Vec::with_capacity(frames * n);
    let mut pos = Vec3::new(0.0, 0.95, 0.0);
    for t in 0..frames {
        let time = t as f32 / fps;
        let ph = std::f32::consts::TAU * cycle_hz * time;
        let yaw = turn_rate * time;
        if t > 0 {
            pos += Quat::from_rotation_y(yaw) * Vec3::new(0.0, 0.0, 1.2 / fps);
        }
        let mut tr = rest.clone();
        tr[0] = Vec3::new(pos.x, 0.95 + 0.02 * (2.0 * ph).sin(), pos.z);
        let mut ro = vec![Quat::IDENTITY; n];
        ro[0] = Quat::from_rotation_y(yaw);
        ro[ul] = Quat::from_rotation_x(-0.45 * ph.sin());
        ro[ur] = Quat::from_rotation_x(0.45 * ph.sin());
        ro[ll] = Quat::from_rotation_x(0.35 * (1.0 - (ph + 0.6).cos()));
        ro[lr] = Quat::from_rotation_x(0.35 * (1.0 + (ph + 0.6).cos()));
        ro[al] = Quat::from_rotation_z(-1.2) * Quat::from_rotation_y(0.35 * ph.sin());
        ro[ar] = Quat::from_rotation_z(1.2) * Quat::from_rotation_y(0.35 * ph.sin());
        ro[fl] = Quat::from_rotation_y(-0.3);
        ro[fr] = Quat::from_rotation_y(0.3);
        translations.extend(tr);
        rotations.extend(ro);
    }
    Motion::new(skeleton, fps, translations, rotations).expect("valid synthetic motion")
}

/// Deterministic pseudo-random velocities `[frames * features]`: a few sines
/// per feature plus a little hash noise (no generator needed).
pub fn sine_velocities(frames: usize, features: usize, seed: u32) -> Vec<f32> {
    let mut out = Vec::with_capacity(frames * features);
    for t in 0..frames {
        for c in 0..features {
            let k = (c as u32)
                .wrapping_mul(2654435761)
                .wrapping_add(seed.wrapping_mul(40503));
            let f = 0.6 + (k % 97) as f32 / 50.0; // 0.6 … 2.5 Hz
            let p = (k % 101) as f32 / 101.0;
            let time = t as f32 / 30.0;
            let h = ((t as u32).wrapping_mul(747796405) ^ k).wrapping_mul(2891336453) >> 9;
            let noise = (h as f32 / (1u32 << 23) as f32) - 0.5;
            out.push(
                (std::f32::consts::TAU * (f * time + p)).sin() + 0.1 * noise + 0.2 * (c % 3) as f32,
            );
        }
    }
    out
}
