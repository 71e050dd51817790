//! Fitting a body to what a capture system or a camera saw: 3D joint
//! positions with a visibility mask (`fill`: occlusions and gaps; `track`:
//! sparse trackers) or 2D keypoints with confidences and a camera (`lift2d`:
//! video).
//!
//! Stage 1 ([`crate::stage1`]) fits the rest pose, root first, to the
//! observations with smoothness; stage 2 takes phase and latents from it;
//! stage 3 fits the prior's rollout to the same observations.

use phasemp_motion::retarget::canonical;
use phasemp_motion::Motion;
use phasemp_prior::state::JOINTS;

use super::observe::{anchored, Anchor};
use super::FitOutput;
use crate::control::Control;
use crate::energy::{Observations, Weights};
use crate::error::{FitError, Result};
use crate::models::Models;
use crate::stage1::{self, Stage1Config};
use crate::stage2::initialise;
use crate::stage3::{self, Stage3Config};

/// Which task: it picks the default weights (seed Table 2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObservedTask {
    /// 3D positions with occlusions or gaps.
    Fill,
    /// Sparse 3D trackers.
    Track,
    /// 2D keypoints from a video.
    Lift2d,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObservedConfig {
    pub stage1: Stage1Config,
    pub stage3: Stage3Config,
    /// Weight of the stage-1 root (Hips) position as an observation in stage
    /// 3 (0: none). Stage 3 integrates the root from the states' velocities,
    /// and where the observations pin it weakly (depth, from 2D keypoints) it
    /// drifts; stage 1 fits the root position itself.
    pub root_anchor: f32,
}

impl ObservedConfig {
    /// The seed's Table 2 rows as the start: sparse 3D fitting (λ_obs 1,
    /// λ_prior 5e-4, λ_reg 0.1, λ_phase 0.1) for `Fill` and `Track`;
    /// Video2Motion (λ_2d 1e-3, λ_prior 0.05, λ_reg 2, λ_phase 0.4) for `Lift2d`.
    /// Collocation's dynamics weight: 1 for `Track` (tuned on val, sparse, first
    /// 10 windows, shipped priors: MPJPE 55.42 / 55.59 / 55.85 mm at weights
    /// 1 / 3 / 10), 10 for `Fill` (occlusion lower body: occluded 168.7 mm at
    /// 10 against 169.6 at 1) and `Lift2d`.
    ///
    /// The smoothness weight of `Fill` and `Track` is 10× the seed's λ_reg
    /// (tuned on val with `phasemp eval --weight-scale smooth=k`, k = 1 / 10,
    /// first 20 windows: gap 15 34.76 / 31.38 mm, gap 30 59.71 / 56.66, gap 60
    /// 71.05 / 68.84, lower body 116.8 / 116.7; full sparse run 53.40 / 52.61);
    /// video keeps the seed's (k = 3: 96.29 against 95.92 mm).
    pub fn for_task(task: ObservedTask) -> ObservedConfig {
        let (obs, keypoints, prior, reg, smooth, phase) = match task {
            ObservedTask::Fill | ObservedTask::Track => (1.0, 0.0, 5e-4, 0.1, 1.0, 0.1),
            ObservedTask::Lift2d => (0.0, 1e-3, 0.05, 2.0, 2.0, 0.4),
        };
        let mut stage1 = Stage1Config::default();
        if task == ObservedTask::Lift2d {
            // Detected keypoints are noisier than 3D capture (1 px ≈ 0.8 cm at 8 m).
            stage1.smooth_weight = 0.3;
        }
        ObservedConfig {
            stage1,
            stage3: Stage3Config::with_weights(Weights {
                obs,
                rotation: 0.0,
                prior,
                smooth,
                contact: reg,
                ground: reg,
                phase,
                keypoints,
            })
            .with_dynamics(if task == ObservedTask::Track {
                1.0
            } else {
                10.0
            }),
            root_anchor: if task == ObservedTask::Lift2d {
                0.1
            } else {
                0.0
            },
        }
    }
}

/// Checks `obs` (canonical joints): sizes agree, values finite, weights and
/// confidences in range, something seen, and no observed 3D position behind
/// the camera of the keypoints (the subject standing behind the camera is
/// also refused by [`stage1::subject_depths`]).
pub fn check_observations(obs: &Observations) -> Result<()> {
    let n = obs.positions.len();
    if n == 0 || n % JOINTS != 0 || obs.weights.len() != n {
        return Err(FitError::Input(format!(
            "observations: {n} positions and {} weights for {JOINTS} joints per frame",
            obs.weights.len()
        )));
    }
    for (k, (p, w)) in obs.positions.iter().zip(&obs.weights).enumerate() {
        if !(w.is_finite() && *w >= 0.0) {
            return Err(FitError::Input(format!(
                "frame {} joint {}: weight {w} (must be ≥ 0)",
                k / JOINTS,
                canonical::JOINT_NAMES[k % JOINTS]
            )));
        }
        if *w > 0.0 && !p.is_finite() {
            return Err(FitError::Input(format!(
                "frame {} joint {}: the observed position is NaN or infinite",
                k / JOINTS,
                canonical::JOINT_NAMES[k % JOINTS]
            )));
        }
    }
    if let Some(kp) = &obs.keypoints {
        if kp.points.len() != n || kp.confidence.len() != n {
            return Err(FitError::Input(format!(
                "keypoints: {} points and {} confidences for {n} joint-frames",
                kp.points.len(),
                kp.confidence.len()
            )));
        }
        let cam = &kp.camera;
        if !(cam.focal.is_finite()
            && cam.focal > 0.0
            && cam.position.is_finite()
            && cam.rotation.is_finite())
        {
            return Err(FitError::Input(
                "the camera needs a positive focal length and a finite position and rotation"
                    .into(),
            ));
        }
        for (k, (p, c)) in kp.points.iter().zip(&kp.confidence).enumerate() {
            if !(c.is_finite() && (0.0..=1.0).contains(c)) {
                return Err(FitError::Input(format!(
                    "frame {} joint {}: confidence {c} (must be in [0, 1])",
                    k / JOINTS,
                    canonical::JOINT_NAMES[k % JOINTS]
                )));
            }
            if *c > 0.0 && !p.is_finite() {
                return Err(FitError::Input(format!(
                    "frame {} joint {}: the keypoint is NaN or infinite",
                    k / JOINTS,
                    canonical::JOINT_NAMES[k % JOINTS]
                )));
            }
        }
    }
    if let Some(kp) = &obs.keypoints {
        if let Some(k) =
            (0..n).find(|&k| obs.weights[k] > 0.0 && kp.camera.depth(obs.positions[k]) <= 0.0)
        {
            return Err(FitError::Input(format!(
                "frame {} joint {}: the observed position is behind the camera; check the camera's position and rotation",
                k / JOINTS,
                canonical::JOINT_NAMES[k % JOINTS]
            )));
        }
    }
    if !stage1::observed_frames(obs).iter().any(|o| *o) {
        return Err(FitError::Input(
            "nothing is observed: every weight and confidence is 0".into(),
        ));
    }
    Ok(())
}

/// Fits a motion to `obs` (canonical joints, `fps` frames per second, which
/// must be the prior's). Stage 1 fits the skeleton to what is observed.
pub fn fit_observed(
    models: &Models,
    obs: &Observations,
    fps: f32,
    config: &ObservedConfig,
    control: &mut Control,
) -> Result<FitOutput> {
    check_fit_observed(models, obs, fps)?;
    let guess = stage1::initial_guess(obs, fps)?;
    let (fitted1, _) = stage1::fit(&guess, obs, &config.stage1, control)?;
    fit_observed_from(models, obs, fps, &fitted1, None, config, control)
}

/// Checks a request of [`fit_observed`].
pub fn check_fit_observed(models: &Models, obs: &Observations, fps: f32) -> Result<()> {
    check_observations(obs)?;
    let prior_fps = models.prior.config().fps;
    if (fps - prior_fps).abs() > 1e-3 {
        return Err(FitError::Input(format!("the observations run at {fps} fps; the prior works at {prior_fps} fps (resample first)")));
    }
    Ok(())
}

/// [`fit_observed`] with stage 1's motion given: `start` (canonical
/// skeleton, the frames of `obs`) is where stage 2 reads phase and latents,
/// stage 3 starts and (video) the root is anchored. With an `anchor` (the
/// frames of `obs`), its joint positions and poses are observed too.
pub fn fit_observed_from(
    models: &Models,
    obs: &Observations,
    fps: f32,
    start: &Motion,
    anchor: Option<Anchor>,
    config: &ObservedConfig,
    control: &mut Control,
) -> Result<FitOutput> {
    check_fit_observed(models, obs, fps)?;
    if start.frames() != obs.frames() {
        return Err(FitError::Input(format!(
            "the start has {} frames, the observations {}",
            start.frames(),
            obs.frames()
        )));
    }
    let init = initialise(&models.prior, models.pae.as_ref(), start)?;
    let rooted = (config.root_anchor > 0.0).then(|| anchor_root(obs, start, config));
    let (mut obs3, mut config3) = match rooted {
        Some((o, c)) => (o, c),
        None => (obs.clone(), config.stage3),
    };
    if let Some(a) = anchor {
        if config3.weights.obs <= 0.0 {
            // Video observes no 3D position: the anchor's count at weight 1.
            config3.weights.obs = 1.0;
        }
        obs3 = anchored(&obs3, &a)?;
    }
    let (obs3, config3) = (&obs3, &config3);
    let result = stage3::run(
        &models.net,
        models.prior.stats(),
        &init,
        obs3,
        config3,
        control,
    )?;
    let decoded =
        phasemp_prior::state::decode(&result.states, result.start, canonical::skeleton())?;
    let motion = super::follow_positions(&decoded, &result.world, super::FOLLOW_ITERATIONS)?;
    Ok(FitOutput {
        motion,
        contacts: result.contacts,
        phase: result.phase,
        clips: result.clips,
        start: crate::learned::Start::Classical,
        candidates: vec![],
        network_share: None,
    })
}

/// The root joint (Hips) in the canonical skeleton.
const ROOT: usize = 0;

/// `obs` with the stage-1 root (Hips) observed at every frame with weight
/// `config.root_anchor` (added to what observes it already), and the stage-3
/// config with a position weight that lets it count (1 where the task has
/// none: video, whose other joints have no 3D observations).
fn anchor_root(
    obs: &Observations,
    fitted1: &Motion,
    config: &ObservedConfig,
) -> (Observations, Stage3Config) {
    let mut anchored = obs.clone();
    let world = fitted1.global_positions();
    let mut stage3 = config.stage3;
    if stage3.weights.obs <= 0.0 {
        stage3.weights.obs = 1.0;
    }
    let scale = config.root_anchor / stage3.weights.obs;
    for t in 0..obs.frames() {
        let k = t * JOINTS + ROOT;
        let w = anchored.weights[k];
        let p = world[t * JOINTS + ROOT];
        // The weighted mean of what observed it and the anchor.
        anchored.positions[k] = if w > 0.0 {
            (anchored.positions[k] * w + p * scale) / (w + scale)
        } else {
            p
        };
        anchored.weights[k] = w + scale;
    }
    (anchored, stage3)
}

/// Stage 1 alone on `obs`: the `stage1` baseline, no networks needed.
pub fn stage1_only(
    obs: &Observations,
    fps: f32,
    config: &Stage1Config,
    control: &mut Control,
) -> Result<Motion> {
    check_observations(obs)?;
    let guess = stage1::initial_guess(obs, fps)?;
    Ok(stage1::fit(&guess, obs, config, control)?.0)
}
