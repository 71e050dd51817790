//! Stage 3 from the prior's own rollouts (`--prior-starts`): its mean
//! rollout and samples from the curve's (or the capture's) first state,
//! optionally warped to both keys, each refined by stage 3; the
//! lowest-energy and the closest result against stage 3 from the curve.

use phasemp_fit::models::Models;
use phasemp_fit::stage2;
use phasemp_fit::tasks::InbetweenConfig;
use phasemp_motion::dataset::Clip;

use crate::stage3_fits::fit_scored;
use crate::windows::{joint_mm, keyed_windows};

/// The options of `--prior-starts`.
pub struct StartOptions {
    /// `--samples`: rollouts per window (the mean, then draws).
    pub samples: usize,
    /// `--temperature` of the draws.
    pub temperature: f32,
    /// `--warp`: each rollout is warped to pass through both keys.
    pub warp: bool,
    /// `--with-capture`: also count where stage 3 from the capture ends lower.
    pub oracle_too: bool,
    /// `--capture-phase`: the rollouts read the capture's phase.
    pub phase_source: bool,
    /// `--capture-state`: the rollouts start from the capture's first state.
    pub state_source: bool,
}

/// The raw (not normalised) phase features stage 2 gives `motion`.
fn raw_phase_of(
    models: &Models,
    motion: &phasemp_motion::Motion,
) -> Result<Vec<f32>, Box<dyn std::error::Error>> {
    let init = stage2::initialise(&models.prior, models.pae.as_ref(), motion)?;
    Ok(match &init.track {
        Some(track) => (0..motion.frames())
            .flat_map(|t| track.network_features(t))
            .collect(),
        None => Vec::new(),
    })
}

/// Motions the prior itself makes from the first frame of `state_from`
/// (its state, velocities included) under `raw_phase` (raw features per
/// frame): its mean rollout, then `samples − 1` draws at `temperature`.
fn prior_starts(
    models: &Models,
    state_from: &phasemp_motion::Motion,
    raw_phase: &[f32],
    samples: usize,
    temperature: f32,
    seed: u64,
) -> Result<Vec<phasemp_motion::Motion>, Box<dyn std::error::Error>> {
    use rand::SeedableRng;
    let (states, start) = phasemp_prior::state::encode(state_from)?;
    let frames = state_from.frames();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(samples);
    for k in 0..samples {
        let t = if k == 0 { 0.0 } else { temperature };
        let r = models
            .prior
            .sample(states.frame(0), raw_phase, frames, t, &mut rng)?;
        out.push(phasemp_prior::state::decode(
            &r.states,
            start,
            state_from.skeleton.clone(),
        )?);
    }
    Ok(out)
}

/// `--prior-starts M`: on the first `m` windows, stage 3 from the curve and
/// from the prior's rollouts; prints how far the starts, the lowest-energy
/// result and the closest result lie from the capture.
pub fn stage3_from_rollouts(
    models: &Models,
    clips: &[Clip],
    span: usize,
    m: usize,
    options: &StartOptions,
) -> Result<(), Box<dyn std::error::Error>> {
    let &StartOptions {
        samples,
        temperature,
        warp,
        oracle_too,
        phase_source,
        state_source,
    } = options;
    let cfg = InbetweenConfig::default();
    let (mut from_curve, mut picked, mut oracle, mut chose_prior, mut done) =
        (0.0, 0.0, 0.0, 0usize, 0usize);
    let mut starts_mm = 0.0;
    let mut capture_lowest = 0usize;
    for kw in keyed_windows(clips, span, m)? {
        let (window, curve, obs) = (&kw.capture, &kw.curve, &kw.keys);
        let base = fit_scored(models, window, curve, obs, &cfg)?;
        let mut best = base;
        let mut closest = base.1;
        let state_from = if state_source { window } else { curve };
        let raw = raw_phase_of(models, if phase_source { window } else { curve })?;
        let starts = prior_starts(models, state_from, &raw, samples, temperature, done as u64)?;
        for start in starts {
            let start = if warp {
                phasemp_motion::keyed::warp_to_keys(&start, curve, &[0, span])
            } else {
                start
            };
            starts_mm += joint_mm(&start.global_positions(), &window.global_positions());
            let r = fit_scored(models, window, &start, obs, &cfg)?;
            closest = closest.min(r.1);
            if r.0 < best.0 {
                best = r;
            }
        }
        if oracle_too {
            let own = fit_scored(models, window, window, obs, &cfg)?;
            capture_lowest += usize::from(own.0 < best.0);
        }
        chose_prior += usize::from(best.0 < base.0);
        from_curve += base.1;
        picked += best.1;
        oracle += closest;
        done += 1;
    }
    let q = done.max(1) as f64;
    println!("stage 3 of in-betweening from the curve and from {samples} of the prior's own rollouts (mean, then temperature {temperature}), {done} windows, mm from the capture:");
    let how = format!(
        "{}{}{}",
        if warp {
            "warped to both keys"
        } else {
            "as rolled out"
        },
        if phase_source {
            ", the capture's phase"
        } else {
            ""
        },
        if state_source {
            ", from the capture's first state"
        } else {
            ""
        },
    );
    println!(
        "  the starts ({how}) themselves {:.2}",
        starts_mm / (q * samples as f64)
    );
    println!("  from the curve {:.2}; the lowest-energy result {:.2} (a rollout's in {chose_prior}); the closest result {:.2}", from_curve / q, picked / q, oracle / q);
    if oracle_too {
        println!("  stage 3 from the capture ends lower than every one of these in {capture_lowest} windows");
    }
    Ok(())
}
