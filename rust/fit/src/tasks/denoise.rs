//! Denoising full poses (noisy mocap).
//!
//! Stage 1 is alignment plus smoothness on the poses themselves; here the
//! zero-phase Butterworth low-pass of the noisy channels
//! (`phasemp_eval::baselines::butterworth_motion`, order 4, 3 Hz) gives it.
//! Stage 2 takes phase and latents from it; stage 3 fits the prior's rollout
//! to the noisy positions and rotations of every frame.

use phasemp_eval::baselines::butterworth_motion;
use phasemp_motion::Motion;

use super::observe::{anchored, full_poses, Anchor};
use super::FitOutput;
use crate::control::Control;
use crate::energy::Weights;
use crate::error::{FitError, Result};
use crate::models::Models;
use crate::stage2::initialise;
use crate::stage3::{self, Stage3Config};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DenoiseConfig {
    pub stage3: Stage3Config,
    /// Low-pass cut-off of stage 1, Hz.
    pub cutoff_hz: f32,
}

impl Default for DenoiseConfig {
    /// The seed's Table 2 row for 3D denoising (λ_obs 0.5, λ_prior 1e-3,
    /// λ_reg 1, λ_phase 0.2) as the start; collocation's dynamics weight 30
    /// (tuned on val, denoise jitter, first 10 windows, shipped priors: MPJPE
    /// 17.06 / 16.97 / 16.70 / 16.33 mm at weights 1 / 3 / 10 / 30) and the
    /// smoothness weight 10 (same windows, `phasemp eval … --weight-scale
    /// smooth=k`: MPJPE 16.33 / 15.53 / 15.15 / 15.41 mm, accel 6.31 / 4.83 /
    /// 4.17 / 4.05 at k = 1 / 3 / 10 / 30).
    fn default() -> DenoiseConfig {
        DenoiseConfig {
            stage3: Stage3Config::with_weights(Weights {
                obs: 0.5,
                rotation: 5.0,
                prior: 1e-3,
                smooth: 10.0,
                contact: 1.0,
                phase: 0.2,
                ground: 1.0,
                keypoints: 0.0,
            })
            .with_dynamics(30.0),
            cutoff_hz: 3.0,
        }
    }
}

/// Denoises `motion` (canonical skeleton at the prior's frame rate, ≥ 2 frames).
pub fn denoise(
    models: &Models,
    motion: &Motion,
    config: &DenoiseConfig,
    control: &mut Control,
) -> Result<FitOutput> {
    check_denoise(models, motion)?;
    let start = butterworth_motion(motion, config.cutoff_hz, 4)
        .map_err(|e| FitError::Input(e.to_string()))?;
    denoise_from(models, motion, &start, None, config, control)
}

/// Checks a denoising request.
pub fn check_denoise(models: &Models, motion: &Motion) -> Result<()> {
    phasemp_prior::state::check_skeleton(&motion.skeleton)?;
    let fps = models.prior.config().fps;
    if (motion.fps - fps).abs() > 1e-3 {
        return Err(FitError::Input(format!(
            "the motion runs at {} fps; the prior works at {fps} fps (resample first)",
            motion.fps
        )));
    }
    if motion.frames() < 2 {
        return Err(FitError::Input(format!(
            "denoising needs at least 2 frames, the motion has {}",
            motion.frames()
        )));
    }
    Ok(())
}

/// [`denoise`] with stage 1's motion given: `start` (the frames of `motion`,
/// canonical skeleton) is where stage 2 reads phase and latents and stage 3
/// starts. With an `anchor` (the frames of `motion`), its poses are observed too.
pub fn denoise_from(
    models: &Models,
    motion: &Motion,
    start: &Motion,
    anchor: Option<Anchor>,
    config: &DenoiseConfig,
    control: &mut Control,
) -> Result<FitOutput> {
    check_denoise(models, motion)?;
    if start.frames() != motion.frames() {
        return Err(FitError::Input(format!(
            "the start has {} frames, the motion {}",
            start.frames(),
            motion.frames()
        )));
    }
    let mut obs = full_poses(motion, &vec![1.0; motion.frames()])?;
    if let Some(a) = anchor {
        obs = anchored(&obs, &a)?;
    }
    let init = initialise(&models.prior, models.pae.as_ref(), start)?;
    let result = stage3::run(
        &models.net,
        models.prior.stats(),
        &init,
        &obs,
        &config.stage3,
        control,
    )?;
    let decoded =
        phasemp_prior::state::decode(&result.states, result.start, motion.skeleton.clone())?;
    let fitted = super::follow_positions(&decoded, &result.world, super::FOLLOW_ITERATIONS)?;
    Ok(FitOutput {
        motion: fitted,
        contacts: result.contacts,
        phase: result.phase,
        clips: result.clips,
        start: crate::learned::Start::Classical,
        candidates: vec![],
        network_share: None,
    })
}
