//! The tasks end to end with the shipped models, on the bundled Bandai
//! sample clip: keys come back exactly, outputs are finite, stage 3 lowers
//! its energy, and bad input gives typed errors.

use std::path::Path;

use glam::Vec3;
use phasemp_eval::corruption::{jitter, window_rng};
use phasemp_fit::{
    denoise, inbetween, CancelToken, Control, DenoiseConfig, FitError, InbetweenConfig, Models,
};
use phasemp_motion::bvh::{self, ReadOptions};
use phasemp_motion::retarget::to_canonical;
use phasemp_motion::Motion;
use phasemp_prior::embedded::Shipped;

fn sample(frames: usize) -> Motion {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../samples/bandai/dataset-1_walk_proud_001.bvh.gz");
    let raw = bvh::read_file(&path, &ReadOptions { scale: 0.01 }).unwrap();
    to_canonical(&raw).unwrap().slice(30, 30 + frames).unwrap()
}

fn mean_joint_error(a: &Motion, b: &Motion) -> f32 {
    let (pa, pb) = (a.global_positions(), b.global_positions());
    pa.iter()
        .zip(&pb)
        .map(|(x, y)| (*x - *y).length())
        .sum::<f32>()
        / pa.len() as f32
}

/// A short schedule keeps the test fast; the real one is tested by the benchmarks.
fn quick_inbetween() -> InbetweenConfig {
    let mut c = InbetweenConfig::default();
    c.stage3.schedule.warm_iterations = 5;
    c.stage3.schedule.latent_iterations = 8;
    c.stage3.schedule.joint_iterations = 5;
    c
}

#[test]
fn inbetweening_keeps_the_keys_exactly_and_stays_finite() {
    let models = Models::embedded(Shipped::Phase).unwrap();
    let motion = sample(46);
    let keys = [0, 15, 30, 45];
    let mut ticks = 0;
    let mut progress = |_: usize, _: usize| ticks += 1;
    let out = inbetween(
        &models,
        &motion,
        &keys,
        &quick_inbetween(),
        &mut Control {
            cancel: None,
            progress: Some(&mut progress),
        },
    )
    .unwrap();
    assert!(ticks > 10);
    let n = motion.joints();
    for &k in &keys {
        assert_eq!(
            &out.motion.rotations[k * n..(k + 1) * n],
            &motion.rotations[k * n..(k + 1) * n]
        );
        assert_eq!(
            &out.motion.translations[k * n..(k + 1) * n],
            &motion.translations[k * n..(k + 1) * n]
        );
    }
    assert!(out.motion.global_positions().iter().all(|p| p.is_finite()));
    assert!(out.contacts.iter().all(|c| (0.0..=1.0).contains(c)));
    for c in &out.clips {
        assert!(c.best.total() <= c.initial.total(), "{c:?}");
    }
    // The in-between frames are a walk near the real one, not the rest pose.
    let err = mean_joint_error(&out.motion, &motion);
    assert!(err < 0.15, "mean joint error {err} m");
}

#[test]
fn denoising_lowers_the_energy_and_stays_finite() {
    // How close it gets to the clean motion is measured by `phasemp eval
    // denoise` (README), not here.
    let models = Models::embedded(Shipped::Phase).unwrap();
    let clean = sample(40);
    let noisy = jitter(&clean, &mut window_rng(0, 0));
    let mut c = DenoiseConfig::default();
    c.stage3.schedule.warm_iterations = 5;
    c.stage3.schedule.latent_iterations = 10;
    c.stage3.schedule.joint_iterations = 5;
    let out = denoise(&models, &noisy, &c, &mut Control::none()).unwrap();
    assert_eq!(out.motion.frames(), noisy.frames());
    assert!(out.motion.global_positions().iter().all(|p| p.is_finite()));
    for c in &out.clips {
        assert!(c.best.total() < c.initial.total(), "{c:?}");
    }
}

/// 92 frames: a 90-frame clip and a last one of one step, whose batch of
/// transitions has an empty half (this panicked in the kernels).
#[test]
fn denoising_a_motion_whose_last_clip_is_one_step_long() {
    let models = Models::embedded(Shipped::Phase).unwrap();
    let clean = sample(92);
    let noisy = jitter(&clean, &mut window_rng(0, 1));
    let mut c = DenoiseConfig::default();
    c.stage3.schedule.warm_iterations = 3;
    c.stage3.schedule.latent_iterations = 3;
    c.stage3.schedule.joint_iterations = 3;
    let out = denoise(&models, &noisy, &c, &mut Control::none()).unwrap();
    assert_eq!(
        out.clips.last().map(|c| c.frames),
        Some(2),
        "{:?}",
        out.clips
    );
    assert_eq!(out.motion.frames(), 92);
    let (before, after) = (
        mean_joint_error(&noisy, &clean),
        mean_joint_error(&out.motion, &clean),
    );
    assert!(
        after < before,
        "denoised {after} m from the clean motion, the noisy one {before} m"
    );
}

#[test]
fn bad_input_gives_typed_errors() {
    let models = Models::embedded(Shipped::NoPhase).unwrap();
    let motion = sample(31);
    let c = quick_inbetween();
    let run = |keys: &[usize], m: &Motion| inbetween(&models, m, keys, &c, &mut Control::none());
    assert!(matches!(run(&[0], &motion), Err(FitError::Input(_))));
    assert!(matches!(run(&[0, 31], &motion), Err(FitError::Input(_))));
    let mut broken = motion.clone();
    broken.translations[0] = Vec3::NAN;
    assert!(matches!(run(&[0, 30], &broken), Err(FitError::Input(_))));
    let cancel = CancelToken::new();
    cancel.cancel();
    let r = inbetween(
        &models,
        &motion,
        &[0, 30],
        &c,
        &mut Control {
            cancel: Some(&cancel),
            progress: None,
        },
    );
    assert!(matches!(r, Err(FitError::Cancelled)));
}

#[test]
fn lbfgs_shooting_lowers_the_energy_further_than_adam_in_as_many_evaluations() {
    use phasemp_fit::stage3::{Formulation, Optimiser};
    let models = Models::embedded(Shipped::Phase).unwrap();
    let motion = sample(46);
    let keys = [0, 15, 30, 45];
    let mut adam = quick_inbetween();
    adam.stage3.formulation = Formulation::Shooting;
    let evaluations = adam.stage3.schedule.iterations_per_clip();
    let mut lbfgs = adam.clone();
    lbfgs.stage3.optimiser = Optimiser::Lbfgs { evaluations };
    lbfgs.stage3.through_network = 1.0;
    let run = |c: &InbetweenConfig| inbetween(&models, &motion, &keys, c, &mut Control::none());
    let (a, b) = (run(&adam).unwrap(), run(&lbfgs).unwrap());
    assert_eq!(a.clips.len(), b.clips.len());
    for (x, y) in a.clips.iter().zip(&b.clips) {
        assert!(y.best.total() < y.initial.total(), "{y:?}");
        assert!(
            y.best.total() < x.best.total(),
            "L-BFGS {} against Adam {}",
            y.best.total(),
            x.best.total()
        );
    }
    // The same input gives the same output, bit for bit.
    assert_eq!(run(&lbfgs).unwrap().motion, b.motion);
}
