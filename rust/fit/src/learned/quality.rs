//! The learned fit per task, in either [`Mode`]: the network alone (fast),
//! or PhaseMP from the network's start (quality) — stages 2 and 3 run from
//! each candidate start (the network's answer, and the classical start the
//! seed's fit uses) and the result whose energy (Eq. 1, summed over the
//! clips, the same observations for every candidate) is lowest is kept.
//! Quality's energy also observes the network's answer at every frame with
//! a small weight ([`super::NetworkConfig::anchor_weight`]): without it the
//! prior's MAP pulls both candidates towards its typical motion and the
//! energy picks the curve's (keys K = 30, val's first 20 windows: 69.2 mm
//! against the network's 46.6; with the anchor at 0.03, 44.6).
//!
//! Every motion is on the canonical skeleton at the prior's frame rate.

use phasemp_completion::contact::{contacts, plant_feet, PlantConfig};
use phasemp_eval::baselines::butterworth_motion;
use phasemp_motion::blend::blend_global;
use phasemp_motion::Motion;

use super::network::{put_keys, Network};
use super::{Mode, Start};
use crate::control::Control;
use crate::energy::Observations;
use crate::error::{FitError, Result};
use crate::models::Models;
use crate::stage1;
use crate::tasks::denoise::{check_denoise, denoise_from};
use crate::tasks::inbetween::{check_inbetween, inbetween_from, key_curve};
use crate::tasks::observed::{check_fit_observed, fit_observed_from};
use crate::tasks::{DenoiseConfig, FitOutput, InbetweenConfig, ObservedConfig};

/// One start of a quality fit and where stage 3 took it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    pub start: Start,
    /// The energy of stage 3's result from it, summed over the clips.
    pub energy: f64,
    /// Stage 3 diverged in some clip from this start.
    pub diverged: bool,
}

/// The network's answer as a fit's output (no stage 3: no clips, no phase),
/// its progress reported done.
fn fast_output(motion: Motion, control: &mut Control) -> Result<FitOutput> {
    control.tick(1, 1)?;
    Ok(FitOutput {
        contacts: contacts(&motion, &PlantConfig::default()),
        motion,
        phase: vec![],
        clips: vec![],
        start: Start::Network,
        candidates: vec![],
        network_share: None,
    })
}

/// Stage 3's `refined` result keeping the share `keep` of the network's
/// `answer` ([`super::NetworkConfig::quality_keep`],
/// [`super::NetworkConfig::quality_keep_fills`],
/// [`super::NetworkConfig::quality_keep_lift`]); keys come back only to
/// rounding (the caller puts them back).
fn keep_network(answer: &Motion, refined: Motion, keep: f32) -> Result<Motion> {
    if keep <= 0.0 {
        return Ok(refined);
    }
    Ok(blend_global(&refined, answer, keep)?)
}

/// Runs `fit` from each start, `control` reporting over all of them, and
/// keeps the lowest-energy result (its `start` and every candidate's energy
/// set). A start that diverged loses to one that did not.
pub fn pick(
    starts: Vec<(Start, Motion)>,
    control: &mut Control,
    mut fit: impl FnMut(&Motion, &mut Control) -> Result<FitOutput>,
) -> Result<FitOutput> {
    let n = starts.len();
    let mut results: Vec<(Start, FitOutput)> = Vec::with_capacity(n);
    for (i, (start, motion)) in starts.into_iter().enumerate() {
        let cancel = control.cancel;
        let outer = &mut control.progress;
        let mut report = |done: usize, total: usize| {
            if let Some(p) = outer.as_mut() {
                p(i * total + done, n * total);
            }
        };
        let mut part = Control {
            cancel,
            progress: Some(&mut report),
        };
        results.push((start, fit(&motion, &mut part)?));
    }
    let candidates: Vec<Candidate> = results
        .iter()
        .map(|(start, out)| Candidate {
            start: *start,
            energy: out.clips.iter().map(|c| c.best.total()).sum(),
            diverged: out.diverged(),
        })
        .collect();
    let best = (0..n)
        .min_by(|&a, &b| {
            let key = |c: &Candidate| (c.diverged || !c.energy.is_finite(), c.energy);
            let (ka, kb) = (key(&candidates[a]), key(&candidates[b]));
            ka.0.cmp(&kb.0).then(ka.1.total_cmp(&kb.1))
        })
        .ok_or_else(|| FitError::Input("no start to fit from".into()))?;
    let (start, mut out) = results.swap_remove(best);
    out.start = start;
    out.candidates = candidates;
    Ok(out)
}

/// Fills the frames between `keys` of `motion` (only the key frames are
/// read); the keys come back exactly. Fast: the network's in-between (frames
/// outside the keys predicted too); quality: the frames outside hold the end keys.
pub fn inbetween(
    models: &Models,
    network: &Network,
    motion: &Motion,
    keys: &[usize],
    mode: Mode,
    config: &InbetweenConfig,
    control: &mut Control,
) -> Result<FitOutput> {
    let known = check_inbetween(models, motion, keys)?;
    control.tick(0, 1)?;
    let learned = network.inbetween(motion, &known)?;
    // Keeping all of the network's answer leaves nothing for stage 3 to do.
    if mode == Mode::Fast || network.config.quality_keep >= 1.0 {
        return fast_output(learned, control);
    }
    let curve = key_curve(motion, &known, config.stage1)?;
    let anchor = network.anchor(&learned);
    let mut out = pick(
        vec![(Start::Network, learned.clone()), (Start::Classical, curve)],
        control,
        |start, c| inbetween_from(models, motion, keys, start, anchor, config, c),
    )?;
    out.motion = keep_network(&learned, out.motion, network.config.quality_keep)?;
    put_keys(&mut out.motion, motion, &known);
    if let Some(plant) = &network.config.plant {
        // Stage 3 lets planted feet drift again; the keys stay as they are.
        plant_feet(&mut out.motion, &known, plant);
    }
    Ok(out)
}

/// Denoises `motion` (≥ 2 frames). Where the network is unsure it falls
/// back to the classical filter, and quality mode has one start. Quality
/// runs stage 3 only where the network is unsure (its share below 1,
/// [`super::network::Denoised::network_share`]), and its result takes the
/// filter's part of the fast answer (by [`blend_global`]): where the network
/// is sure, its answer is quality's too. Stage 3 from it made 167 of val's
/// 180 jitter windows worse (whole val 11.19 → 13.36 mm, network e73d547,
/// `phasemp eval denoise --variant jitter --method completion,quality
/// --iterations 35`); with both rules whole val jitter / spikes 11.14 /
/// 15.12 mm (fast 11.19 / 15.15), the unseen style (dataset-1) 14.55 /
/// 22.19 (fast 15.30 / 23.22; stage 3 on unsure windows alone, kept whole,
/// 11.65 / 16.09 and 14.70 / 22.65).
pub fn denoise(
    models: &Models,
    network: &Network,
    motion: &Motion,
    mode: Mode,
    config: &DenoiseConfig,
    control: &mut Control,
) -> Result<FitOutput> {
    check_denoise(models, motion)?;
    control.tick(0, 1)?;
    let learned = network.denoise(motion)?;
    let share = Some(learned.network_share);
    if mode == Mode::Fast || learned.network_share >= 1.0 {
        let fell_back = learned.fell_back();
        let mut out = fast_output(learned.motion, control)?;
        if fell_back {
            out.start = Start::Classical;
        }
        out.network_share = share;
        return Ok(out);
    }
    let filtered = butterworth_motion(motion, config.cutoff_hz, 4)
        .map_err(|e| FitError::Input(e.to_string()))?;
    if learned.fell_back() {
        let mut out = pick(vec![(Start::Classical, filtered)], control, |start, c| {
            denoise_from(models, motion, start, None, config, c)
        })?;
        out.network_share = share;
        return Ok(out);
    }
    let anchor = network.anchor(&learned.motion);
    let mut out = pick(
        vec![
            (Start::Network, learned.motion.clone()),
            (Start::Classical, filtered),
        ],
        control,
        |start, c| denoise_from(models, motion, start, anchor, config, c),
    )?;
    out.network_share = share;
    if let Some(hz) = network.config.smooth_noisy_hz {
        // The network's own low-pass: stage 3 leaves a high-frequency residue too.
        out.motion =
            butterworth_motion(&out.motion, hz, 4).map_err(|e| FitError::Input(e.to_string()))?;
    }
    // Stage 3 takes the filter's part of the fast answer: as much of the
    // network's answer is kept as the network is sure of.
    out.motion = blend_global(&learned.motion, &out.motion, 1.0 - learned.network_share)?;
    Ok(out)
}

/// A motion fitted to `obs` (canonical joints at `fps`): 3D positions
/// (`noisy`: they carry noise, as markers do; trackers do not) or 2D keypoints.
pub fn fit_observed(
    models: &Models,
    network: &Network,
    obs: &Observations,
    fps: f32,
    noisy: bool,
    mode: Mode,
    config: &ObservedConfig,
    control: &mut Control,
) -> Result<FitOutput> {
    check_fit_observed(models, obs, fps)?;
    control.tick(0, 1)?;
    // The share of the network's answer kept: fills of noisy markers and
    // lifts of keypoints keep some; trackers none.
    let keep = if obs.keypoints.is_some() {
        network.config.quality_keep_lift
    } else if noisy {
        network.config.quality_keep_fills
    } else {
        0.0
    };
    if mode == Mode::Fast || keep >= 1.0 {
        let learned = network.observed(obs, fps, noisy)?;
        return fast_output(learned, control);
    }
    let guess = stage1::initial_guess(obs, fps)?;
    let (fitted1, _) = stage1::fit(&guess, obs, &config.stage1, &mut Control::none())?;
    // The network reads the same lift of keypoints: fit stage 1 once.
    let same = *network.stage1_config(obs) == config.stage1;
    let learned = network.observed_with_lift(obs, fps, noisy, same.then_some(&fitted1))?;
    let anchor = network.anchor(&learned);
    let mut out = pick(
        vec![
            (Start::Network, learned.clone()),
            (Start::Classical, fitted1),
        ],
        control,
        |start, c| fit_observed_from(models, obs, fps, start, anchor, config, c),
    )?;
    // The network's own last pass: stage 3 meets what is observed less closely
    // than stage 1's energy does. The network's answer had it already.
    out.motion = network.refined(out.motion, obs, noisy)?;
    out.motion = keep_network(&learned, out.motion, keep)?;
    Ok(out)
}
