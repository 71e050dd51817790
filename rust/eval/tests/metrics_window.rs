//! Window normalisation: Hips XZ to the origin, heading to +Z.

use std::f32::consts::FRAC_PI_2;
use std::sync::Arc;

use glam::{Quat, Vec3};
use phasemp_eval::window::{heading, normalise, try_heading, try_normalise, Normalisation};
use phasemp_motion::{Joint, Motion, Skeleton};

/// The 21-joint evaluation skeleton (Bandai's names), facing +Z, left at +X.
fn eval_skeleton() -> Skeleton {
    let spec: [(&str, Option<&str>, [f32; 3]); 21] = [
        ("Hips", None, [0.0, 0.95, 0.0]),
        ("Spine", Some("Hips"), [0.0, 0.1, 0.0]),
        ("Chest", Some("Spine"), [0.0, 0.15, 0.0]),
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
        ("UpperLeg_L", Some("Hips"), [0.09, -0.05, 0.0]),
        ("LowerLeg_L", Some("UpperLeg_L"), [0.0, -0.42, 0.0]),
        ("Foot_L", Some("LowerLeg_L"), [0.0, -0.42, 0.0]),
        ("Toes_L", Some("Foot_L"), [0.0, -0.04, 0.12]),
        ("UpperLeg_R", Some("Hips"), [-0.09, -0.05, 0.0]),
        ("LowerLeg_R", Some("UpperLeg_R"), [0.0, -0.42, 0.0]),
        ("Foot_R", Some("LowerLeg_R"), [0.0, -0.42, 0.0]),
        ("Toes_R", Some("Foot_R"), [0.0, -0.04, 0.12]),
    ];
    let mut joints: Vec<Joint> = Vec::new();
    for (name, parent, o) in spec {
        let parent = parent.map(|p| joints.iter().position(|j| j.name == p).unwrap());
        joints.push(Joint {
            name: name.into(),
            parent,
            offset: Vec3::from(o),
            channels: vec![],
            end_site: None,
        });
    }
    Skeleton::new(joints).unwrap()
}

fn wrap(a: f32) -> f32 {
    (a + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU) - std::f32::consts::PI
}

/// A character walking forward at 5 cm/frame, facing `yaw` (heading, radians),
/// starting at `start`, with a little knee bend and a spine that twists by
/// `twist · sin(0.4 f)` (which turns the shoulders, not the hips).
fn walk(sk: &Arc<Skeleton>, yaw: f32, start: Vec3, frames: usize) -> Motion {
    walk_twisting(sk, yaw, start, frames, 0.0)
}

fn walk_twisting(sk: &Arc<Skeleton>, yaw: f32, start: Vec3, frames: usize, twist: f32) -> Motion {
    let n = sk.len();
    let mut m = Motion::rest(sk.clone(), 30.0, frames);
    let fwd = Quat::from_rotation_y(yaw) * Vec3::Z;
    let knee = sk.index_of("LowerLeg_L").unwrap();
    let spine = sk.index_of("Spine").unwrap();
    for f in 0..frames {
        m.translations[f * n] =
            start + fwd * (0.05 * f as f32) + Vec3::Y * (0.01 * (f as f32).sin());
        m.rotations[f * n] = Quat::from_rotation_y(yaw) * Quat::from_rotation_x(0.05);
        m.rotations[f * n + knee] = Quat::from_rotation_x(0.3 * (0.4 * f as f32).sin());
        m.rotations[f * n + spine] = Quat::from_rotation_y(twist * (0.4 * f as f32).sin());
    }
    m
}

#[test]
fn heading_of_rest_and_yawed_poses() {
    let sk = eval_skeleton();
    let rest = sk.rest_positions();
    assert!(heading(&rest, &sk).abs() < 1e-6);
    // Yawing the pose by +90° makes it face +X: heading π/2.
    let r = Quat::from_rotation_y(FRAC_PI_2);
    let turned: Vec<Vec3> = rest.iter().map(|p| r * *p).collect();
    assert!((heading(&turned, &sk) - FRAC_PI_2).abs() < 1e-5);
    let r = Quat::from_rotation_y(-2.5);
    let turned: Vec<Vec3> = rest.iter().map(|p| r * *p).collect();
    assert!((wrap(heading(&turned, &sk) + 2.5)).abs() < 1e-5);
    // Wrong length or missing joints are errors.
    assert!(try_heading(&rest[..5], &sk).is_err());
}

#[test]
fn heading_comes_from_geometry_not_joint_axes() {
    // A skeleton whose rest pose is baked facing +X (left at −Z), all rotations
    // identity: the root's axes still say +Z, the body says +X.
    let mut sk = eval_skeleton();
    let bake = Quat::from_rotation_y(FRAC_PI_2);
    for j in &mut sk.joints {
        j.offset = bake * j.offset;
    }
    let sk = Arc::new(sk);
    let rest = sk.rest_positions();
    assert!((heading(&rest, &sk) - FRAC_PI_2).abs() < 1e-5);
    let m = Motion::rest(sk.clone(), 30.0, 3);
    let norm = normalise(&m, 0);
    assert!(heading(&norm.global_pose(0).positions, &sk).abs() < 1e-5);
}

#[test]
fn normalise_puts_hips_at_origin_facing_plus_z() {
    let sk = Arc::new(eval_skeleton());
    let hips = sk.index_of("Hips").unwrap();
    for (yaw, reference) in [(1.0f32, 0usize), (-2.3, 9), (3.0, 19)] {
        let m = walk(&sk, yaw, Vec3::new(3.0, 0.0, -2.0), 20);
        let before = m.global_positions();
        let out = normalise(&m, reference);
        let after = out.global_positions();
        let n = sk.len();
        let h = after[reference * n + hips];
        // Hips XZ at the origin, height unchanged.
        assert!(h.x.abs() < 1e-5 && h.z.abs() < 1e-5, "{h}");
        assert!((h.y - before[reference * n + hips].y).abs() < 1e-6);
        // Facing +Z at the reference frame.
        let pose = &after[reference * n..(reference + 1) * n];
        assert!(heading(pose, &sk).abs() < 1e-4, "{}", heading(pose, &sk));
        // Walking forward: towards +Z, not sideways.
        let d = after[19 * n + hips] - after[hips];
        assert!(d.z > 0.9 && d.x.abs() < 1e-3, "{d}");
        // Every global position moved rigidly: p' = R (p − o).
        let t = Normalisation::at(&m, reference).unwrap();
        for (a, b) in before.iter().zip(&after) {
            assert!((t.apply_point(*a) - *b).length() < 1e-5);
        }
        // Only the root's local transform changed.
        for f in 0..20 {
            for j in 1..n {
                assert_eq!(out.rotation(f, j), m.rotation(f, j));
                assert_eq!(out.translation(f, j), m.translation(f, j));
            }
        }
    }
    assert!(try_normalise(&walk(&sk, 0.0, Vec3::ZERO, 5), 5).is_err());
}

#[test]
fn heading_weights_hips_and_shoulders_by_width() {
    // Hips face +Z (across = 0.18 m along +X); the spine twists the shoulders by
    // 0.4 rad (across = 2 · (0.05 + 0.12) = 0.34 m at 0.4 rad). Forward is the sum
    // of the across vectors crossed with up, so the heading is
    // atan2(0.34 sin 0.4, 0.18 + 0.34 cos 0.4) ≈ 0.2557 rad.
    let sk = Arc::new(eval_skeleton());
    let mut m = Motion::rest(sk.clone(), 30.0, 1);
    m.rotations[sk.index_of("Spine").unwrap()] = Quat::from_rotation_y(0.4);
    let expect = (0.34f32 * 0.4f32.sin()).atan2(0.18 + 0.34 * 0.4f32.cos());
    let h = heading(&m.global_pose(0).positions, &sk);
    assert!((h - expect).abs() < 1e-5, "{h} vs {expect}");
    // So in a twisting walk, normalising at a frame whose twist puts the heading
    // at h leaves the walk direction at −h from +Z.
    let w = walk_twisting(&sk, 0.8, Vec3::new(-1.0, 0.0, 4.0), 20, 0.2);
    let out = normalise(&w, 9);
    let h = heading(&w.global_pose(9).positions, &sk) - 0.8;
    let hips = sk.index_of("Hips").unwrap();
    let d = out.translation(19, hips) - out.translation(0, hips);
    assert!(h.abs() > 0.01);
    assert!((d.x.atan2(d.z) + h).abs() < 1e-4, "{d} {h}");
}
