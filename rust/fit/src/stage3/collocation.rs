//! Stage 3 by collocation: the energies of [`super`] with every
//! frame's state a free variable, and the prior's dynamics as a penalty,
//! `ρ·Σ_t |x̂_t − x_t|²` with `x̂_t = x_{t−1} + a + b ⊙ Δ̂(x_{t−1}, z_t, P_t)`
//! (normalised state units), next to `−log p(z_t | x_{t−1}, P_t)`.
//!
//! Why: the seed optimises `x_0` and `z_{1:T}` through the whole rollout
//! ("shooting"). With an earlier decoder (ω₀ = 60) a change of the state grew
//! about 300× per frame, so a 90-frame rollout drifted far from the stage-1
//! motion and its exact gradient overflowed; with the shipped priors a
//! rollout no longer amplifies a change of its start, but it still drifts
//! from the motion it starts on (docs/fit.md, "Collocation and shooting"), and
//! shooting lands far behind collocation on val. Collocation (multiple
//! shooting with one-frame segments, a standard remedy for stiff dynamics)
//! keeps each frame's decoder step local:
//! the optimisation starts at the stage-1 motion, the observations and the
//! learned dynamics pull on each state directly, and no gradient crosses
//! more than one step. As `ρ` grows the result tends to a rollout of the
//! prior, i.e. to the seed's parameterisation.
//!
//! Clips of `schedule.clip_frames` frames (ending on a key where one is near:
//! [`super::clips::clip_spans`]), each starting from the last frame of the
//! one before (held fixed); every variable moves for
//! `schedule.iterations_per_clip()` iterations (no warm-up is needed: there
//! is no rollout to stabilise). The best iterate is kept; a non-finite or
//! exploding energy stops the clip there.

use phasemp_prior::stats::NormStats;

use super::clips::{clips_of, ClipReport, ResultWriter, Stage3Result};
use super::config::Stage3Config;
use crate::control::Control;
use crate::energy::{evaluate, Observations, Terms};
use crate::error::{FitError, Result};
use crate::kernels::{FrozenPrior, Gradients, Unroll};
use crate::optim::adam::Adam;
use crate::stage2::Initialisation;

/// Adds `ρ·Σ |x̂_t − x_t|²` of the last [`Unroll::forward_free`] to `terms` and its
/// gradients to `g.states` (free states) and `g.predicted` (predictions).
pub fn dynamics_term(u: &Unroll, sd: usize, rho: f32, terms: &mut Terms, g: &mut Gradients) {
    for t in 1..=u.steps {
        let predicted = u.predicted(t);
        let state = &u.states[t * sd..(t + 1) * sd];
        for k in 0..sd {
            let r = predicted[k] - state[k];
            terms.dynamics += (rho * r * r) as f64;
            g.predicted[(t - 1) * sd + k] += 2.0 * rho * r;
            g.states[t * sd + k] -= 2.0 * rho * r;
        }
    }
}

/// Runs collocation over the whole motion of `init`; `obs` covers the same frames.
pub fn run(
    net: &FrozenPrior,
    stats: &NormStats,
    init: &Initialisation,
    obs: &Observations,
    cfg: &Stage3Config,
    rho: f32,
    control: &mut Control,
) -> Result<Stage3Result> {
    let (sd, l, p) = (net.state_dim(), net.latent(), net.phase_features());
    let fps = init.states.fps;
    let s = cfg.schedule;
    let spans = clips_of(init, obs, &s)?;
    if !(rho.is_finite() && rho >= 0.0) {
        return Err(FitError::Input(format!(
            "the dynamics weight must be ≥ 0, not {rho}"
        )));
    }
    let clips = spans.len();
    let iterations = s.iterations_per_clip();
    let total_iterations = clips * iterations;
    let mut done = 0usize;

    let mut normalised = init.states.values.clone();
    for frame in normalised.chunks_mut(sd) {
        stats.normalise_state(frame);
    }
    let mut result = ResultWriter::new(net, init);
    let mut start = init.start;

    for (k, &(first, last)) in spans.iter().enumerate() {
        let steps = last - first;
        if steps == 0 {
            break;
        }
        let mut x = normalised[first * sd..(last + 1) * sd].to_vec();
        let mut z = init.latents[first * l..last * l].to_vec();
        let target = &init.phase[first * p..(last + 1) * p];
        let mut phase = target.to_vec();
        // Frame 0 of the clip moves only in the first clip.
        let free: Vec<bool> = (0..x.len()).map(|i| k == 0 || i >= sd).collect();
        let (mut dx, mut dz, mut dp) = (
            vec![0.0f32; x.len()],
            vec![0.0f32; z.len()],
            vec![0.0f32; phase.len()],
        );
        let mut adam_x = Adam::new(x.len(), cfg.state_rate);
        let mut adam_z = Adam::new(z.len(), cfg.latent_rate);
        let mut adam_p = Adam::new(phase.len(), cfg.phase_rate);
        let mut u = Unroll::new(net, steps);
        let mut g = u.gradients(net);
        // The best iterate's energy and terms, and its variables (copied in
        // place: nothing is allocated per iteration).
        let mut best: Option<(f64, Terms)> = None;
        let (mut best_x, mut best_z, mut best_p) = (x.clone(), z.clone(), phase.clone());
        let (mut initial, mut diverged, mut reference) = (Terms::default(), false, f64::NAN);
        let score = |u: &mut Unroll, g: &mut Gradients, x: &[f32], z: &[f32], phase: &[f32]| {
            u.forward_free(net, stats, x, z, phase, start, fps);
            let mut terms = evaluate(u, net, stats, obs, first, z, phase, target, &cfg.weights, g);
            dynamics_term(u, sd, rho, &mut terms, g);
            terms
        };
        for it in 0..=iterations {
            if it < iterations {
                control.tick(done, total_iterations)?;
                done += 1;
            }
            let terms = score(&mut u, &mut g, &x, &z, &phase);
            let total = terms.total();
            if it == 0 {
                initial = terms;
                reference = total;
            }
            if cfg.diverged(total, reference) {
                diverged = it > 0 || !total.is_finite();
                break;
            }
            if best.as_ref().is_none_or(|b| total < b.0) {
                best = Some((total, terms));
                best_x.copy_from_slice(&x);
                best_z.copy_from_slice(&z);
                best_p.copy_from_slice(&phase);
            }
            if it == iterations {
                break;
            }
            u.backward_free(
                net,
                stats,
                &g,
                fps,
                cfg.through_network,
                &mut dx,
                &mut dz,
                &mut dp,
            );
            adam_x.step(&mut x, &dx, Some(&free));
            adam_z.step(&mut z, &dz, None);
            if cfg.phase_rate > 0.0 {
                adam_p.step(&mut phase, &dp, None);
            }
        }
        let (_, best_terms) = best.ok_or_else(|| {
            FitError::Input("the energy was not finite at the first iterate (NaN in the observations or the initialisation?)".into())
        })?;
        score(&mut u, &mut g, &best_x, &best_z, &best_p);
        normalised[first * sd..(last + 1) * sd].copy_from_slice(&best_x);
        let report = ClipReport {
            first_frame: first,
            frames: steps + 1,
            initial,
            best: best_terms,
            diverged,
        };
        start = result.write(&u, &best_p, report);
    }
    control.tick(total_iterations, total_iterations)?;
    Ok(result.finish())
}
