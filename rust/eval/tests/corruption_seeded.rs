//! Seeded corruptions: determinism, noise statistics, spike and drop rates, masks.

use std::sync::Arc;

use glam::{Quat, Vec3};
use phasemp_eval::camera::Camera;
use phasemp_eval::corruption::*;
use phasemp_motion::{Joint, Motion, Skeleton};
use rand::Rng;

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

const PINNED_STREAM_0: [u64; 2] = [0xb585f767a79a3b6c, 0x7746a55fbad8c037];
const PINNED_JITTER: ([f32; 4], [f32; 3]) = (
    [-0.043252084, 0.008901878, -0.018715994, 0.9988492],
    [0.0012986022, 0.0024505854, -0.003649684],
);
const PINNED_STREAM_1: [u64; 2] = [0xc16a7b0fc8d48f13, 0xbcf538626f559066];

/// Angle of a rotation, degrees, in [0, 180].
fn angle_deg(q: Quat) -> f64 {
    let w = (q.normalize().w.abs() as f64).min(1.0);
    (2.0 * w.acos()).to_degrees()
}

fn some_motion(sk: &Arc<Skeleton>, frames: usize) -> Motion {
    let n = sk.len();
    let mut m = Motion::rest(sk.clone(), 30.0, frames);
    for f in 0..frames {
        for j in 0..n {
            m.rotations[f * n + j] = Quat::from_euler(
                glam::EulerRot::YXZ,
                0.01 * (f + j) as f32,
                0.3 * ((f * 7 + j) as f32).sin(),
                -0.2,
            );
        }
        m.translations[f * n] = Vec3::new(0.02 * f as f32, 0.95, 0.0);
    }
    m
}

#[test]
fn same_seed_same_output_other_window_other_output() {
    let sk = Arc::new(eval_skeleton());
    let m = some_motion(&sk, 30);
    let a = spikes(&m, &mut window_rng(5, 3)).motion;
    let b = spikes(&m, &mut window_rng(5, 3)).motion;
    assert_eq!(a, b);
    let c = spikes(&m, &mut window_rng(5, 4)).motion;
    let d = spikes(&m, &mut window_rng(6, 3)).motion;
    assert_ne!(a.rotations, c.rotations);
    assert_ne!(a.rotations, d.rotations);
    // A window's generator does not depend on what the others drew (--limit).
    let mut r = window_rng(5, 3);
    let x: Vec<u64> = (0..4).map(|_| r.random()).collect();
    for w in 0..3 {
        let _ = jitter(&m, &mut window_rng(5, w));
    }
    let mut r = window_rng(5, 3);
    assert_eq!(x, (0..4).map(|_| r.random::<u64>()).collect::<Vec<_>>());
    // Keypoints and position noise too.
    let p = m.global_positions();
    let cam = Camera::benchmark();
    assert_eq!(
        keypoints(&p, 21, &cam, &mut window_rng(1, 0)).unwrap(),
        keypoints(&p, 21, &cam, &mut window_rng(1, 0)).unwrap()
    );
    assert_ne!(
        keypoints(&p, 21, &cam, &mut window_rng(1, 0)).unwrap(),
        keypoints(&p, 21, &cam, &mut window_rng(1, 1)).unwrap()
    );
    assert_eq!(
        position_noise(&p, 0.01, &mut window_rng(2, 7)),
        position_noise(&p, 0.01, &mut window_rng(2, 7))
    );
}

#[test]
fn generator_stream_is_pinned() {
    // ChaCha8 is specified bit for bit: seed 0, stream 0 and seed 0, stream 1
    // must give these words on any machine (a change here changes every
    // benchmark input).
    let mut r0 = window_rng(0, 0);
    let mut r1 = window_rng(0, 1);
    let a: Vec<u64> = (0..2).map(|_| r0.random()).collect();
    let b: Vec<u64> = (0..2).map(|_| r1.random()).collect();
    println!("{a:x?} {b:x?}");
    assert_eq!(a, PINNED_STREAM_0);
    assert_eq!(b, PINNED_STREAM_1);
    // And the documented draw order on top of it: the first jittered joint and
    // the first root offset of seed 0, window 0 (rest pose, one frame).
    let sk = Arc::new(eval_skeleton());
    let out = jitter(&Motion::rest(sk.clone(), 30.0, 1), &mut window_rng(0, 0));
    let q = out.rotations[0];
    let d = out.translations[0] - sk.joints[0].offset;
    println!("{:?} {:?}", q.to_array(), d.to_array());
    let (pq, pd) = PINNED_JITTER;
    assert!(Quat::from_array(pq).dot(q).abs() > 1.0 - 1e-6, "{q:?}");
    assert!((Vec3::from(pd) - d).length() < 1e-6, "{d:?}");
}

#[test]
fn jitter_is_post_multiplied_local_noise() {
    // Same draws on a motion with identity rotations and on one with rotations
    // R: the noisy result is R · noise, i.e. q' = q · noise.
    let sk = Arc::new(eval_skeleton());
    let m = some_motion(&sk, 10);
    let mut id = m.clone();
    id.rotations.iter_mut().for_each(|q| *q = Quat::IDENTITY);
    let noisy = jitter(&m, &mut window_rng(9, 0));
    let noise = jitter(&id, &mut window_rng(9, 0));
    for i in 0..m.rotations.len() {
        let expect = m.rotations[i] * noise.rotations[i];
        assert!(expect.dot(noisy.rotations[i]).abs() > 1.0 - 1e-6);
    }
    // Only the root's translation gets noise; the noise is the same in both.
    for f in 0..10 {
        for j in 1..21 {
            assert_eq!(noisy.translation(f, j), m.translation(f, j));
        }
        let d1 = noisy.translation(f, 0) - m.translation(f, 0);
        let d2 = noise.translation(f, 0) - id.translation(f, 0);
        assert!((d1 - d2).length() < 1e-6);
    }
}

#[test]
fn jitter_statistics() {
    // 2000 frames × 21 joints = 42 000 draws. The angle ~ N(0, 4°), so the RMS of
    // the rotation angle is 4° (±1%·few); the root noise has std 1 cm per axis;
    // axes are uniform (mean ≈ 0).
    let sk = Arc::new(eval_skeleton());
    let frames = 2000;
    let m = Motion::rest(sk.clone(), 30.0, frames);
    let out = jitter(&m, &mut window_rng(0, 0));
    let angles: Vec<f64> = out.rotations.iter().map(|q| angle_deg(*q)).collect();
    let rms = (angles.iter().map(|a| a * a).sum::<f64>() / angles.len() as f64).sqrt();
    assert!((rms - 4.0).abs() < 0.06, "rms {rms}");
    // |N(0, σ)| has mean σ·sqrt(2/π) ≈ 3.19°.
    let mean = angles.iter().sum::<f64>() / angles.len() as f64;
    assert!(
        (mean - 4.0 * (2.0 / std::f64::consts::PI).sqrt()).abs() < 0.06,
        "mean {mean}"
    );
    let axis_mean = out
        .rotations
        .iter()
        .map(|q| q.to_axis_angle().0 * q.to_axis_angle().1.signum())
        .fold(Vec3::ZERO, |a, b| a + b)
        / out.rotations.len() as f32;
    assert!(axis_mean.length() < 0.03, "{axis_mean}");
    let d: Vec<Vec3> = (0..frames)
        .map(|f| out.translation(f, 0) - m.translation(f, 0))
        .collect();
    for axis in 0..3 {
        let var = d.iter().map(|v| (v[axis] as f64).powi(2)).sum::<f64>() / frames as f64;
        assert!(
            (var.sqrt() - 0.01).abs() < 0.0006,
            "axis {axis}: {}",
            var.sqrt()
        );
    }
}

#[test]
fn spike_rate_and_shape() {
    let sk = Arc::new(eval_skeleton());
    let frames = 3000;
    let m = some_motion(&sk, frames);
    let s = spikes(&m, &mut window_rng(3, 0));
    let jit = jitter(&m, &mut window_rng(3, 0)); // the same jitter draws come first
    let pairs = (frames * 21) as f64;
    let onsets = s.onsets.iter().filter(|o| **o).count() as f64;
    // Binomial(63 000, 0.01): mean 630, sd ≈ 25.
    assert!(
        (onsets / pairs - 0.01).abs() < 0.0013,
        "onset rate {}",
        onsets / pairs
    );
    let affected = s.affected.iter().filter(|a| **a > 0).count() as f64;
    // Mean spike length 2 frames → ≈ 2% affected (slightly less for overlaps).
    assert!(
        (affected / onsets - 2.0).abs() < 0.12,
        "{}",
        affected / onsets
    );
    let mut lens = [0usize; 4];
    for i in 0..s.onsets.len() {
        let (f, j) = (i / 21, i % 21);
        if s.affected[i] == 1 {
            // A single spike on top of the jitter: exactly 45°.
            let diff = jit.rotations[i].inverse() * s.motion.rotations[i];
            assert!((angle_deg(diff) - 45.0).abs() < 0.01, "{}", angle_deg(diff));
        } else if s.affected[i] == 0 {
            assert!(jit.rotations[i].dot(s.motion.rotations[i]).abs() > 1.0 - 1e-6);
        }
        // Length of an isolated spike (no other onset on this joint within 3
        // frames before or after): the run of affected frames from the onset.
        let lo = f.saturating_sub(3);
        let hi = (f + 4).min(frames);
        if s.onsets[i] && (lo..hi).filter(|&g| s.onsets[g * 21 + j]).count() == 1 {
            let len = (f..hi).take_while(|&g| s.affected[g * 21 + j] > 0).count();
            if f + 3 < frames {
                lens[len] += 1;
            }
        }
    }
    assert_eq!(lens[0], 0);
    for l in 1..=3 {
        assert!(lens[l] > 150, "{lens:?}");
    }
    // The jittered part is identical to plain jitter: root translations match.
    assert_eq!(s.motion.translations, jit.translations);
}

#[test]
fn keypoints_drop_rate_and_noise() {
    let sk = Arc::new(eval_skeleton());
    let frames = 1000;
    let m = some_motion(&sk, frames);
    let p: Vec<Vec3> = m
        .global_positions()
        .iter()
        .map(|q| Vec3::new(q.x * 0.1, q.y, q.z))
        .collect();
    let cam = Camera::benchmark();
    let k = keypoints(&p, 21, &cam, &mut window_rng(0, 2)).unwrap();
    assert_eq!(k.points.len(), frames * 21);
    let dropped = k.confidence.iter().filter(|c| **c == 0.0).count() as f64 / (frames * 21) as f64;
    assert!((dropped - 0.05).abs() < 0.005, "drop rate {dropped}");
    let (mut sq, mut cnt) = (0.0f64, 0usize);
    for (i, (pt, c)) in k.points.iter().zip(&k.confidence).enumerate() {
        if *c == 0.0 {
            assert_eq!(*pt, glam::Vec2::ZERO);
        } else {
            assert_eq!(*c, 1.0);
            let e = *pt - cam.project(p[i]).unwrap();
            sq += (e.x as f64).powi(2) + (e.y as f64).powi(2);
            cnt += 2;
        }
    }
    let sd = (sq / cnt as f64).sqrt();
    assert!((sd - 3.0).abs() < 0.05, "pixel noise sd {sd}");
}

#[test]
fn keypoints_behind_camera_is_an_error() {
    let cam = Camera::benchmark();
    let mut p = vec![Vec3::new(0.0, 1.0, 0.0); 6];
    p[4] = Vec3::new(0.0, 1.0, 9.0); // behind the camera at z = 8
    let e = keypoints(&p, 3, &cam, &mut window_rng(0, 0)).unwrap_err();
    assert_eq!((e.frame, e.joint), (1, 1));
    assert!((e.depth + 1.0).abs() < 1e-6);
    let _as_eval_error: phasemp_eval::EvalError = e.into();
}

#[test]
fn position_noise_statistics() {
    let p = vec![Vec3::new(1.0, 2.0, 3.0); 20_000];
    let q = position_noise(&p, 0.01, &mut window_rng(4, 0));
    let var = p
        .iter()
        .zip(&q)
        .map(|(a, b)| (*b - *a).length_squared() as f64)
        .sum::<f64>()
        / (3.0 * p.len() as f64);
    assert!((var.sqrt() - 0.01).abs() < 0.0002, "{}", var.sqrt());
}

#[test]
fn occlusion_and_tracker_masks() {
    let sk = eval_skeleton();
    let n = sk.len();
    let lb = lowerbody_visible(&sk, 120).unwrap();
    assert_eq!(lb.len(), 120 * n);
    for f in [0, 60, 119] {
        let hidden: Vec<&str> = (0..n)
            .filter(|j| !lb[f * n + j])
            .map(|j| sk.joints[j].name.as_str())
            .collect();
        assert_eq!(hidden.len(), 8);
        for name in LEG_JOINTS {
            assert!(hidden.contains(&name));
        }
    }
    // (120 − G) / 2, rounded down.
    assert_eq!(gap_start(120, 15).unwrap(), 52);
    assert_eq!(gap_start(120, 30).unwrap(), 45);
    assert_eq!(gap_start(120, 60).unwrap(), 30);
    assert_eq!(gap_range(90, 30).unwrap(), 30..60);
    assert!(gap_start(120, 121).is_err());
    let g = gap_visible(n, 120, 15).unwrap();
    for f in 0..120 {
        let inside = (52..67).contains(&f);
        assert!((0..n).all(|j| g[f * n + j] != inside), "frame {f}");
    }
    assert_eq!(
        gap_frames(120, 15).unwrap().iter().filter(|b| **b).count(),
        15
    );
    let sp = sparse_visible(&sk, 90).unwrap();
    assert_eq!(sp.iter().filter(|b| **b).count(), 90 * 6);
    for name in SPARSE_TRACKERS {
        let j = sk.index_of(name).unwrap();
        assert!((0..90).all(|f| sp[f * n + j]));
    }
    assert!(!sp[sk.index_of("Toes_L").unwrap()]);
}

#[test]
fn denoise_variants_parse() {
    assert_eq!(DenoiseNoise::parse("jitter"), Some(DenoiseNoise::Jitter));
    assert_eq!(DenoiseNoise::parse("spikes"), Some(DenoiseNoise::Spikes));
    assert_eq!(DenoiseNoise::parse("x"), None);
    let sk = Arc::new(eval_skeleton());
    let m = some_motion(&sk, 8);
    assert_eq!(
        DenoiseNoise::Spikes.apply(&m, &mut window_rng(1, 1)),
        spikes(&m, &mut window_rng(1, 1)).motion
    );
}
