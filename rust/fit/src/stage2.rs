//! Stage 2 (seed D.2): the phase of the stage-1 motion through the PAE,
//! smoothed by the Eq. 10 rule in five passes, and the initial latents from
//! the encoder on consecutive frame pairs.

use phasemp_motion::Motion;
use phasemp_pae::{smooth_phase, PhaseModel, PhaseTrack, SMOOTH_BLEND, SMOOTH_PASSES};
use phasemp_prior::rollout::PriorModel;
use phasemp_prior::state::{encode, Placement, States};

use crate::error::Result;

/// What stage 3 starts from, for the whole motion.
#[derive(Clone, Debug)]
pub struct Initialisation {
    /// States of the stage-1 motion, raw units, `[frames * state_dim]`.
    pub states: States,
    /// Where its first frame stands.
    pub start: Placement,
    /// The smoothed phase track (empty for the no-phase prior).
    pub track: Option<PhaseTrack>,
    /// Normalised phase features, `[frames * phase_features]`.
    pub phase: Vec<f32>,
    /// Latents `z_1 … z_{frames−1}` from the encoder, `[(frames − 1) * latent]`.
    pub latents: Vec<f32>,
}

/// Runs stage 2 on `motion` (canonical skeleton, the prior's frame rate).
/// `pae` is needed when the prior reads phase.
pub fn initialise(
    prior: &PriorModel,
    pae: Option<&PhaseModel>,
    motion: &Motion,
) -> Result<Initialisation> {
    let (states, start) = encode(motion)?;
    let frames = states.frames();
    let (track, phase) = if prior.config().uses_phase() {
        let pae = pae.ok_or(crate::error::FitError::Input(
            "a phase-conditioned prior needs the PAE".into(),
        ))?;
        let mut track = phase_of(pae, motion)?;
        smooth_phase(&mut track, SMOOTH_PASSES, SMOOTH_BLEND);
        let raw: Vec<f32> = (0..frames)
            .flat_map(|t| track.network_features(t))
            .collect();
        (Some(track), raw)
    } else {
        (None, Vec::new())
    };
    // The prior model normalises raw features itself; the kernels read normalised ones.
    let latents = prior.posterior_latents(&states, &phase)?;
    let mut phase = phase;
    let p = prior.config().phase_features;
    if p > 0 {
        for f in phase.chunks_mut(p) {
            prior.stats().normalise_phase(f);
        }
    }
    Ok(Initialisation {
        states,
        start,
        track,
        phase,
        latents,
    })
}

/// The PAE's phase of `motion`; a motion shorter than the PAE's shortest
/// input is lengthened by holding its first and last poses (split evenly
/// before and after), and the track cut back to its frames.
fn phase_of(pae: &PhaseModel, motion: &Motion) -> Result<PhaseTrack> {
    let min = pae.min_frames_at(motion.fps);
    let frames = motion.frames();
    if frames >= min {
        return Ok(pae.extract_phase(motion)?);
    }
    let before = (min - frames).div_ceil(2);
    let n = motion.joints();
    let mut long = Motion::rest(motion.skeleton.clone(), motion.fps, min);
    for t in 0..min {
        let s = t.saturating_sub(before).min(frames - 1);
        long.translations[t * n..(t + 1) * n]
            .copy_from_slice(&motion.translations[s * n..(s + 1) * n]);
        long.rotations[t * n..(t + 1) * n].copy_from_slice(&motion.rotations[s * n..(s + 1) * n]);
    }
    Ok(pae.extract_phase(&long)?.slice(before, before + frames))
}
