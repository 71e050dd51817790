//! MPJPE, root errors, PA-MPJPE, accel error, jitter and foot skating on
//! hand-computed cases.

use std::sync::Arc;

use glam::{Quat, Vec3};
use phasemp_eval::metrics::*;
use phasemp_motion::{Joint, Motion, Skeleton};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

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

/// Rest-pose motion whose root follows `root` (one position per frame).
fn motion_with_root(sk: &Arc<Skeleton>, root: &[Vec3]) -> Motion {
    let mut m = Motion::rest(sk.clone(), 30.0, root.len());
    for (f, r) in root.iter().enumerate() {
        m.translations[f * sk.len()] = *r;
    }
    m
}

#[test]
fn mpjpe_hand_computed_with_mask() {
    // 2 frames × 2 joints; errors 5, 10, 0, 1 mm.
    let gt = vec![Vec3::ZERO; 4];
    let pred = vec![
        Vec3::new(0.003, 0.004, 0.0),
        Vec3::new(0.0, 0.0, 0.01),
        Vec3::ZERO,
        Vec3::new(0.001, 0.0, 0.0),
    ];
    let all = mpjpe(&pred, &gt, 2, None).unwrap();
    assert_eq!(all.count, 4);
    assert!(close(all.value().unwrap(), 4.0, 1e-4), "{all:?}");
    let mask = [true, false, true, true];
    let some = mpjpe(&pred, &gt, 2, Some(&mask)).unwrap();
    assert_eq!(some.count, 3);
    assert!(close(some.value().unwrap(), 2.0, 1e-4));
    // Frame × joint masks compose.
    let m = frame_joint_mask(&[false, true], &[true, true]);
    assert_eq!(m, vec![false, false, true, true]);
    assert!(close(
        mpjpe(&pred, &gt, 2, Some(&m)).unwrap().value().unwrap(),
        0.5,
        1e-4
    ));
    // Shape errors are errors, not panics.
    assert!(mpjpe(&pred[..3], &gt, 2, None).is_err());
    assert!(mpjpe(&pred, &gt, 2, Some(&mask[..2])).is_err());
}

#[test]
fn mean_pools_items_across_windows() {
    let a = Mean::new(10.0, 2); // window mean 5
    let b = Mean::new(2.0, 2); // window mean 1
    let c = Mean::EMPTY; // no items (e.g. no contact)
    let total: Mean = [a, b, c].iter().sum();
    assert_eq!(total.count, 4);
    assert!(close(total.value().unwrap(), 3.0, 1e-12));
    assert_eq!(Mean::EMPTY.value(), None);
    assert!(Mean::EMPTY.value_or_nan().is_nan());
}

#[test]
fn root_error_and_root_relative_mpjpe() {
    let sk = Arc::new(eval_skeleton());
    let gt = motion_with_root(&sk, &[Vec3::new(0.0, 0.95, 0.0), Vec3::new(0.0, 0.95, 0.1)]);
    // Prediction: the same pose shifted by 3 cm in x then 4 cm in y.
    let pred = motion_with_root(
        &sk,
        &[Vec3::new(0.03, 0.95, 0.0), Vec3::new(0.0, 0.99, 0.1)],
    );
    let (gp, pp) = (gt.global_positions(), pred.global_positions());
    let r = root_error(&pp, &gp, &sk, None).unwrap();
    assert_eq!(r.count, 2);
    assert!(close(r.value().unwrap(), 35.0, 1e-3), "{r:?}");
    assert!(close(
        root_error(&pp, &gp, &sk, Some(&[false, true]))
            .unwrap()
            .value()
            .unwrap(),
        40.0,
        1e-3
    ));
    // A rigid shift: absolute MPJPE is the shift, root-relative MPJPE is zero.
    assert!(close(
        mpjpe(&pp, &gp, 21, None).unwrap().value().unwrap(),
        35.0,
        1e-3
    ));
    let rel = mpjpe_root_relative(&pp, &gp, &sk, None).unwrap();
    assert_eq!(rel.count, 42);
    assert!(rel.value().unwrap() < 1e-3);
    // Moving one hand by 2 cm (after the root shift) shows up root-relatively:
    // 2 cm on 1 of 21 joints in frame 0.
    let mut pp2 = pp.clone();
    let hand = sk.index_of("Hand_L").unwrap();
    pp2[hand].y += 0.02;
    let rel = mpjpe_root_relative(&pp2, &gp, &sk, None).unwrap();
    assert!(close(rel.sum, 20.0, 1e-3), "{rel:?}");
}

#[test]
fn pa_mpjpe_similarity_copy_is_zero() {
    let sk = eval_skeleton();
    let gt: Vec<Vec3> = {
        // A non-planar pose: rest pose with the left arm raised forward.
        let mut m = Motion::rest(Arc::new(sk.clone()), 30.0, 2);
        let arm = sk.index_of("UpperArm_L").unwrap();
        m.rotations[arm] = Quat::from_rotation_y(-1.0);
        m.rotations[21 + arm] = Quat::from_rotation_z(0.8);
        m.global_positions()
    };
    let r = Quat::from_euler(glam::EulerRot::YXZ, 0.7, -0.4, 1.9);
    let pred: Vec<Vec3> = gt
        .iter()
        .map(|p| r * (*p * 1.7) + Vec3::new(0.5, -2.0, 3.0))
        .collect();
    let pa = pa_mpjpe(&pred, &gt, 21, None).unwrap();
    assert_eq!(pa.count, 42);
    assert!(pa.value().unwrap() < 1e-2, "{pa:?}");
    // Without alignment the error is large.
    assert!(mpjpe(&pred, &gt, 21, None).unwrap().value().unwrap() > 500.0);
}

#[test]
fn pa_mpjpe_known_perturbation() {
    // Octahedron ±e_x, ±e_y, ±e_z (centroid 0). The prediction stretches x by
    // (1 + a) and y by (1 − a): the cross-covariance is (I + D)/3, symmetric and
    // positive, so the best rotation is I and the best scale
    // s = tr((I + D)/3) / (Σ|(I + D)x|² / 6) = 1 / ((3 + 2a²) / 3) = 3 / (3 + 2a²).
    // Residuals: |s(1 + a) − 1| on ±x, |s(1 − a) − 1| on ±y, |s − 1| on ±z.
    let a = 0.1f64;
    let gt = [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z];
    let stretch = |p: Vec3| Vec3::new(p.x * (1.0 + a as f32), p.y * (1.0 - a as f32), p.z);
    let s = 3.0 / (3.0 + 2.0 * a * a);
    let expect_m =
        ((s * (1.0 + a) - 1.0).abs() + (s * (1.0 - a) - 1.0).abs() + (s - 1.0).abs()) / 3.0;
    let expect = expect_m * 1000.0; // ≈ 68.43 mm
    let pred: Vec<Vec3> = gt.iter().map(|p| stretch(*p)).collect();
    let pa = pa_mpjpe(&pred, &gt, 6, None).unwrap();
    assert!(
        close(pa.value().unwrap(), expect, 1e-2),
        "{pa:?} vs {expect}"
    );
    let sim = similarity_procrustes(&pred, &gt);
    assert!(close(sim.scale, s, 1e-6));
    // Moving the prediction by any similarity changes nothing.
    let r = Quat::from_euler(glam::EulerRot::XYZ, -0.3, 2.2, 0.9);
    let moved: Vec<Vec3> = pred
        .iter()
        .map(|p| r * (*p * 0.4) + Vec3::new(1.0, 2.0, -3.0))
        .collect();
    assert!(close(
        pa_mpjpe(&moved, &gt, 6, None).unwrap().value().unwrap(),
        expect,
        1e-2
    ));
}

#[test]
fn pa_mpjpe_never_reflects() {
    // A chiral point set and its mirror image: the best proper rotation cannot
    // undo a mirror, so the error stays well above zero, and R is proper.
    let gt = [
        Vec3::ZERO,
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.0, 2.0, 0.0),
        Vec3::new(0.0, 0.0, 3.0),
    ];
    let mirrored: Vec<Vec3> = gt.iter().map(|p| Vec3::new(-p.x, p.y, p.z)).collect();
    let sim = similarity_procrustes(&mirrored, &gt);
    assert!((sim.rotation.determinant() - 1.0).abs() < 1e-9);
    assert!(pa_mpjpe(&mirrored, &gt, 4, None).unwrap().value().unwrap() > 100.0);
}

#[test]
fn accel_error_hand_computed() {
    // One joint, 4 frames, both moving at 1 cm/frame in x; the prediction has a
    // 1 mm bump at frame 1: a_pred − a_gt = −2 mm at t = 1, +1 mm at t = 2.
    let gt: Vec<Vec3> = (0..4)
        .map(|t| Vec3::new(0.01 * t as f32, 1.0, 0.0))
        .collect();
    let mut pred = gt.clone();
    pred[1].x += 0.001;
    let a = accel_error(&pred, &gt, 1).unwrap();
    assert_eq!(a.count, 2);
    assert!(close(a.value().unwrap(), 1.5, 1e-4), "{a:?}");
    assert!(accel_error(&gt, &gt, 1).unwrap().value().unwrap() < 1e-6);
    // Too short for a second difference: nothing counted.
    assert!(accel_error(&gt[..2], &gt[..2], 1).unwrap().is_empty());
}

#[test]
fn jitter_hand_computed() {
    // x = t³ mm: the third difference is 6 mm/frame³ everywhere. Two joints; the
    // second stands still.
    let mut p = Vec::new();
    for t in 0..6 {
        p.push(Vec3::new(0.001 * (t * t * t) as f32, 0.0, 0.0));
        p.push(Vec3::new(0.0, 1.0, 0.0));
    }
    let j = jitter(&p, 2).unwrap();
    assert_eq!(j.count, 6); // 3 frames × 2 joints
    assert!(close(j.value().unwrap(), 3.0, 1e-3), "{j:?}");
    assert!(close(j.sum, 18.0, 1e-2));
}

#[test]
fn foot_skating_hand_computed() {
    let sk = Arc::new(eval_skeleton());
    // Ground truth: rest pose (toes 2 cm high), still for frames 0–2, then lifted
    // 10 cm at frames 3–4 (no contact there).
    let gt_root: Vec<Vec3> = (0..5)
        .map(|t| Vec3::new(0.0, if t >= 3 { 1.05 } else { 0.95 }, 0.0))
        .collect();
    // Prediction slides in x: 0, 1, 3, 6, 10 mm, and bobs vertically (ignored).
    let xs = [0.0, 0.001, 0.003, 0.006, 0.010];
    let pred_root: Vec<Vec3> = (0..5)
        .map(|t| Vec3::new(xs[t], 0.95 + 0.004 * t as f32, 0.0))
        .collect();
    let gt = motion_with_root(&sk, &gt_root).global_positions();
    let pred = motion_with_root(&sk, &pred_root).global_positions();
    // Horizontal speeds: frame 0 → 1 mm (to frame 1), 1 → 1, 2 → 2. Two toes.
    let fs = foot_skating(&pred, &gt, &sk, None).unwrap();
    assert_eq!(fs.count, 6);
    assert!(close(fs.value().unwrap(), 4.0 / 3.0, 1e-3), "{fs:?}");
    // Frames 2.. only: frame 2 is the one contact left, speed 2 mm.
    let mask = [false, false, true, true, true];
    let fs = foot_skating(&pred, &gt, &sk, Some(&mask)).unwrap();
    assert_eq!(fs.count, 2);
    assert!(close(fs.value().unwrap(), 2.0, 1e-3));
    // A perfect prediction does not skate.
    assert!(foot_skating(&gt, &gt, &sk, None).unwrap().value().unwrap() < 1e-6);
}

#[test]
fn joint_lookup_errors_on_missing_names() {
    let sk = eval_skeleton();
    assert!(joint_index(&sk, "Toes_L").is_ok());
    assert!(joint_index(&sk, "joint_Root").is_err());
    assert!(joint_set(&sk, &["Hips", "Nope"]).is_err());
}
