//! In-betweening baselines: `zerovel`, `interp`, `bezier`.

#![allow(clippy::needless_range_loop)]

mod baselines {
    use std::sync::Arc;

    use glam::{Quat, Vec3};
    use phasemp_eval::baselines::{
        auto_clamped_handles, bezier, bezier_channel, bezier_motion, eval_bezier, interp_motion,
        zerovel_motion,
    };
    use phasemp_motion::{rotation, Joint, Motion, Skeleton};

    fn skeleton() -> Arc<Skeleton> {
        let j = |name: &str, parent, offset| Joint {
            name: name.into(),
            parent,
            offset,
            channels: vec![],
            end_site: None,
        };
        Arc::new(
            Skeleton::new(vec![
                j("Hips", None, Vec3::ZERO),
                j("Spine", Some(0), Vec3::new(0.0, 0.2, 0.0)),
                j("UpperLeg_L", Some(0), Vec3::new(0.1, -0.05, 0.0)),
                j("LowerLeg_L", Some(2), Vec3::new(0.0, -0.4, 0.0)),
            ])
            .unwrap(),
        )
    }

    /// A motion whose frames `known` carry a varied pose and whose other frames
    /// hold `garbage` (which a method must not read).
    fn keyed(frames: usize, known: &[bool], garbage: f32) -> Motion {
        let sk = skeleton();
        let n = sk.len();
        let rest = sk.rest_translations();
        let mut t = Vec::new();
        let mut r = Vec::new();
        for f in 0..frames {
            for j in 0..n {
                if known[f] {
                    let a = f as f32 * 0.07 + j as f32 * 0.4;
                    let q = Quat::from_euler(
                        glam::EulerRot::YXZ,
                        a.sin(),
                        0.5 * (1.3 * a).cos(),
                        0.2 * a,
                    );
                    // Store some keys with the negated sign (the same rotation).
                    r.push(if (f + j) % 3 == 0 { -q } else { q });
                    t.push(if j == 0 {
                        Vec3::new(0.03 * f as f32, 0.9 + 0.02 * a.sin(), -0.01 * f as f32)
                    } else {
                        rest[j] + Vec3::splat(1e-3 * j as f32)
                    });
                } else {
                    r.push(Quat::from_rotation_z(garbage * (j + 1) as f32).normalize());
                    t.push(Vec3::splat(garbage * 1e3));
                }
            }
        }
        Motion::new(sk, 30.0, t, r).unwrap()
    }

    fn mask(frames: usize, keys: &[usize]) -> Vec<bool> {
        (0..frames).map(|f| keys.contains(&f)).collect()
    }

    fn bits(q: Quat) -> [u32; 4] {
        q.to_array().map(f32::to_bits)
    }

    fn vbits(v: Vec3) -> [u32; 3] {
        v.to_array().map(f32::to_bits)
    }

    fn assert_keys_bit_identical(out: &Motion, m: &Motion, known: &[bool]) {
        for f in (0..m.frames()).filter(|&f| known[f]) {
            for j in 0..m.joints() {
                assert_eq!(
                    bits(out.rotation(f, j)),
                    bits(m.rotation(f, j)),
                    "rotation frame {f} joint {j}"
                );
                assert_eq!(
                    vbits(out.translation(f, j)),
                    vbits(m.translation(f, j)),
                    "translation frame {f} joint {j}"
                );
            }
        }
    }

    type Baseline = fn(&Motion, &[bool]) -> phasemp_eval::error::Result<Motion>;
    const POSE_BASELINES: [(&str, Baseline); 3] = [
        ("zerovel", zerovel_motion),
        ("interp", interp_motion),
        ("bezier", bezier_motion),
    ];

    #[test]
    fn pose_baselines_keep_keys_and_never_read_unknown_frames() {
        // Transition layout: context 0..=9, target 10+T.
        let mut keys: Vec<usize> = (0..10).collect();
        keys.push(25);
        let known = mask(40, &keys);
        let (a, b) = (keyed(40, &known, 0.3), keyed(40, &known, -0.8));
        for (name, f) in POSE_BASELINES {
            let (oa, ob) = (f(&a, &known).unwrap(), f(&b, &known).unwrap());
            assert_keys_bit_identical(&oa, &a, &known);
            assert_eq!(oa, ob, "{name} read an unknown frame");
            oa.validate().unwrap();
            for q in &oa.rotations {
                assert!((q.length() - 1.0).abs() < 1e-5, "{name}");
            }
            // Non-root offsets come from the known frames.
            for fr in 0..40 {
                for j in 1..4 {
                    assert_eq!(oa.translation(fr, j), a.translation(9, j), "{name}");
                }
            }
            assert!(f(&a, &[false; 40]).is_err());
            assert!(f(&a, &known[..39]).is_err());
        }
    }

    #[test]
    fn zerovel_holds_the_last_known_pose() {
        let mut keys: Vec<usize> = (0..10).collect();
        keys.push(25);
        let known = mask(35, &keys);
        let m = keyed(35, &known, 0.5);
        let out = zerovel_motion(&m, &known).unwrap();
        for f in 10..25 {
            assert_eq!(out.frame_rotations(f), m.frame_rotations(9));
            assert_eq!(out.frame_translations(f), m.frame_translations(9));
        }
        for f in 26..35 {
            assert_eq!(out.frame_rotations(f), m.frame_rotations(25));
        }
        // Nothing known before: the first known pose.
        let known = mask(10, &[4, 8]);
        let m = keyed(10, &known, 0.5);
        let out = zerovel_motion(&m, &known).unwrap();
        assert_eq!(out.frame_rotations(0), m.frame_rotations(4));
        assert_eq!(out.frame_rotations(6), m.frame_rotations(4));
    }

    #[test]
    fn interp_is_lerp_and_slerp_between_keys() {
        let known = mask(21, &[0, 10, 20]);
        let m = keyed(21, &known, 0.5);
        let out = interp_motion(&m, &known).unwrap();
        assert_keys_bit_identical(&out, &m, &known);
        for j in 0..4 {
            let want = rotation::slerp(m.rotation(0, j), m.rotation(10, j), 0.5);
            assert!(out.rotation(5, j).dot(want).abs() > 1.0 - 1e-6);
            // The midpoint is equally far (angle) from both keys, on the short arc.
            let q = out.rotation(5, j);
            let ang = |a: Quat, b: Quat| 2.0 * a.dot(b).abs().min(1.0).acos();
            let (d0, d1) = (ang(q, m.rotation(0, j)), ang(q, m.rotation(10, j)));
            assert!((d0 - d1).abs() < 1e-3, "joint {j}: {d0} vs {d1}");
            assert!((d0 + d1 - ang(m.rotation(0, j), m.rotation(10, j))).abs() < 1e-3);
        }
        for f in 0..=10 {
            let t = f as f32 / 10.0;
            let want = m.translation(0, 0) + (m.translation(10, 0) - m.translation(0, 0)) * t;
            assert!((out.translation(f, 0) - want).length() < 1e-6);
        }
    }

    #[test]
    fn bezier_passes_through_the_keys_exactly() {
        let xs = [0.0, 10.0, 20.0, 30.0, 45.0];
        let ys = [0.3, -1.2, 0.7, 0.71, 5.0];
        let keys = auto_clamped_handles(&xs, &ys);
        for (x, y) in xs.iter().zip(ys) {
            assert_eq!(eval_bezier(&keys, *x).to_bits(), y.to_bits());
        }
        // Constant outside the keys.
        assert_eq!(eval_bezier(&keys, -3.0), 0.3);
        assert_eq!(eval_bezier(&keys, 50.0), 5.0);
        // Continuous at the keys.
        for (x, y) in xs.iter().zip(ys) {
            assert!((eval_bezier(&keys, x - 1e-7) - y).abs() < 1e-5);
            assert!((eval_bezier(&keys, x + 1e-7) - y).abs() < 1e-5);
        }
    }

    #[test]
    fn bezier_is_flat_at_an_extremum_and_at_the_ends() {
        let xs = [0.0, 10.0, 20.0];
        let ys = [0.0, 1.0, 0.5];
        let keys = auto_clamped_handles(&xs, &ys);
        assert_eq!(keys[1].left[1], 1.0);
        assert_eq!(keys[1].right[1], 1.0);
        for k in [0, 2] {
            assert_eq!(keys[k].left[1], ys[k]);
            assert_eq!(keys[k].right[1], ys[k]);
        }
        for h in [1e-3, 1e-2] {
            // Flat tangent: the deviation is second order in h.
            assert!((eval_bezier(&keys, 10.0 - h) - 1.0).abs() < 1e-2 * h);
            assert!((eval_bezier(&keys, 10.0 + h) - 1.0).abs() < 1e-2 * h);
        }
        assert!((0..=200).all(|i| eval_bezier(&keys, i as f64 * 0.1) <= 1.0));
    }

    fn sampled(xs: &[f64], ys: &[f64]) -> Vec<f64> {
        let at: Vec<f64> = (0..=((xs[xs.len() - 1] - xs[0]) * 10.0) as usize)
            .map(|i| xs[0] + i as f64 * 0.1)
            .collect();
        bezier_channel(xs, ys, &at)
    }

    #[test]
    fn bezier_does_not_overshoot_a_monotone_step() {
        let v = sampled(&[0.0, 10.0, 20.0, 30.0], &[0.0, 0.0, 1.0, 1.0]);
        let eps = 1e-12;
        assert!(v.iter().all(|&y| (-eps..=1.0 + eps).contains(&y)), "{v:?}");
        assert!(v.windows(2).all(|w| w[1] >= w[0] - eps));
        // Steep after shallow: the auto handle of the middle key would dip below
        // the previous key; the clamp keeps the curve monotone.
        let xs = [0.0, 10.0, 20.0, 30.0];
        let ys = [0.0, 0.1, 1.0, 1.05];
        let keys = auto_clamped_handles(&xs, &ys);
        assert_eq!(keys[1].left[1], 0.0);
        let v = sampled(&xs, &ys);
        assert!(v.windows(2).all(|w| w[1] >= w[0] - 1e-12), "not monotone");
        assert!(v.iter().all(|&y| (-eps..=1.05 + eps).contains(&y)));
        assert!(v[..=100].iter().all(|&y| y <= 0.1 + eps));
    }

    #[test]
    fn bezier_two_keys_make_an_ease_in_ease_out_s_curve() {
        let keys = auto_clamped_handles(&[0.0, 10.0], &[2.0, 4.0]);
        assert!((eval_bezier(&keys, 5.0) - 3.0).abs() < 1e-12);
        // Symmetric, slow at both ends, monotone.
        for x in [1.0, 2.5, 4.0] {
            let (a, b) = (eval_bezier(&keys, x), eval_bezier(&keys, 10.0 - x));
            assert!((a - 2.0 - (4.0 - b)).abs() < 1e-9);
        }
        assert!(eval_bezier(&keys, 2.5) < 2.5);
        assert!(eval_bezier(&keys, 0.1) - 2.0 < 1e-2);
        let v = sampled(&[0.0, 10.0], &[2.0, 4.0]);
        assert!(v.windows(2).all(|w| w[1] > w[0]));
    }

    #[test]
    fn bezier_handles_follow_blender_auto_handles() {
        let d = bezier::BLENDER_AUTO_HANDLE_DIVISOR;
        // Non-extremum interior key: slope = mean of the neighbouring slopes,
        // x extents la / 2.5614 and lb / 2.5614.
        let keys = auto_clamped_handles(&[0.0, 10.0, 40.0], &[0.0, 1.0, 4.0]);
        let k = keys[1];
        assert!((k.left[0] - (10.0 - 10.0 / d)).abs() < 1e-12);
        assert!((k.right[0] - (10.0 + 30.0 / d)).abs() < 1e-12);
        let slope = (0.1 + 0.1) / 2.0;
        assert!(((k.left[1] - 1.0) / (k.left[0] - 10.0) - slope).abs() < 1e-12);
        assert!(((k.right[1] - 1.0) / (k.right[0] - 10.0) - slope).abs() < 1e-12);
        // Very unequal spans: the long side is limited to 5 × the short one.
        let keys = auto_clamped_handles(&[0.0, 1.0, 20.0], &[0.0, 1.0, 2.0]);
        assert!((keys[1].right[0] - (1.0 + 5.0 / d)).abs() < 1e-12);
        assert!((keys[1].left[0] - (1.0 - 1.0 / d)).abs() < 1e-12);
        // End keys: extent from the mirrored neighbour.
        assert!((keys[0].right[0] - 1.0 / d).abs() < 1e-12);
        assert!((keys[2].left[0] - (20.0 - 19.0 / d)).abs() < 1e-12);
    }

    #[test]
    fn bezier_motion_interpolates_sign_flipped_keys_smoothly() {
        let known = mask(31, &[0, 10, 20, 30]);
        let m = keyed(31, &known, 0.5);
        let out = bezier_motion(&m, &known).unwrap();
        assert_keys_bit_identical(&out, &m, &known);
        // Consecutive frames stay close (no flip through the long way round).
        for f in 1..31 {
            for j in 0..4 {
                let d = out.rotation(f, j).dot(out.rotation(f - 1, j)).abs();
                assert!(d > 0.99, "frame {f} joint {j}: {d}");
            }
        }
        // Close to slerp halfway between keys.
        for j in 0..4 {
            let want = rotation::slerp(m.rotation(10, j), m.rotation(20, j), 0.5);
            assert!(out.rotation(15, j).dot(want).abs() > 0.995);
        }
        // Known everywhere: the input itself.
        let all = vec![true; 31];
        let full = keyed(31, &all, 0.0);
        assert_eq!(bezier_motion(&full, &all).unwrap(), full);
    }
}
