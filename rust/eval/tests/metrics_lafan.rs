//! L2P, L2Q and NPSS (LaFAN1's metrics) on hand-computed cases.

use glam::{Quat, Vec3};
use phasemp_eval::metrics::*;
use rand::{Rng, SeedableRng};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn position_stats_mean_and_population_std() {
    // One joint; x over all frames of both windows: 1, 3, 5 → mean 3,
    // population std sqrt(8/3). y constant 2 → std 0. z: 0, 0, 6 → mean 2,
    // std sqrt((4 + 4 + 16) / 3) = sqrt(8).
    let w1 = [Vec3::new(1.0, 2.0, 0.0), Vec3::new(3.0, 2.0, 0.0)];
    let w2 = [Vec3::new(5.0, 2.0, 6.0)];
    let s = PositionStats::from_windows(1, [&w1[..], &w2[..]]).unwrap();
    assert!((s.mean[0] - Vec3::new(3.0, 2.0, 2.0)).length() < 1e-6);
    assert!((s.std[0] - Vec3::new((8.0f32 / 3.0).sqrt(), 0.0, 8.0f32.sqrt())).length() < 1e-5);
    // Merging two builders equals one builder.
    let mut a = PositionStatsBuilder::new(1);
    a.add(&w1).unwrap();
    let mut b = PositionStatsBuilder::new(1);
    b.add(&w2).unwrap();
    a.merge(&b).unwrap();
    assert_eq!(a.frames(), 3);
    assert_eq!(a.finish().unwrap(), s);
    // Cacheable as JSON.
    let json = serde_json::to_string(&s).unwrap();
    let back: PositionStats = serde_json::from_str(&json).unwrap();
    assert_eq!(back, s);
    // Wrong shape.
    assert!(PositionStatsBuilder::new(2).add(&w2).is_err());
}

#[test]
fn l2p_hand_computed() {
    // Two joints. Joint 0 std (0.1, 0.2, 0.5), joint 1 std 1. Frame 0: joint 0
    // off by (0.03, 0.08, 0) → standardised (0.3, 0.4, 0), squared 0.25; joint 1
    // off by 1.2 in z → 1.44. Norm sqrt(1.69) = 1.3. Frame 1: exact → 0.
    let stats = PositionStats {
        mean: vec![Vec3::new(5.0, -1.0, 2.0), Vec3::ZERO],
        std: vec![Vec3::new(0.1, 0.2, 0.5), Vec3::ONE],
    };
    let gt = vec![Vec3::new(1.0, 1.0, 1.0), Vec3::ZERO, Vec3::ONE, Vec3::ONE];
    let pred = vec![
        Vec3::new(1.03, 1.08, 1.0),
        Vec3::new(0.0, 0.0, 1.2),
        Vec3::ONE,
        Vec3::ONE,
    ];
    let l = l2p(&pred, &gt, &stats, None).unwrap();
    assert_eq!(l.count, 2);
    assert!(close(l.value().unwrap(), 0.65, 1e-5), "{l:?}");
    let l = l2p(&pred, &gt, &stats, Some(&[true, false])).unwrap();
    assert!(close(l.value().unwrap(), 1.3, 1e-5));
}

#[test]
fn l2q_hand_computed_and_sign_invariant() {
    // Joint 0: 60° about Z against identity: |(0, 0, sin 30°, cos 30°) − (0, 0, 0, 1)|²
    // = sin² 30° + (1 − cos 30°)² = 2 − 2 cos 30°. Joint 1: −identity, the same
    // rotation as the ground truth → 0 after the sign choice.
    let gt = vec![Quat::IDENTITY, Quat::IDENTITY];
    let pred = vec![Quat::from_rotation_z(60f32.to_radians()), -Quat::IDENTITY];
    let expect = (2.0 - 2.0 * 30f64.to_radians().cos()).sqrt(); // 0.517638
    let l = l2q(&pred, &gt, 2, None).unwrap();
    assert_eq!(l.count, 1);
    assert!(close(l.value().unwrap(), expect, 1e-5), "{l:?}");
    // Flipping any sign, predicted or ground truth, changes nothing.
    let flipped = vec![-pred[0], pred[1]];
    assert!(close(
        l2q(&flipped, &gt, 2, None).unwrap().value().unwrap(),
        expect,
        1e-5
    ));
    let gt_flipped = vec![-gt[0], gt[1]];
    assert!(close(
        l2q(&pred, &gt_flipped, 2, None).unwrap().value().unwrap(),
        expect,
        1e-5
    ));
}

/// A smooth random global-rotation sequence `[frames * joints]`.
fn smooth_quats(rng: &mut impl Rng, frames: usize, joints: usize, wobble: f32) -> Vec<Quat> {
    let base: Vec<Quat> = (0..joints)
        .map(|_| {
            Quat::from_scaled_axis(Vec3::new(
                rng.random_range(-1.5..1.5),
                rng.random_range(-1.5..1.5),
                rng.random_range(-1.5..1.5),
            ))
        })
        .collect();
    let freq: Vec<f32> = (0..joints).map(|_| rng.random_range(0.05..0.4)).collect();
    let mut out = Vec::new();
    for t in 0..frames {
        for j in 0..joints {
            let a = wobble * (freq[j] * t as f32).sin();
            out.push(base[j] * Quat::from_rotation_x(a) * Quat::from_rotation_y(0.5 * a));
        }
    }
    out
}

#[test]
fn npss_identical_is_zero_different_is_positive() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let gt = smooth_quats(&mut rng, 40, 5, 0.6);
    assert!(npss(&gt, &gt, 5, None).unwrap().unwrap().abs() < 1e-9);
    let other = smooth_quats(&mut rng, 40, 5, 0.6);
    assert!(npss(&other, &gt, 5, None).unwrap().unwrap() > 1e-3);
}

#[test]
fn npss_ignores_quaternion_signs() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
    let gt = smooth_quats(&mut rng, 30, 4, 0.5);
    let pred = smooth_quats(&mut rng, 30, 4, 0.3);
    let base = npss(&pred, &gt, 4, None).unwrap().unwrap();
    let flip = |q: &[Quat], rng: &mut rand_chacha::ChaCha8Rng| -> Vec<Quat> {
        q.iter()
            .map(|q| if rng.random::<bool>() { -*q } else { *q })
            .collect()
    };
    let pred_f = flip(&pred, &mut rng);
    let gt_f = flip(&gt, &mut rng);
    assert!(close(
        npss(&pred_f, &gt, 4, None).unwrap().unwrap(),
        base,
        1e-9
    ));
    assert!(close(
        npss(&pred_f, &gt_f, 4, None).unwrap().unwrap(),
        base,
        1e-9
    ));
}

/// Reference NPSS for one joint and T = 4, written out by hand: the real part of
/// a 4-point DFT is Re X0 = x0+x1+x2+x3, Re X1 = Re X3 = x0 − x2,
/// Re X2 = x0 − x1 + x2 − x3.
fn npss_reference_t4(pred: [[f64; 4]; 4], gt: [[f64; 4]; 4]) -> f64 {
    let spectrum = |x: [f64; 4]| {
        let re = [
            x[0] + x[1] + x[2] + x[3],
            x[0] - x[2],
            x[0] - x[1] + x[2] - x[3],
            x[0] - x[2],
        ];
        re.map(|r| r * r)
    };
    let (mut num, mut den) = (0.0, 0.0);
    for c in 0..4 {
        let xg = [gt[0][c], gt[1][c], gt[2][c], gt[3][c]];
        let xp = [pred[0][c], pred[1][c], pred[2][c], pred[3][c]];
        let (pg, pp) = (spectrum(xg), spectrum(xp));
        let (tg, tp): (f64, f64) = (pg.iter().sum(), pp.iter().sum());
        if tg == 0.0 {
            continue;
        }
        let (mut cg, mut cp, mut emd) = (0.0, 0.0, 0.0);
        for k in 0..4 {
            cg += pg[k] / tg;
            cp += pp[k] / tp;
            emd += (cp - cg).abs();
        }
        num += tg * emd;
        den += tg;
    }
    num / den
}

#[test]
fn npss_matches_hand_written_four_point_dft() {
    // One joint, 4 frames; signs already continuous and agreeing.
    let gt_q: Vec<Quat> = [0.0f32, 0.3, 0.9, 0.4]
        .iter()
        .map(|a| Quat::from_rotation_x(*a) * Quat::from_rotation_y(0.5 * a))
        .collect();
    let pred_q: Vec<Quat> = [0.1f32, 0.2, 0.5, 0.7]
        .iter()
        .map(|a| Quat::from_rotation_y(*a) * Quat::from_rotation_z(0.3 - a))
        .collect();
    let arr = |q: &[Quat]| -> [[f64; 4]; 4] {
        let mut o = [[0.0; 4]; 4];
        for (t, q) in q.iter().enumerate() {
            o[t] = q.to_array().map(|v| v as f64);
        }
        o
    };
    let expect = npss_reference_t4(arr(&pred_q), arr(&gt_q));
    let got = npss(&pred_q, &gt_q, 1, None).unwrap().unwrap();
    assert!(expect > 1e-3);
    assert!(close(got, expect, 1e-9), "{got} vs {expect}");
}

#[test]
fn npss_batch_is_power_weighted_over_all_windows() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(13);
    let gts: Vec<Vec<Quat>> = (0..3).map(|_| smooth_quats(&mut rng, 20, 3, 0.7)).collect();
    let preds: Vec<Vec<Quat>> = (0..3).map(|_| smooth_quats(&mut rng, 20, 3, 0.7)).collect();
    let mut all = Npss::new();
    let mut parts = Vec::new();
    for (p, g) in preds.iter().zip(&gts) {
        all.add(p, g, 3, None).unwrap();
        let mut one = Npss::new();
        one.add(p, g, 3, None).unwrap();
        parts.push(one);
    }
    assert_eq!(all.windows, 3);
    // Merging per-window accumulators gives the batch value, which is the
    // power-weighted (not plain) mean of the per-window values.
    let mut merged = Npss::new();
    for p in &parts {
        merged.merge(p);
    }
    assert!(close(merged.value().unwrap(), all.value().unwrap(), 1e-12));
    let weighted: f64 = parts
        .iter()
        .map(|p| p.value().unwrap() * p.power)
        .sum::<f64>()
        / parts.iter().map(|p| p.power).sum::<f64>();
    assert!(close(all.value().unwrap(), weighted, 1e-12));
}

#[test]
fn npss_frame_mask_selects_the_series() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(14);
    let gt = smooth_quats(&mut rng, 30, 2, 0.5);
    let pred = smooth_quats(&mut rng, 30, 2, 0.5);
    let mask: Vec<bool> = (0..30).map(|f| (10..25).contains(&f)).collect();
    let masked = npss(&pred, &gt, 2, Some(&mask)).unwrap().unwrap();
    let sliced = npss(&pred[20..50], &gt[20..50], 2, None).unwrap().unwrap();
    assert!(close(masked, sliced, 1e-12));
    assert!(npss(&pred, &gt, 2, Some(&[false; 30])).is_err());
}
