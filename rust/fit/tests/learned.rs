//! The learned fit end to end with the shipped networks, on the bundled
//! Bandai sample clip (an unseen style): fast mode beats the classical curve
//! against the capture with the keys exact, short motions complete, quality
//! mode's energy keeps a good start over a bad one, and the modes parse.

use std::path::Path;

use phasemp_eval::baselines::interp_motion;
use phasemp_fit::energy::Observations;
use phasemp_fit::learned::{self, quality, Mode, Start};
use phasemp_fit::tasks::inbetween::inbetween_from;
use phasemp_fit::tasks::{ObservedConfig, ObservedTask};
use phasemp_fit::{Control, FitError, InbetweenConfig, Models};
use phasemp_motion::bvh::{self, ReadOptions};
use phasemp_motion::retarget::to_canonical;
use phasemp_motion::Motion;
use phasemp_prior::embedded::Shipped;

fn sample(first: usize, frames: usize) -> Motion {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../samples/bandai/dataset-1_walk_proud_001.bvh.gz");
    let raw = bvh::read_file(&path, &ReadOptions { scale: 0.01 }).unwrap();
    to_canonical(&raw)
        .unwrap()
        .slice(first, first + frames)
        .unwrap()
}

fn mean_joint_error(a: &Motion, b: &Motion) -> f32 {
    let (pa, pb) = (a.global_positions(), b.global_positions());
    pa.iter()
        .zip(&pb)
        .map(|(x, y)| (*x - *y).length())
        .sum::<f32>()
        / pa.len() as f32
}

fn known(frames: usize, keys: &[usize]) -> Vec<bool> {
    (0..frames).map(|t| keys.contains(&t)).collect()
}

fn assert_keys_exact(out: &Motion, motion: &Motion, keys: &[usize]) {
    let n = motion.joints();
    for &k in keys {
        assert_eq!(
            &out.rotations[k * n..(k + 1) * n],
            &motion.rotations[k * n..(k + 1) * n]
        );
        assert_eq!(
            &out.translations[k * n..(k + 1) * n],
            &motion.translations[k * n..(k + 1) * n]
        );
    }
}

/// A short schedule keeps the test fast; the real one is measured by the benchmarks.
fn quick_inbetween() -> InbetweenConfig {
    let mut c = InbetweenConfig::default();
    c.stage3.schedule.warm_iterations = 5;
    c.stage3.schedule.latent_iterations = 8;
    c.stage3.schedule.joint_iterations = 5;
    c
}

#[test]
fn fast_inbetweening_is_closer_to_the_capture_than_interp_with_the_keys_exact() {
    let models = Models::embedded(Shipped::Phase).unwrap();
    let motion = sample(30, 121);
    let keys = [0, 30, 60, 90, 120];
    let out = learned::inbetween(
        &models,
        &models.network,
        &motion,
        &keys,
        Mode::Fast,
        &InbetweenConfig::default(),
        &mut Control::none(),
    )
    .unwrap();
    assert_eq!(out.start, Start::Network);
    assert!(out.clips.is_empty() && out.candidates.is_empty());
    assert_eq!(out.contacts.len(), motion.frames() * 2);
    assert_keys_exact(&out.motion, &motion, &keys);
    let curve = interp_motion(&motion, &known(121, &keys)).unwrap();
    let (learned, classical) = (
        mean_joint_error(&out.motion, &motion),
        mean_joint_error(&curve, &motion),
    );
    assert!(
        learned < 0.8 * classical,
        "network {learned} m, interp {classical} m"
    );
}

#[test]
fn a_motion_shorter_than_the_phase_window_completes() {
    let models = Models::embedded(Shipped::Phase).unwrap();
    let motion = sample(30, 46);
    let keys = [0, 15, 30, 45];
    let out = learned::inbetween(
        &models,
        &models.network,
        &motion,
        &keys,
        Mode::Fast,
        &InbetweenConfig::default(),
        &mut Control::none(),
    )
    .unwrap();
    assert_eq!(out.motion.frames(), 46);
    assert_keys_exact(&out.motion, &motion, &keys);
    assert!(mean_joint_error(&out.motion, &motion) < 0.1);
}

#[test]
fn quality_keeps_the_good_start_over_a_bad_one_by_energy() {
    let models = Models::embedded(Shipped::Phase).unwrap();
    let motion = sample(30, 61);
    let keys = [0, 30, 60];
    // The capture itself is the good start; the bad one holds the first key still.
    let good = motion.clone();
    let mut bad = motion.clone();
    let n = motion.joints();
    for t in 0..motion.frames() {
        for j in 0..n {
            bad.translations[t * n + j] = motion.translations[j];
            bad.rotations[t * n + j] = motion.rotations[j];
        }
    }
    let config = quick_inbetween();
    let out = quality::pick(
        vec![(Start::Classical, bad.clone()), (Start::Network, good)],
        &mut Control::none(),
        |start, c| inbetween_from(&models, &motion, &keys, start, None, &config, c),
    )
    .unwrap();
    assert_eq!(out.start, Start::Network, "{:?}", out.candidates);
    assert_eq!(out.candidates.len(), 2);
    assert!(out.candidates[1].energy < out.candidates[0].energy);
    assert_keys_exact(&out.motion, &motion, &keys);
    let from_bad = inbetween_from(
        &models,
        &motion,
        &keys,
        &bad,
        None,
        &config,
        &mut Control::none(),
    )
    .unwrap();
    assert!(
        mean_joint_error(&out.motion, &motion) < mean_joint_error(&from_bad.motion, &motion),
        "the kept result is the nearer one"
    );
}

#[test]
fn quality_inbetweening_reports_its_candidates_and_keeps_the_keys() {
    let models = Models::embedded(Shipped::Phase).unwrap();
    let motion = sample(30, 61);
    let keys = [0, 30, 60];
    let out = learned::inbetween(
        &models,
        &models.network,
        &motion,
        &keys,
        Mode::Quality,
        &quick_inbetween(),
        &mut Control::none(),
    )
    .unwrap();
    assert_eq!(out.candidates.len(), 2);
    let best = out
        .candidates
        .iter()
        .map(|c| c.energy)
        .fold(f64::INFINITY, f64::min);
    let kept = out
        .candidates
        .iter()
        .find(|c| c.start == out.start)
        .unwrap();
    assert_eq!(kept.energy, best);
    assert!(!out.clips.is_empty());
    assert_keys_exact(&out.motion, &motion, &keys);
}

#[test]
fn quality_on_sparse_trackers_meets_them_and_is_nearer_the_capture_than_stage_1() {
    let models = Models::embedded(Shipped::Phase).unwrap();
    let motion = sample(30, 70);
    let n = motion.joints();
    let trackers = phasemp_completion::masks::TRACKERS;
    let truth = motion.global_positions();
    let mut obs = Observations::empty(motion.frames());
    for (k, p) in truth.iter().enumerate() {
        if trackers.contains(&(k % n)) {
            obs.positions[k] = *p;
            obs.weights[k] = 1.0;
        }
    }
    let mut config = ObservedConfig::for_task(ObservedTask::Track);
    config.stage3.schedule.warm_iterations = 4;
    config.stage3.schedule.latent_iterations = 5;
    config.stage3.schedule.joint_iterations = 4;
    let out = learned::fit_observed(
        &models,
        &models.network,
        &obs,
        30.0,
        false,
        Mode::Quality,
        &config,
        &mut Control::none(),
    )
    .unwrap();
    assert_eq!(out.candidates.len(), 2);
    let got = out.motion.global_positions();
    let error = |joints: &dyn Fn(usize) -> bool, p: &[glam::Vec3]| {
        let (sum, count) = p
            .iter()
            .zip(&truth)
            .enumerate()
            .filter(|(k, _)| joints(k % n))
            .fold((0.0, 0), |(s, c), (_, (a, b))| {
                (s + (*a - *b).length(), c + 1)
            });
        sum / count as f32
    };
    let tracked = |j: usize| trackers.contains(&j);
    let untracked = |j: usize| !trackers.contains(&j);
    // The last pass (stage 1's energy) meets the trackers.
    assert!(
        error(&tracked, &got) < 0.005,
        "trackers {} m",
        error(&tracked, &got)
    );
    let (stage1, _) = phasemp_fit::stage1::fit(
        &phasemp_fit::stage1::initial_guess(&obs, 30.0).unwrap(),
        &obs,
        &config.stage1,
        &mut Control::none(),
    )
    .unwrap();
    let (learned, classical) = (
        error(&untracked, &got),
        error(&untracked, &stage1.global_positions()),
    );
    eprintln!(
        "trackers {} m; untracked joints: quality {learned} m, stage 1 {classical} m",
        error(&tracked, &got)
    );
    assert!(
        learned < 0.5 * classical,
        "untracked joints: quality {learned} m, stage 1 {classical} m"
    );
}

/// Quality's fills of noisy markers are the network's answer by default (no
/// stage 3); with a share below 1 stage 3 runs from both starts and its result
/// is blended in.
#[test]
fn quality_fills_of_noisy_markers_keep_the_network_s_share() {
    let models = Models::embedded(Shipped::Phase).unwrap();
    let motion = sample(30, 64);
    let n = motion.joints();
    let legs = 13..21;
    let truth = motion.global_positions();
    let mut obs = Observations::empty(motion.frames());
    for (k, p) in truth.iter().enumerate() {
        if !legs.contains(&(k % n)) {
            let wobble = 0.004 * ((k * 7919 % 13) as f32 / 6.0 - 1.0);
            obs.positions[k] = *p + glam::Vec3::splat(wobble);
            obs.weights[k] = 1.0;
        }
    }
    let mut config = ObservedConfig::for_task(ObservedTask::Fill);
    config.stage3.schedule.warm_iterations = 3;
    config.stage3.schedule.latent_iterations = 3;
    config.stage3.schedule.joint_iterations = 3;
    let run = |network: &learned::Network, mode| {
        learned::fit_observed(
            &models,
            network,
            &obs,
            30.0,
            true,
            mode,
            &config,
            &mut Control::none(),
        )
        .unwrap()
    };
    let fast = run(&models.network, Mode::Fast);
    let quality = run(&models.network, Mode::Quality);
    assert_eq!(quality.motion.rotations, fast.motion.rotations);
    assert_eq!(quality.motion.translations, fast.motion.translations);
    assert!(quality.candidates.is_empty() && quality.clips.is_empty());

    let mut stage3 = models.network.clone();
    stage3.config.quality_keep_fills = 0.0;
    let alone = run(&stage3, Mode::Quality);
    assert_eq!(alone.candidates.len(), 2);
    let mut half = models.network.clone();
    half.config.quality_keep_fills = 0.5;
    let blended = run(&half, Mode::Quality);
    // Half of each: nearer to each of the two than they are to each other.
    let apart = mean_joint_error(&alone.motion, &fast.motion);
    assert!(apart > 1e-4, "stage 3 moved the answer by {apart} m");
    assert!(mean_joint_error(&blended.motion, &fast.motion) < 0.75 * apart);
    assert!(mean_joint_error(&blended.motion, &alone.motion) < 0.75 * apart);
}

#[test]
fn modes_parse_and_unknown_ones_are_typed_errors() {
    assert_eq!("fast".parse::<Mode>().unwrap(), Mode::Fast);
    assert_eq!("quality".parse::<Mode>().unwrap(), Mode::Quality);
    assert!(matches!("best".parse::<Mode>(), Err(FitError::Input(_))));
}

#[test]
fn fast_denoising_of_the_unseen_style_is_no_worse_than_butterworth() {
    use phasemp_eval::baselines::butterworth_motion;
    use phasemp_eval::corruption::jitter;
    use rand::SeedableRng;
    let network = learned::Network::embedded().unwrap();
    let (mut ours, mut filter, mut shares) = (0.0, 0.0, vec![]);
    for (w, first) in [0, 120].into_iter().enumerate() {
        let motion = sample(first, 120);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(w as u64);
        let noisy = jitter(&motion, &mut rng);
        let out = network.denoise(&noisy).unwrap();
        assert!((0.0..=1.0).contains(&out.network_share));
        shares.push(out.network_share);
        ours += mean_joint_error(&out.motion, &motion);
        filter += mean_joint_error(&butterworth_motion(&noisy, 3.0, 4).unwrap(), &motion);
    }
    eprintln!("network {ours} m, Butterworth {filter} m, shares {shares:?}");
    assert!(
        ours <= 1.0 * filter,
        "network {ours} m, Butterworth {filter} m"
    );
}

/// Foot_L, Toes_L, Foot_R, Toes_R.
const FEET: [usize; 4] = [15, 16, 19, 20];

/// Mean error (m) of the feet and toes of `out` against `truth`, and the
/// toes' mean horizontal slide (m/frame) where the capture's toes are planted.
fn feet_error_and_slide(out: &Motion, truth: &Motion) -> (f32, f32) {
    let (p, q) = (out.global_positions(), truth.global_positions());
    let (n, frames) = (truth.joints(), truth.frames());
    let err = (0..frames)
        .flat_map(|t| FEET.map(|j| (p[t * n + j] - q[t * n + j]).length()))
        .sum::<f32>()
        / (frames * FEET.len()) as f32;
    let (mut slide, mut count) = (0.0, 0);
    for t in 1..frames {
        for j in [16, 20] {
            if (q[t * n + j] - q[(t - 1) * n + j]).with_y(0.0).length() < 0.005 {
                slide += (p[t * n + j] - p[(t - 1) * n + j]).with_y(0.0).length();
                count += 1;
            }
        }
    }
    assert!(count > 10, "{count} planted toe frames");
    (err, slide / count as f32)
}

/// Planted feet (`on`) lie nearer the capture and slide less than loose ones,
/// and the joints above the legs are the same in both.
fn assert_planting_helps(on: &Motion, off: &Motion, truth: &Motion) {
    let ((err_a, slide_a), (err_b, slide_b)) = (
        feet_error_and_slide(on, truth),
        feet_error_and_slide(off, truth),
    );
    eprintln!("feet {err_a} / {err_b} m, slide {slide_a} / {slide_b} m/frame");
    assert!(err_a < err_b, "feet {err_a} m planted, {err_b} m not");
    assert!(
        slide_a < 0.7 * slide_b,
        "slide {slide_a} planted, {slide_b} not"
    );
    let (pa, pb) = (on.global_positions(), off.global_positions());
    let n = truth.joints();
    for t in 0..truth.frames() {
        for j in 0..13 {
            assert!((pa[t * n + j] - pb[t * n + j]).length() < 1e-5);
        }
    }
}

/// Denoising holds planted feet still (the sample walk with jitter).
#[test]
fn denoising_holds_planted_feet_nearer_the_capture() {
    use phasemp_eval::corruption::jitter;
    use rand::SeedableRng;
    let motion = sample(0, 120);
    let noisy = jitter(&motion, &mut rand_chacha::ChaCha8Rng::seed_from_u64(3));
    let planted = learned::Network::embedded().unwrap();
    let mut loose = planted.clone();
    loose.config.plant_denoised = None;
    let a = planted.denoise(&noisy).unwrap();
    let b = loose.denoise(&noisy).unwrap();
    assert!(a.network_share > 0.0, "the network's answer is used");
    assert_planting_helps(&a.motion, &b.motion, &motion);
}

/// A fill of the never-seen lower body holds planted feet still.
#[test]
fn filling_the_lower_body_holds_planted_feet_nearer_the_capture() {
    let motion = sample(0, 120);
    let n = motion.joints();
    let mut obs = Observations::empty(motion.frames());
    for (k, p) in motion.global_positions().iter().enumerate() {
        if k % n < 13 {
            obs.positions[k] = *p;
            obs.weights[k] = 1.0;
        }
    }
    let planted = learned::Network::embedded().unwrap();
    let mut loose = planted.clone();
    loose.config.plant_fills = None;
    let a = planted.observed(&obs, 30.0, false).unwrap();
    let b = loose.observed(&obs, 30.0, false).unwrap();
    assert_planting_helps(&a, &b, &motion);
}

/// Quality's denoise runs stage 3 only where the network is unsure: where it
/// is sure (a share of 1) quality's answer is fast's bit for bit, with no
/// candidates; where it falls back, stage 3 refines the filter's answer.
#[test]
fn quality_denoising_refines_only_where_the_network_is_unsure() {
    use phasemp_eval::corruption::jitter;
    use phasemp_fit::DenoiseConfig;
    use rand::SeedableRng;
    let motion = sample(0, 120);
    let noisy = jitter(&motion, &mut rand_chacha::ChaCha8Rng::seed_from_u64(0));
    let mut config = DenoiseConfig::default();
    config.stage3.schedule.warm_iterations = 4;
    config.stage3.schedule.latent_iterations = 5;
    config.stage3.schedule.joint_iterations = 4;
    let mut models = Models::embedded(Shipped::Phase).unwrap();
    let run = |models: &Models, mode: Mode| {
        quality::denoise(
            models,
            &models.network,
            &noisy,
            mode,
            &config,
            &mut Control::none(),
        )
        .unwrap()
    };
    // Sure: no fall-back at all.
    models.network.config.fallback_ratio = None;
    let fast = run(&models, Mode::Fast);
    let sure = run(&models, Mode::Quality);
    assert_eq!(fast.network_share, Some(1.0));
    assert_eq!(sure.network_share, Some(1.0));
    assert_eq!(sure.motion.rotations, fast.motion.rotations);
    assert_eq!(sure.motion.translations, fast.motion.translations);
    assert!(sure.candidates.is_empty() && sure.clips.is_empty());
    // Unsure of anything: the filter's answer, refined by stage 3.
    models.network.config.fallback_ratio = Some(0.0);
    models.network.config.blend_ratio = None;
    let unsure = run(&models, Mode::Quality);
    assert_eq!(unsure.network_share, Some(0.0));
    assert_eq!(unsure.start, Start::Classical);
    assert_eq!(unsure.candidates.len(), 1);
    assert!(!unsure.clips.is_empty());
    let (got, noise) = (
        mean_joint_error(&unsure.motion, &motion),
        mean_joint_error(&noisy, &motion),
    );
    assert!(got < 0.8 * noise, "refined {got} m, noisy input {noise} m");
}
