//! Occlusion baseline: `linear`.

#![allow(clippy::needless_range_loop)]

mod baselines {
    use std::sync::Arc;

    use glam::{Quat, Vec3};
    use phasemp_eval::baselines::{linear_fill, linear_positions, Linear};
    use phasemp_eval::task::{Method, Observation, TaskKind};
    use phasemp_motion::{Joint, Skeleton};

    fn humanoid() -> Arc<Skeleton> {
        let j = |name: &str, parent, offset| Joint {
            name: name.into(),
            parent,
            offset,
            channels: vec![],
            end_site: None,
        };
        // Bandai-like: bones along ±X in the rest pose.
        Arc::new(
            Skeleton::new(vec![
                j("Hips", None, Vec3::ZERO),
                j("Spine", Some(0), Vec3::new(0.25, 0.0, 0.0)),
                j("Shoulder_L", Some(1), Vec3::new(0.2, 0.0, 0.05)),
                j("Shoulder_R", Some(1), Vec3::new(0.2, 0.0, -0.05)),
                j("Hand_L", Some(2), Vec3::new(0.5, 0.0, 0.0)),
                j("Hand_R", Some(3), Vec3::new(-0.5, 0.0, 0.0)),
                j("UpperLeg_L", Some(0), Vec3::new(-0.03, -0.09, 0.0)),
                j("LowerLeg_L", Some(6), Vec3::new(0.4, 0.0, 0.0)),
                j("Foot_L", Some(7), Vec3::new(0.4, 0.0, 0.0)),
                j("Toes_L", Some(8), Vec3::new(0.12, 0.0, 0.0)),
                j("UpperLeg_R", Some(0), Vec3::new(-0.03, 0.09, 0.0)),
                j("LowerLeg_R", Some(10), Vec3::new(-0.4, 0.0, 0.0)),
                j("Foot_R", Some(11), Vec3::new(-0.4, 0.0, 0.0)),
                j("Toes_R", Some(12), Vec3::new(-0.12, 0.0, 0.0)),
            ])
            .unwrap(),
        )
    }

    #[test]
    fn linear_fills_a_gap_linearly_and_holds_the_ends() {
        let joints = 2;
        let frames = 10;
        let pos: Vec<Vec3> = (0..frames * joints)
            .map(|i| {
                Vec3::new(
                    (i / joints) as f32,
                    (i % joints) as f32,
                    ((i / joints) as f32).powi(2),
                )
            })
            .collect();
        let mut vis = vec![true; frames * joints];
        for f in 3..7 {
            vis[f * joints + 1] = false; // joint 1 missing on frames 3..=6
        }
        for f in [0, 1, 9] {
            vis[f * joints] = false; // joint 0 missing at the ends
        }
        let out = linear_fill(&pos, &vis, joints);
        for f in 0..frames {
            let (a, b) = (pos[2 * joints + 1], pos[7 * joints + 1]);
            if (3..7).contains(&f) {
                let t = (f - 2) as f32 / 5.0;
                assert!(
                    (out[f * joints + 1] - (a + (b - a) * t)).length() < 1e-6,
                    "frame {f}"
                );
            } else {
                assert_eq!(out[f * joints + 1], pos[f * joints + 1]);
            }
        }
        assert_eq!(out[0], pos[2 * joints]);
        assert_eq!(out[joints], pos[2 * joints]);
        assert_eq!(out[9 * joints], pos[8 * joints]);
    }

    /// Seen joints of a standing body at `hips` turned by `yaw` about +Y
    /// (at yaw 0 it faces +Z, its left is +X).
    fn torso(sk: &Skeleton, hips: Vec3, yaw: f32) -> Vec<Vec3> {
        let q = Quat::from_rotation_y(yaw);
        let local = [
            Vec3::ZERO,
            Vec3::new(0.0, 0.25, 0.0),
            Vec3::new(0.2, 0.45, 0.0),
            Vec3::new(-0.2, 0.45, 0.0),
            Vec3::new(0.25, -0.05, 0.1),
            Vec3::new(-0.25, -0.05, 0.1),
        ];
        let mut out = vec![Vec3::splat(f32::NAN); sk.len()];
        for (i, p) in local.iter().enumerate() {
            out[i] = hips + q * *p;
        }
        out
    }

    #[test]
    fn never_seen_legs_stand_under_the_hips() {
        let sk = humanoid();
        let n = sk.len();
        for yaw in [0.0f32, std::f32::consts::FRAC_PI_2, 2.5] {
            let hips = Vec3::new(0.3, 0.95, -1.0);
            let mut pos = torso(&sk, hips, yaw);
            // The observation carries something at the hidden joints; it must be ignored.
            for p in pos.iter_mut().skip(6) {
                *p = Vec3::new(9.0, 9.0, 9.0);
            }
            let vis: Vec<bool> = (0..n).map(|j| j < 6).collect();
            let out = linear_positions(&sk, &pos, &vis).unwrap();
            let left = Quat::from_rotation_y(yaw) * Vec3::X;
            let forward = Quat::from_rotation_y(yaw) * Vec3::Z;
            let hip = (Vec3::new(-0.03, -0.09, 0.0)).length();
            let close = |a: Vec3, b: Vec3| (a - b).length() < 1e-5;
            assert!(close(out[6], hips + left * hip), "yaw {yaw}: {}", out[6]);
            assert!(close(out[10], hips - left * hip));
            for (upper, side) in [(6usize, 1.0f32), (10, -1.0)] {
                let knee = out[upper] - Vec3::Y * 0.4;
                let ankle = knee - Vec3::Y * 0.4;
                assert!(close(out[upper + 1], knee));
                assert!(close(out[upper + 2], ankle));
                assert!(close(out[upper + 3], ankle + forward * 0.12));
                assert!((out[upper] - hips).dot(left) * side > 0.0);
            }
            for j in 0..6 {
                assert_eq!(out[j], pos[j]);
            }
        }
    }

    #[test]
    fn linear_method_answers_positions() {
        let sk = humanoid();
        let n = sk.len();
        let frames = 4;
        let mut pos = Vec::new();
        for f in 0..frames {
            pos.extend(
                torso(&sk, Vec3::new(0.1 * f as f32, 0.9, 0.0), 0.0)
                    .into_iter()
                    .map(|p| if p.is_nan() { Vec3::ZERO } else { p }),
            );
        }
        let mut vis: Vec<bool> = (0..frames * n).map(|i| i % n < 6).collect();
        vis[2 * n] = false; // Hips missing on frame 2
        let obs = Observation::Positions {
            skeleton: sk.clone(),
            fps: 30.0,
            positions: pos.clone(),
            visible: vis,
        };
        let p = Linear.predict(TaskKind::Occlusion, &obs).unwrap();
        assert!(p.motion.is_none());
        assert_eq!(p.positions.len(), frames * n);
        assert!((p.positions[2 * n] - Vec3::new(0.2, 0.9, 0.0)).length() < 1e-6);
        assert!(p.positions.iter().all(|v| v.is_finite()));
        assert!(Linear.predict(TaskKind::Denoise, &obs).is_err());
        assert!(linear_positions(&sk, &pos[..n + 1], &vec![true; n + 1]).is_err());
    }
}
