//! The registry of classical baselines and their task coverage.

#![allow(clippy::needless_range_loop)]

mod baselines {
    use std::collections::HashSet;
    use std::sync::Arc;

    use glam::{Quat, Vec3};
    use phasemp_eval::baselines::{all, by_name};
    use phasemp_eval::error::EvalError;
    use phasemp_eval::task::{Observation, TaskKind};
    use phasemp_motion::{Joint, Motion, Skeleton};

    fn motion(frames: usize) -> Motion {
        let sk = Arc::new(
            Skeleton::new(vec![
                Joint {
                    name: "Hips".into(),
                    parent: None,
                    offset: Vec3::ZERO,
                    channels: vec![],
                    end_site: None,
                },
                Joint {
                    name: "Spine".into(),
                    parent: Some(0),
                    offset: Vec3::Y * 0.2,
                    channels: vec![],
                    end_site: None,
                },
            ])
            .unwrap(),
        );
        let t = (0..frames * 2)
            .map(|i| {
                if i % 2 == 0 {
                    Vec3::new(i as f32 * 0.01, 1.0, 0.0)
                } else {
                    Vec3::Y * 0.2
                }
            })
            .collect();
        let r = (0..frames * 2)
            .map(|i| Quat::from_rotation_y(i as f32 * 0.01))
            .collect();
        Motion::new(sk, 30.0, t, r).unwrap()
    }

    #[test]
    fn registry_lists_every_baseline_once() {
        let names: Vec<String> = all().iter().map(|m| m.name().to_string()).collect();
        let want = [
            "zerovel",
            "interp",
            "bezier",
            "noisy",
            "butterworth",
            "savgol",
            "linear",
        ];
        assert_eq!(names.len(), want.len());
        assert_eq!(names.iter().collect::<HashSet<_>>().len(), names.len());
        for w in want {
            assert!(names.iter().any(|n| n == w), "{w} missing");
            assert_eq!(by_name(w).unwrap().name(), w);
        }
        assert!(by_name("phasemp").is_none());
    }

    #[test]
    fn baselines_run_the_tasks_of_benchmarks_md() {
        use TaskKind::*;
        let expect: [(&str, &[TaskKind]); 7] = [
            ("zerovel", &[Transition, Keys]),
            ("interp", &[Transition, Keys]),
            ("bezier", &[Transition, Keys]),
            ("noisy", &[Denoise]),
            ("butterworth", &[Denoise]),
            ("savgol", &[Denoise]),
            ("linear", &[Occlusion]),
        ];
        for (name, tasks) in expect {
            let m = by_name(name).unwrap();
            for t in TaskKind::ALL {
                assert_eq!(m.supports(t), tasks.contains(&t), "{name} on {}", t.name());
            }
        }
    }

    #[test]
    fn predict_checks_task_and_observation() {
        let m = motion(20);
        let known: Vec<bool> = (0..20).map(|f| f < 10 || f == 15).collect();
        let poses = Observation::Poses {
            motion: m.clone(),
            known,
        };
        let noisy = Observation::Noisy { motion: m.clone() };
        for name in ["zerovel", "interp", "bezier"] {
            let b = by_name(name).unwrap();
            let p = b.predict(TaskKind::Transition, &poses).unwrap();
            assert_eq!(p.positions.len(), 40);
            assert!(p.motion.is_some());
            assert!(matches!(
                b.predict(TaskKind::Denoise, &noisy),
                Err(EvalError::Unsupported { .. })
            ));
            assert!(matches!(
                b.predict(TaskKind::Keys, &noisy),
                Err(EvalError::Invalid(_))
            ));
        }
        for name in ["noisy", "butterworth", "savgol"] {
            let b = by_name(name).unwrap();
            let p = b.predict(TaskKind::Denoise, &noisy).unwrap();
            assert_eq!(p.positions.len(), 40);
            assert!(matches!(
                b.predict(TaskKind::Keys, &poses),
                Err(EvalError::Unsupported { .. })
            ));
            assert!(matches!(
                b.predict(TaskKind::Denoise, &poses),
                Err(EvalError::Invalid(_))
            ));
        }
        assert!(by_name("linear")
            .unwrap()
            .predict(TaskKind::Occlusion, &poses)
            .is_err());
    }
}
