//! Denoising baselines: `noisy`, `butterworth`, `savgol`.

#![allow(clippy::needless_range_loop)]

mod baselines {
    use std::f64::consts::PI;
    use std::sync::Arc;

    use glam::{Quat, Vec3};
    use phasemp_eval::baselines::{
        butterworth, butterworth_motion, butterworth_sections, filtfilt, noisy_motion,
        savgol_coefficients, savgol_filter, savgol_motion, savgol_projection,
    };
    use phasemp_motion::{Joint, Motion, Skeleton};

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
                j("Head", Some(1), Vec3::new(0.0, 0.3, 0.0)),
            ])
            .unwrap(),
        )
    }

    fn sine(freq: f64, frames: usize) -> Vec<f64> {
        (0..frames)
            .map(|f| (2.0 * PI * freq * f as f64 / 30.0).sin())
            .collect()
    }

    /// Coefficients of the product of the sections' numerators / denominators.
    fn transfer(sections: &[biquad::Coefficients<f64>]) -> (Vec<f64>, Vec<f64>) {
        let mul = |p: &[f64], q: &[f64]| {
            let mut r = vec![0.0; p.len() + q.len() - 1];
            for (i, a) in p.iter().enumerate() {
                for (j, b) in q.iter().enumerate() {
                    r[i + j] += a * b;
                }
            }
            r
        };
        let (mut b, mut a) = (vec![1.0], vec![1.0]);
        for c in sections {
            b = mul(&b, &[c.b0, c.b1, c.b2]);
            a = mul(&a, &[1.0, c.a1, c.a2]);
        }
        (b, a)
    }

    #[test]
    fn butterworth_sections_equal_scipy_butter() {
        // scipy.signal.butter(4, 3, fs=30) (normalised cutoff 0.2).
        let b_ref = [
            0.004824343357716232,
            0.019297373430864927,
            0.02894606014629739,
            0.019297373430864927,
            0.004824343357716232,
        ];
        let a_ref = [
            1.0,
            -2.3695130071820376,
            2.31398841441588,
            -1.0546654058785676,
            0.18737949236818494,
        ];
        let s = butterworth_sections(4, 3.0, 30.0).unwrap();
        assert_eq!(s.len(), 2);
        let (b, a) = transfer(&s);
        for (x, y) in b.iter().zip(b_ref) {
            assert!((x - y).abs() < 1e-9, "b {b:?}");
        }
        for (x, y) in a.iter().zip(a_ref) {
            assert!((x - y).abs() < 1e-9, "a {a:?}");
        }
    }

    #[test]
    fn butterworth_magnitude_is_maximally_flat_for_any_order() {
        // Digital Butterworth by the pre-warped bilinear transform:
        // |H|² = 1 / (1 + (tan(πf/fs) / tan(πfc/fs))^(2N)).
        for order in [1usize, 2, 3, 4, 6] {
            let s = butterworth_sections(order, 3.0, 30.0).unwrap();
            let (b, a) = transfer(&s);
            for f in [0.5, 1.0, 3.0, 5.0, 8.0, 12.0] {
                let w = 2.0 * PI * f / 30.0;
                let eval = |p: &[f64]| {
                    let (mut re, mut im) = (0.0, 0.0);
                    for (k, c) in p.iter().enumerate() {
                        re += c * (w * k as f64).cos();
                        im -= c * (w * k as f64).sin();
                    }
                    re * re + im * im
                };
                let h2 = eval(&b) / eval(&a);
                let r = ((PI * f / 30.0).tan() / (PI * 3.0 / 30.0).tan()).powi(2 * order as i32);
                let want = 1.0 / (1.0 + r);
                assert!(
                    (h2 - want).abs() < 1e-9,
                    "order {order}, {f} Hz: {h2} vs {want}"
                );
            }
        }
    }

    #[test]
    fn butterworth_removes_a_sine_above_the_cutoff() {
        let s = butterworth_sections(4, 3.0, 30.0).unwrap();
        let x = sine(8.0, 300);
        let y = filtfilt(&s, &x);
        let peak = y[30..270].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(peak < 0.02, "8 Hz amplitude after filtering: {peak}");
    }

    #[test]
    fn butterworth_keeps_a_sine_below_the_cutoff_without_phase_lag() {
        let s = butterworth_sections(4, 3.0, 30.0).unwrap();
        let x = sine(1.0, 300);
        let y = filtfilt(&s, &x);
        // Within 2% of the input at every interior frame: amplitude kept and no
        // lag (one frame of lag at 1 Hz would already differ by 0.2).
        let err = (30..270).map(|f| (y[f] - x[f]).abs()).fold(0.0, f64::max);
        assert!(err < 0.02, "1 Hz: largest deviation {err}");
        // The cross-correlation peaks at lag 0.
        let corr = |lag: isize| {
            (40..260)
                .map(|f| y[f] * x[(f as isize + lag) as usize])
                .sum::<f64>()
        };
        assert!(corr(0) > corr(1) && corr(0) > corr(-1));
    }

    #[test]
    fn butterworth_passes_a_constant_unchanged_at_the_edges_too() {
        let s = butterworth_sections(4, 3.0, 30.0).unwrap();
        let x = vec![2.5; 40];
        let y = filtfilt(&s, &x);
        assert!(y.iter().all(|v| (v - 2.5).abs() < 1e-9), "{y:?}");
        // Short signals (shorter than scipy's padlen of 15) still work.
        let y = filtfilt(&s, &[1.0, 2.0, 3.0]);
        assert_eq!(y.len(), 3);
        assert!(y.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn butterworth_rejects_bad_parameters() {
        assert!(butterworth_sections(0, 3.0, 30.0).is_err());
        assert!(butterworth_sections(4, 15.0, 30.0).is_err());
        assert!(butterworth_sections(4, -1.0, 30.0).is_err());
        assert_eq!(butterworth::DEFAULT_ORDER, 4);
        assert_eq!(butterworth::DEFAULT_CUTOFF_HZ, 3.0);
    }

    fn motion_with(
        frames: usize,
        rot: impl Fn(usize, usize) -> Quat,
        root: impl Fn(usize) -> Vec3,
    ) -> Motion {
        let sk = skeleton();
        let n = sk.len();
        let rest = sk.rest_translations();
        let mut t = Vec::new();
        let mut r = Vec::new();
        for f in 0..frames {
            for j in 0..n {
                t.push(if j == 0 { root(f) } else { rest[j] });
                r.push(rot(f, j));
            }
        }
        Motion::new(sk, 30.0, t, r).unwrap()
    }

    #[test]
    fn butterworth_motion_uses_continuous_quaternions_and_keeps_offsets() {
        // The same slowly turning rotation stored with alternating signs.
        let m = motion_with(
            60,
            |f, j| {
                let q = Quat::from_rotation_y(0.02 * f as f32 + j as f32 * 0.3);
                if f % 2 == 1 {
                    -q
                } else {
                    q
                }
            },
            |f| Vec3::new(0.01 * f as f32, 1.0, 0.0),
        );
        let out = butterworth_motion(&m, 3.0, 4).unwrap();
        for f in 0..60 {
            for j in 0..3 {
                let q = out.rotation(f, j);
                assert!((q.length() - 1.0).abs() < 1e-5);
                assert!(
                    q.dot(m.rotation(f, j)).abs() > 1.0 - 1e-5,
                    "frame {f} joint {j}"
                );
            }
            // A linear root path stays put in the interior.
            if (15..45).contains(&f) {
                assert!((out.translation(f, 0) - m.translation(f, 0)).length() < 1e-4);
            }
            assert_eq!(out.translation(f, 1), m.translation(f, 1));
            assert_eq!(out.translation(f, 2), m.translation(f, 2));
        }
    }

    #[test]
    fn denoisers_reduce_jitter() {
        // A smooth root path plus deterministic alternating noise (15 Hz).
        let m = motion_with(
            90,
            |f, _| {
                Quat::from_rotation_x(
                    0.3 * (f as f32 * 0.1).sin() + if f % 2 == 0 { 0.05 } else { -0.05 },
                )
            },
            |f| {
                Vec3::new(
                    (f as f32 * 0.05).sin(),
                    1.0 + if f % 2 == 0 { 0.01 } else { -0.01 },
                    0.0,
                )
            },
        );
        let clean_root = |f: usize| Vec3::new((f as f32 * 0.05).sin(), 1.0, 0.0);
        let err = |x: &Motion| {
            (10..80)
                .map(|f| (x.translation(f, 0) - clean_root(f)).length())
                .sum::<f32>()
                / 70.0
        };
        let e_noisy = err(&noisy_motion(&m));
        let e_bw = err(&butterworth_motion(&m, 3.0, 4).unwrap());
        let e_sg = err(&savgol_motion(&m, 9, 3).unwrap());
        assert!(e_noisy > 0.009);
        assert!(
            e_bw < 0.1 * e_noisy,
            "butterworth {e_bw} vs noisy {e_noisy}"
        );
        assert!(e_sg < 0.5 * e_noisy, "savgol {e_sg} vs noisy {e_noisy}");
    }

    #[test]
    fn noisy_is_the_input() {
        let m = motion_with(
            5,
            |f, j| Quat::from_rotation_z((f + j) as f32),
            |f| Vec3::splat(f as f32),
        );
        assert_eq!(noisy_motion(&m), m);
    }

    #[test]
    fn savgol_has_the_classic_coefficients() {
        let c = savgol_coefficients(9, 3).unwrap();
        let want = [-21.0, 14.0, 39.0, 54.0, 59.0, 54.0, 39.0, 14.0, -21.0];
        assert_eq!(c.len(), 9);
        for (x, w) in c.iter().zip(want) {
            assert!((x - w / 231.0).abs() < 1e-12, "{c:?}");
        }
        let c = savgol_coefficients(5, 2).unwrap();
        for (x, w) in c.iter().zip([-3.0, 12.0, 17.0, 12.0, -3.0]) {
            assert!((x - w / 35.0).abs() < 1e-12, "{c:?}");
        }
        // Rows of the hat matrix sum to one (constants are reproduced).
        let h = savgol_projection(11, 4).unwrap();
        for r in 0..11 {
            assert!((h.row(r).sum() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn savgol_reproduces_a_cubic_exactly_including_the_edges() {
        let p = |x: f64| 0.3 - 1.2 * x + 0.05 * x * x - 0.002 * x * x * x;
        let x: Vec<f64> = (0..40).map(|f| p(f as f64)).collect();
        let y = savgol_filter(&x, 9, 3).unwrap();
        for f in 0..40 {
            assert!(
                (y[f] - x[f]).abs() < 1e-9 * (1.0 + x[f].abs()),
                "frame {f}: {} vs {}",
                y[f],
                x[f]
            );
        }
        // A shorter signal than the window: window 7 (order 3) still reproduces it.
        let y = savgol_filter(&x[..8], 9, 3).unwrap();
        for f in 0..8 {
            assert!((y[f] - x[f]).abs() < 1e-9);
        }
    }

    #[test]
    fn savgol_smooths_and_rejects_bad_parameters() {
        // Alternating noise on a line is damped in the interior.
        let x: Vec<f64> = (0..30)
            .map(|f| f as f64 + if f % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let y = savgol_filter(&x, 9, 3).unwrap();
        for f in 4..26 {
            assert!((y[f] - f as f64).abs() < 0.2, "frame {f}: {}", y[f]);
        }
        assert!(savgol_filter(&x, 8, 3).is_err());
        assert!(savgol_filter(&x, 5, 5).is_err());
        assert!(savgol_coefficients(0, 0).is_err());
    }
}
