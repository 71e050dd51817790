//! Stage 1 and the observed-position / keypoint tasks on the bundled Bandai
//! sample: what is seen is fitted, gaps are filled from their neighbours,
//! and bad observations give typed errors.

use std::path::Path;

use glam::{Quat, Vec2, Vec3};
use phasemp_eval::camera::Camera;
use phasemp_fit::energy::{Keypoints, Observations};
use phasemp_fit::stage1::Stage1Config;
use phasemp_fit::tasks::{fit_observed, stage1_only, ObservedConfig, ObservedTask};
use phasemp_fit::{Control, FitError, Models};
use phasemp_motion::bvh::{self, ReadOptions};
use phasemp_motion::retarget::to_canonical;
use phasemp_motion::Motion;
use phasemp_prior::embedded::Shipped;
use phasemp_prior::state::JOINTS;

fn sample(frames: usize) -> Motion {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../samples/bandai/dataset-1_walk_proud_001.bvh.gz");
    let raw = bvh::read_file(&path, &ReadOptions { scale: 0.01 }).unwrap();
    to_canonical(&raw).unwrap().slice(30, 30 + frames).unwrap()
}

fn positions_seen(motion: &Motion, seen: impl Fn(usize, usize) -> bool) -> Observations {
    let mut obs = Observations::empty(motion.frames());
    for (k, p) in motion.global_positions().into_iter().enumerate() {
        if seen(k / JOINTS, k % JOINTS) {
            obs.positions[k] = p;
            obs.weights[k] = 1.0;
        }
    }
    obs
}

/// Every joint of `motion` as `camera` sees it, with confidence 1.
fn keypoints_seen(motion: &Motion, camera: Camera) -> Observations {
    let truth = motion.global_positions();
    let mut obs = Observations::empty(motion.frames());
    obs.keypoints = Some(Keypoints {
        points: truth.iter().map(|p| camera.project(*p).unwrap()).collect(),
        confidence: vec![1.0; truth.len()],
        camera,
    });
    obs
}

/// Mean joint error (m) over the joint-frames where `which` holds.
fn error_where(a: &Motion, b: &Motion, which: impl Fn(usize, usize) -> bool) -> f32 {
    let (pa, pb) = (a.global_positions(), b.global_positions());
    let (mut sum, mut n) = (0.0, 0);
    for k in 0..pa.len() {
        if which(k / JOINTS, k % JOINTS) {
            sum += (pa[k] - pb[k]).length();
            n += 1;
        }
    }
    sum / n as f32
}

#[test]
fn stage1_fits_seen_positions_and_fills_a_gap_from_its_neighbours() {
    let motion = sample(60);
    let gap = 25..35;
    let obs = positions_seen(&motion, |t, _| !gap.contains(&t));
    let mut ticks = 0;
    let mut progress = |_: usize, _: usize| ticks += 1;
    let fitted = stage1_only(
        &obs,
        30.0,
        &Stage1Config::default(),
        &mut Control {
            cancel: None,
            progress: Some(&mut progress),
        },
    )
    .unwrap();
    assert_eq!(fitted.frames(), 60);
    assert!(ticks >= 100);
    let seen = error_where(&fitted, &motion, |t, _| !gap.contains(&t));
    let hidden = error_where(&fitted, &motion, |t, _| gap.contains(&t));
    assert!(seen < 0.03, "seen frames: {seen} m");
    assert!(hidden < 0.12, "gap frames: {hidden} m");
    // Fewer iterations fit worse: the optimisation is doing the work.
    let short = Stage1Config {
        root_iterations: 2,
        body_iterations: 3,
        ..Stage1Config::default()
    };
    let rough = stage1_only(&obs, 30.0, &short, &mut Control::none()).unwrap();
    assert!(error_where(&rough, &motion, |t, _| !gap.contains(&t)) > seen);
}

#[test]
fn stage1_stands_legs_that_nothing_observes_below_the_hips() {
    let motion = sample(40);
    let skeleton = motion.skeleton.clone();
    let leg = |j: usize| {
        let name = skeleton.joints[j].name.as_str();
        name.contains("Leg") || name.starts_with("Foot") || name.starts_with("Toes")
    };
    let obs = positions_seen(&motion, |_, j| !leg(j));
    let fitted = stage1_only(&obs, 30.0, &Stage1Config::default(), &mut Control::none()).unwrap();
    let p = fitted.global_positions();
    let index = |n: &str| skeleton.index_of(n).unwrap();
    for t in 0..fitted.frames() {
        for side in ["L", "R"] {
            let hip = p[t * JOINTS + index(&format!("UpperLeg_{side}"))];
            let ankle = p[t * JOINTS + index(&format!("Foot_{side}"))];
            let toes = p[t * JOINTS + index(&format!("Toes_{side}"))];
            let knee = p[t * JOINTS + index(&format!("LowerLeg_{side}"))];
            // Straight down from the hip joint, whatever the tilt of the Hips…
            let drop = hip - ankle;
            assert!(
                Vec2::new(drop.x, drop.z).length() < 1e-3 * drop.y,
                "frame {t} {side}: ankle {ankle} not below hip {hip}"
            );
            assert!((knee.y - (hip.y + ankle.y) / 2.0).abs() < 0.1);
            // …and the foot points where the body faces, level.
            let foot = toes - ankle;
            assert!(foot.y.abs() < 1e-3, "frame {t} {side}: foot {foot}");
        }
    }
    // The seen part is still fitted.
    assert!(error_where(&fitted, &motion, |_, j| !leg(j)) < 0.03);
    // The sample walks: standing legs are within a stride of its swinging ones.
    let legs_error = error_where(&fitted, &motion, |_, j| leg(j));
    assert!(legs_error < 0.25, "legs: {legs_error} m");
}

#[test]
fn stage1_lifts_keypoints_seen_by_a_camera() {
    let motion = sample(45);
    let camera = Camera::benchmark();
    let truth = motion.global_positions();
    let obs = keypoints_seen(&motion, camera);
    let config = ObservedConfig::for_task(ObservedTask::Lift2d).stage1;
    let fitted = stage1_only(&obs, 30.0, &config, &mut Control::none()).unwrap();
    // Root-relative error, as the video benchmark scores it.
    let root_relative = |m: &Motion| {
        let got = m.global_positions();
        let mut err = 0.0;
        for t in 0..motion.frames() {
            for j in 0..JOINTS {
                let k = t * JOINTS + j;
                err += ((got[k] - got[t * JOINTS]) - (truth[k] - truth[t * JOINTS])).length();
            }
        }
        err / truth.len() as f32
    };
    let guess = phasemp_fit::stage1::initial_guess(&obs, 30.0).unwrap();
    let (err, before) = (root_relative(&fitted), root_relative(&guess));
    assert!(
        err < 0.15 && err < 0.7 * before,
        "root-relative error {err} m (the rest-pose guess: {before} m)"
    );
    let got = fitted.global_positions();
    // The reprojection of the fit is close to the keypoints.
    let kp = obs.keypoints.as_ref().unwrap();
    let px: f32 = got
        .iter()
        .zip(&kp.points)
        .map(|(p, k)| (camera.project(*p).unwrap() - *k).length())
        .sum::<f32>()
        / got.len() as f32;
    assert!(px < 15.0, "mean reprojection error {px} px");
}

#[test]
fn the_whole_fit_runs_on_sparse_trackers() {
    let models = Models::embedded(Shipped::Phase).unwrap();
    let motion = sample(40);
    let trackers = ["Hips", "Head", "Hand_L", "Hand_R", "Foot_L", "Foot_R"]
        .map(|n| phasemp_motion::retarget::canonical::index_of(n).unwrap());
    let obs = positions_seen(&motion, |_, j| trackers.contains(&j));
    let mut config = ObservedConfig::for_task(ObservedTask::Track);
    config.stage3.schedule.warm_iterations = 4;
    config.stage3.schedule.latent_iterations = 5;
    config.stage3.schedule.joint_iterations = 4;
    let out = fit_observed(&models, &obs, 30.0, &config, &mut Control::none()).unwrap();
    assert_eq!(out.motion.frames(), 40);
    assert!(out.motion.global_positions().iter().all(|p| p.is_finite()));
    for c in &out.clips {
        assert!(c.best.total() <= c.initial.total(), "{c:?}");
    }
}

#[test]
fn bad_observations_are_typed_errors() {
    let motion = sample(20);
    let config = Stage1Config::default();
    let input_error = |r: Result<Motion, FitError>| match r {
        Err(FitError::Input(m)) => m,
        other => panic!(
            "expected FitError::Input, got {:?}",
            other.map(|m| m.frames())
        ),
    };
    // Nothing observed.
    let nothing = Observations::empty(20);
    assert!(
        input_error(stage1_only(&nothing, 30.0, &config, &mut Control::none()))
            .contains("nothing is observed")
    );
    // NaN where something is observed.
    let mut nan = positions_seen(&motion, |_, _| true);
    nan.positions[5 * JOINTS + 3] = Vec3::NAN;
    assert!(input_error(stage1_only(&nan, 30.0, &config, &mut Control::none())).contains("NaN"));
    // A camera tilted up so far that no foot ray meets the ground in front of it.
    let models = Models::embedded(Shipped::NoPhase).unwrap();
    let mut cam = Camera::benchmark();
    let truth = motion.global_positions();
    let mut obs = Observations::empty(20);
    obs.keypoints = Some(Keypoints {
        points: truth.iter().map(|p| cam.project(*p).unwrap()).collect(),
        confidence: vec![1.0; truth.len()],
        camera: cam,
    });
    cam.rotation = Quat::from_rotation_x(1.0);
    obs.keypoints.as_mut().unwrap().camera = cam;
    match fit_observed(
        &models,
        &obs,
        30.0,
        &ObservedConfig::for_task(ObservedTask::Lift2d),
        &mut Control::none(),
    ) {
        Err(FitError::Input(m)) => assert!(m.contains("in front of the camera"), "{m}"),
        other => panic!(
            "expected FitError::Input, got {:?}",
            other.map(|o| o.motion.frames())
        ),
    }
    // A confidence out of range.
    obs.keypoints.as_mut().unwrap().confidence[0] = 2.0;
    obs.keypoints.as_mut().unwrap().points[1] = Vec2::new(f32::NAN, 0.0);
    assert!(
        input_error(stage1_only(&obs, 30.0, &config, &mut Control::none())).contains("confidence")
    );
}

/// Video: stage 3 integrates the root from the states' velocities and 2D
/// keypoints pin its depth least, so without the stage-1 root as a weak
/// observation it drifts from the true root, which stage 1 fits directly.
#[test]
fn the_video_fit_keeps_the_root_where_stage1_put_it() {
    let models = Models::embedded(Shipped::Phase).unwrap();
    let motion = sample(91);
    let truth = motion.global_positions();
    let obs = keypoints_seen(&motion, Camera::benchmark());
    let mut config = ObservedConfig::for_task(ObservedTask::Lift2d);
    assert!(config.root_anchor > 0.0);
    let root_error = |config: &ObservedConfig| {
        let out = fit_observed(&models, &obs, 30.0, config, &mut Control::none()).unwrap();
        let got = out.motion.global_positions();
        (0..motion.frames())
            .map(|t| (got[t * JOINTS] - truth[t * JOINTS]).length())
            .sum::<f32>()
            / motion.frames() as f32
    };
    let anchored = root_error(&config);
    config.root_anchor = 0.0;
    let free = root_error(&config);
    println!("root error: anchored {anchored} m, free {free} m");
    assert!(
        anchored < 0.8 * free,
        "anchored {anchored} m, free {free} m"
    );
}

#[test]
fn refining_a_start_meets_the_observed_joints_and_keeps_the_unseen_legs() {
    let truth = sample(40);
    let legs = |j: usize| (13..21).contains(&j);
    let obs = positions_seen(&truth, |_, j| !legs(j));
    // A start off in its spine and arms (every non-leg joint tilted), with its own legs.
    let mut start = truth.clone();
    for f in 0..40 {
        for j in 1..13 {
            let k = f * JOINTS + j;
            start.rotations[k] = (start.rotations[k] * Quat::from_rotation_x(0.15)).normalize();
        }
        for j in 13..21 {
            let k = f * JOINTS + j;
            start.rotations[k] = (start.rotations[k] * Quat::from_rotation_z(0.2)).normalize();
        }
    }
    let config = Stage1Config {
        body_iterations: 80,
        rotation_rate: 0.01,
        translation_rate: 0.001,
        ..Stage1Config::default()
    };
    let (refined, _) =
        phasemp_fit::stage1::refine(&start, &obs, &config, &mut Control::none()).unwrap();
    let before = error_where(&start, &truth, |_, j| !legs(j));
    let after = error_where(&refined, &truth, |_, j| !legs(j));
    assert!(before > 0.05, "the start is off: {before} m");
    assert!(after < 0.3 * before, "observed joints {before} → {after} m");
    for f in 0..40 {
        for j in 13..21 {
            let k = f * JOINTS + j;
            assert_eq!(
                refined.rotations[k], start.rotations[k],
                "frame {f} joint {j}: an unseen leg's rotation moved"
            );
        }
    }
}
