//! In-betweening from key poses.
//!
//! Stage 1 for keys is a curve through them ([`KeyCurve`]): with full poses
//! at the keys and nothing between, alignment plus smoothness is what such a
//! curve already minimises. The default is root LERP with rotation SLERP
//! (`phasemp_eval::baselines::interp_motion`), which is closer to val.txt's
//! motion between keys 30 frames apart than the per-channel Bézier (39.7 against
//! 48.1 mm MPJPE on the first 40 `keys` windows). Stage 2 takes phase and latents
//! from it; stage 3 fits the prior's rollout to the keys (positions and
//! rotations), and [`super::keys::enforce_keys`] makes the keys exact.

use phasemp_eval::baselines::{bezier_motion, interp_motion};
use phasemp_motion::Motion;

use super::keys::{check_keys, enforce_keys};
use super::observe::{anchored, full_poses, Anchor};
use super::FitOutput;
use crate::control::Control;
use crate::energy::Weights;
use crate::error::{FitError, Result};
use crate::models::Models;
use crate::stage2::initialise;
use crate::stage3::{self, Stage3Config};

/// The stage-1 curve through the keys.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KeyCurve {
    /// Root LERP, rotation SLERP between neighbouring keys.
    Interp,
    /// Per-channel cubic Bézier with Blender's auto-clamped handles.
    Bezier,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InbetweenConfig {
    pub stage1: KeyCurve,
    pub stage3: Stage3Config,
}

impl Default for InbetweenConfig {
    /// The seed's Table 2 row for in-betweening (λ_obs 1, λ_prior 1e-3,
    /// λ_reg 0.1, λ_phase 0.2) as the start; collocation's dynamics weight 1
    /// (tuned on val, keys K = 30, first 10 windows, shipped priors: MPJPE
    /// 62.7 / 63.8 / 65.6 / 67.1 mm at weights 1 / 3 / 10 / 30).
    fn default() -> InbetweenConfig {
        InbetweenConfig {
            stage1: KeyCurve::Interp,
            stage3: Stage3Config::with_weights(Weights {
                obs: 1.0,
                rotation: 10.0,
                prior: 1e-3,
                smooth: 0.1,
                contact: 0.1,
                phase: 0.2,
                ground: 0.1,
                keypoints: 0.0,
            })
            .with_dynamics(1.0),
        }
    }
}

/// Fills the frames between `keys` of `motion` (canonical skeleton at the
/// prior's frame rate; only the key frames are read). The keys come back
/// exactly. Stage 1 is the curve of `config.stage1` through the keys.
pub fn inbetween(
    models: &Models,
    motion: &Motion,
    keys: &[usize],
    config: &InbetweenConfig,
    control: &mut Control,
) -> Result<FitOutput> {
    let known = check_inbetween(models, motion, keys)?;
    let start = key_curve(motion, &known, config.stage1)?;
    inbetween_from(models, motion, keys, &start, None, config, control)
}

/// The curve `which` through the frames of `motion` where `known` is set.
pub fn key_curve(motion: &Motion, known: &[bool], which: KeyCurve) -> Result<Motion> {
    match which {
        KeyCurve::Interp => interp_motion(motion, known),
        KeyCurve::Bezier => bezier_motion(motion, known),
    }
    .map_err(|e| FitError::Input(e.to_string()))
}

/// Checks an in-betweening request; the key mask of `motion`'s frames.
pub fn check_inbetween(models: &Models, motion: &Motion, keys: &[usize]) -> Result<Vec<bool>> {
    phasemp_prior::state::check_skeleton(&motion.skeleton)?;
    check_keys(keys, motion.frames())?;
    let fps = models.prior.config().fps;
    if (motion.fps - fps).abs() > 1e-3 {
        return Err(FitError::Input(format!(
            "the motion runs at {} fps; the prior works at {fps} fps (resample first)",
            motion.fps
        )));
    }
    let mut known = vec![false; motion.frames()];
    for &k in keys {
        known[k] = true;
    }
    Ok(known)
}

/// [`inbetween`] with stage 1's motion given: `start` (the frames of
/// `motion`, canonical skeleton) is where stage 2 reads phase and latents and
/// stage 3 starts; only its frames from the first key to the last are read.
/// With an `anchor` (the frames of `motion`), its poses are observed too.
pub fn inbetween_from(
    models: &Models,
    motion: &Motion,
    keys: &[usize],
    start: &Motion,
    anchor: Option<Anchor>,
    config: &InbetweenConfig,
    control: &mut Control,
) -> Result<FitOutput> {
    let known = check_inbetween(models, motion, keys)?;
    if start.frames() != motion.frames() {
        return Err(FitError::Input(format!(
            "the start has {} frames, the motion {}",
            start.frames(),
            motion.frames()
        )));
    }
    // Frames before the first key and after the last are not in-between: fit the keyed span.
    let (first, last) = (keys[0], *keys.last().expect("≥ 2 keys"));
    let span = motion.slice(first, last + 1)?;
    let span_keys: Vec<usize> = keys.iter().map(|k| k - first).collect();
    let weight: Vec<f32> = known[first..=last]
        .iter()
        .map(|k| if *k { 1.0 } else { 0.0 })
        .collect();
    let mut obs = full_poses(&span, &weight)?;
    if let Some(a) = anchor {
        if a.motion.frames() != motion.frames() {
            return Err(FitError::Input(format!(
                "the anchor has {} frames, the motion {}",
                a.motion.frames(),
                motion.frames()
            )));
        }
        let m = a.motion.slice(first, last + 1)?;
        obs = anchored(&obs, &Anchor { motion: &m, ..a })?;
    }
    let stage1 = start.slice(first, last + 1)?;
    let init = initialise(&models.prior, models.pae.as_ref(), &stage1)?;
    let result = stage3::run(
        &models.net,
        models.prior.stats(),
        &init,
        &obs,
        &config.stage3,
        control,
    )?;
    let decoded =
        phasemp_prior::state::decode(&result.states, result.start, span.skeleton.clone())?;
    let mut fitted = super::follow_positions(&decoded, &result.world, super::FOLLOW_ITERATIONS)?;
    enforce_keys(&mut fitted, &span, &span_keys)?;
    // Put the span back into the whole motion; outside it, hold the end keys.
    let mut out = motion.clone();
    let n = motion.joints();
    for t in 0..motion.frames() {
        let s = t.clamp(first, last) - first;
        for j in 0..n {
            out.translations[t * n + j] = fitted.translations[s * n + j];
            out.rotations[t * n + j] = fitted.rotations[s * n + j];
        }
    }
    let c = result.contacts.len() / span.frames();
    let p = init.phase.len() / span.frames();
    let frame_of = |t: usize| t.clamp(first, last) - first;
    Ok(FitOutput {
        motion: out,
        contacts: (0..motion.frames())
            .flat_map(|t| result.contacts[frame_of(t) * c..(frame_of(t) + 1) * c].to_vec())
            .collect(),
        phase: (0..motion.frames())
            .flat_map(|t| result.phase[frame_of(t) * p..(frame_of(t) + 1) * p].to_vec())
            .collect(),
        clips: result.clips,
        start: crate::learned::Start::Classical,
        candidates: vec![],
        network_share: None,
    })
}
