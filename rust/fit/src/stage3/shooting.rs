//! Shooting, the seed's formulation (D.3, D.5): optimise `x_0` and `z_{1:T}`
//! through the prior over clips of 90 frames ([`super::clips::clip_spans`]),
//! each clip starting from the last frame of the one before. Per clip, the
//! default schedule: the first 15 frames for 30 iterations (`x_0` and their
//! latents), then the latents alone for 25, then everything for 15. The phase
//! features the rollout reads are refined with the latents every iteration
//! (gradient steps held near stage 2's phase by the phase term). Adam, or
//! L-BFGS with a strong-Wolfe line search ([`crate::optim::lbfgs`]); the best
//! iterate of the full-clip iterations is kept, and a non-finite or exploding
//! energy stops the clip there.

use phasemp_prior::state::Placement;
use phasemp_prior::stats::NormStats;

use super::clips::{clips_of, ClipReport, ResultWriter, Stage3Result};
use super::config::{Optimiser, Stage3Config};
use crate::control::Control;
use crate::energy::{evaluate, Observations, Terms};
use crate::error::{FitError, Result};
use crate::kernels::{FrozenPrior, Gradients, Unroll};
use crate::optim::adam::Adam;
use crate::stage2::Initialisation;

/// A scored iterate: total energy, its terms, `x_0`, latents, phase features.
type Iterate = (f64, Terms, Vec<f32>, Vec<f32>, Vec<f32>);

/// Runs shooting over the whole motion of `init`; `obs` covers the same frames.
pub fn run(
    net: &FrozenPrior,
    stats: &NormStats,
    init: &Initialisation,
    obs: &Observations,
    cfg: &Stage3Config,
    control: &mut Control,
) -> Result<Stage3Result> {
    let (sd, l, p) = (net.state_dim(), net.latent(), net.phase_features());
    let fps = init.states.fps;
    let s = cfg.schedule;
    let spans = clips_of(init, obs, &s)?;
    if s.warm_frames == 0 {
        return Err(FitError::Input("warm_frames must be ≥ 1".into()));
    }
    let clips = spans.len();
    let per_clip = match cfg.optimiser {
        Optimiser::Adam => s.iterations_per_clip(),
        Optimiser::Lbfgs { evaluations } => evaluations.max(3),
    };
    let total_iterations = clips * per_clip;
    let mut done = 0usize;

    let mut result = ResultWriter::new(net, init);
    let mut x0: Vec<f32> = init.states.frame(0).to_vec();
    stats.normalise_state(&mut x0);
    let mut start = init.start;

    for (k, &(first, last)) in spans.iter().enumerate() {
        let steps = last - first;
        if steps == 0 {
            break;
        }
        let free_x0 = k == 0;
        let mut z = init.latents[first * l..last * l].to_vec();
        let target = &init.phase[first * p..(last + 1) * p];
        let mut phase = target.to_vec();
        let clip = ClipProblem {
            net,
            stats,
            obs,
            cfg,
            first,
            steps,
            start,
            fps,
            target,
            free_x0,
        };
        let (bx, bz, bp, initial, best_terms, diverged) = if let Optimiser::Lbfgs { evaluations } =
            cfg.optimiser
        {
            let (initial, best_terms) = clip.lbfgs(
                evaluations.max(3),
                &mut x0,
                &mut z,
                &mut phase,
                control,
                &mut done,
                total_iterations,
            )?;
            let diverged = !best_terms.total().is_finite();
            (x0.clone(), z, phase, initial, best_terms, diverged)
        } else {
            let mut dp = vec![0.0f32; phase.len()];
            let (mut dx, mut dz) = (vec![0.0f32; sd], vec![0.0f32; z.len()]);
            // Warm-up on the first frames.
            let warm = s.warm_frames.min(steps);
            let mut adam_x = Adam::new(sd, cfg.state_rate);
            let mut adam_z = Adam::new(warm * l, cfg.latent_rate);
            let mut adam_p = Adam::new((warm + 1) * p, cfg.phase_rate);
            let mut u = Unroll::new(net, warm);
            let mut g = u.gradients(net);
            for _ in 0..s.warm_iterations {
                control.tick(done, total_iterations)?;
                done += 1;
                let wp = (warm + 1) * p;
                let terms = clip.score(&mut u, &mut g, &x0, &z[..warm * l], &phase[..wp]);
                if !terms.total().is_finite() {
                    break;
                }
                u.backward(
                    net,
                    stats,
                    &g,
                    fps,
                    cfg.through_network,
                    &mut dx,
                    &mut dz[..warm * l],
                    &mut dp[..wp],
                );
                if free_x0 {
                    adam_x.step(&mut x0, &dx, None);
                }
                adam_z.step(&mut z[..warm * l], &dz[..warm * l], None);
                if cfg.phase_rate > 0.0 {
                    adam_p.step(&mut phase[..wp], &dp[..wp], None);
                }
            }
            let mut adam_x = Adam::new(sd, cfg.state_rate);
            let mut adam_z = Adam::new(z.len(), cfg.latent_rate);
            let mut adam_p = Adam::new(phase.len(), cfg.phase_rate);

            // The whole clip: latents alone, then everything.
            let mut u = Unroll::new(net, steps);
            let mut g = u.gradients(net);
            let mut best: Option<Iterate> = None;
            let mut initial = Terms::default();
            let mut diverged = false;
            let mut reference = f64::NAN;
            for it in 0..s.latent_iterations + s.joint_iterations {
                control.tick(done, total_iterations)?;
                done += 1;
                let terms = clip.score(&mut u, &mut g, &x0, &z, &phase);
                let total = terms.total();
                if it == 0 {
                    initial = terms;
                    reference = total;
                }
                if cfg.diverged(total, reference) {
                    diverged = true;
                    break;
                }
                if best.as_ref().is_none_or(|b| total < b.0) {
                    best = Some((total, terms, x0.clone(), z.clone(), phase.clone()));
                }
                if it == s.latent_iterations {
                    adam_z.reset();
                    adam_p.reset();
                }
                u.backward(
                    net,
                    stats,
                    &g,
                    fps,
                    cfg.through_network,
                    &mut dx,
                    &mut dz,
                    &mut dp,
                );
                if free_x0 && it >= s.latent_iterations {
                    adam_x.step(&mut x0, &dx, None);
                }
                adam_z.step(&mut z, &dz, None);
                if cfg.phase_rate > 0.0 {
                    adam_p.step(&mut phase, &dp, None);
                }
            }
            // The last iterate, if it was never scored, gets one more evaluation.
            if !diverged {
                let terms = clip.score(&mut u, &mut g, &x0, &z, &phase);
                if terms.total().is_finite() && best.as_ref().is_none_or(|b| terms.total() < b.0) {
                    best = Some((terms.total(), terms, x0.clone(), z.clone(), phase.clone()));
                }
            }
            let (_, best_terms, bx, bz, bp) = best.ok_or_else(|| FitError::Input("the energy was not finite at the first iterate (NaN in the observations or the initialisation?)".into()))?;
            (bx, bz, bp, initial, best_terms, diverged)
        };
        let mut u = Unroll::new(net, steps);
        u.forward(net, stats, &bx, &bz, &bp, start, fps);
        let report = ClipReport {
            first_frame: first,
            frames: steps + 1,
            initial,
            best: best_terms,
            diverged,
        };
        // The next clip starts from this clip's last frame.
        start = result.write(&u, &bp, report);
        x0.copy_from_slice(&u.states[steps * sd..]);
    }
    control.tick(total_iterations, total_iterations)?;
    Ok(result.finish())
}

/// One clip of shooting: what its energy reads, for Adam and L-BFGS. L-BFGS
/// sees the variables `[x_0 (when free), z_{1:n}, P_{0:n}]` (phase only with
/// a phase rate > 0) of the first `n` steps packed into one vector.
struct ClipProblem<'a> {
    net: &'a FrozenPrior,
    stats: &'a NormStats,
    obs: &'a Observations,
    cfg: &'a Stage3Config,
    first: usize,
    steps: usize,
    start: Placement,
    fps: f32,
    target: &'a [f32],
    free_x0: bool,
}

impl ClipProblem<'_> {
    /// The seed's schedule in three L-BFGS runs: the first `warm_frames`
    /// (`x_0` and their latents), the latents alone, then everything, the
    /// `evaluations` split in the schedule's proportions. Leaves the result
    /// in `x0`, `z`, `phase`; returns the energy terms at the start of the
    /// whole clip and at the result.
    #[allow(clippy::too_many_arguments)]
    fn lbfgs(
        &self,
        evaluations: usize,
        x0: &mut [f32],
        z: &mut [f32],
        phase: &mut [f32],
        control: &mut Control,
        done: &mut usize,
        total: usize,
    ) -> Result<(Terms, Terms)> {
        let s = self.cfg.schedule;
        let parts = s.with_iterations(evaluations);
        let warm = s.warm_frames.min(self.steps);
        self.part(
            warm,
            true,
            parts.warm_iterations,
            x0,
            z,
            phase,
            control,
            done,
            total,
        )?;
        let initial = self.terms(self.steps, x0, z, phase);
        self.part(
            self.steps,
            false,
            parts.latent_iterations,
            x0,
            z,
            phase,
            control,
            done,
            total,
        )?;
        self.part(
            self.steps,
            true,
            parts.joint_iterations,
            x0,
            z,
            phase,
            control,
            done,
            total,
        )?;
        Ok((initial, self.terms(self.steps, x0, z, phase)))
    }

    /// The energy of the rollout of the clip's first `n` steps from `x0`
    /// under latents `z` (`[n * l]`) and phase features `phase` (`[(n + 1) *
    /// p]`), its gradients left in `g`; `u` is an [`Unroll`] of `n` steps.
    fn score(
        &self,
        u: &mut Unroll,
        g: &mut Gradients,
        x0: &[f32],
        z: &[f32],
        phase: &[f32],
    ) -> Terms {
        u.forward(self.net, self.stats, x0, z, phase, self.start, self.fps);
        evaluate(
            u,
            self.net,
            self.stats,
            self.obs,
            self.first,
            z,
            phase,
            &self.target[..phase.len()],
            &self.cfg.weights,
            g,
        )
    }

    /// [`Self::score`] of the first `n` steps of the clip's variables.
    fn terms(&self, n: usize, x0: &[f32], z: &[f32], phase: &[f32]) -> Terms {
        let (l, p) = (self.net.latent(), self.net.phase_features());
        let mut u = Unroll::new(self.net, n);
        let mut g = u.gradients(self.net);
        self.score(&mut u, &mut g, x0, &z[..n * l], &phase[..(n + 1) * p])
    }

    /// One L-BFGS run over the first `n` steps; `with_x0`: `x_0` moves too
    /// (when the clip's start is free).
    #[allow(clippy::too_many_arguments)]
    fn part(
        &self,
        n: usize,
        with_x0: bool,
        evaluations: usize,
        x0: &mut [f32],
        z: &mut [f32],
        phase: &mut [f32],
        control: &mut Control,
        done: &mut usize,
        total: usize,
    ) -> Result<()> {
        if evaluations == 0 || n == 0 {
            return Ok(());
        }
        let (sd, l, p) = (
            self.net.state_dim(),
            self.net.latent(),
            self.net.phase_features(),
        );
        let nx = if with_x0 && self.free_x0 { sd } else { 0 };
        let (nz, np) = (
            n * l,
            if self.cfg.phase_rate > 0.0 {
                (n + 1) * p
            } else {
                0
            },
        );
        let mut vars: Vec<f64> = x0[..nx]
            .iter()
            .chain(&z[..nz])
            .chain(&phase[..np])
            .map(|v| *v as f64)
            .collect();
        let mut u = Unroll::new(self.net, n);
        let mut g = u.gradients(self.net);
        let (mut dx, mut dz, mut dp) = (
            vec![0.0f32; sd],
            vec![0.0f32; nz],
            vec![0.0f32; (n + 1) * p],
        );
        let (mut bx, mut bz, mut bp) =
            (x0.to_vec(), z[..nz].to_vec(), phase[..(n + 1) * p].to_vec());
        let opt = crate::optim::lbfgs::Lbfgs {
            max_evaluations: evaluations,
            ..crate::optim::lbfgs::Lbfgs::default()
        };
        opt.minimize(&mut vars, |v: &[f64], grad: &mut [f64]| -> Result<f64> {
            control.tick(*done, total)?;
            *done += 1;
            for (dst, src) in bx[..nx].iter_mut().zip(&v[..nx]) {
                *dst = *src as f32;
            }
            for (dst, src) in bz.iter_mut().zip(&v[nx..nx + nz]) {
                *dst = *src as f32;
            }
            for (dst, src) in bp[..np].iter_mut().zip(&v[nx + nz..]) {
                *dst = *src as f32;
            }
            let terms = self.score(&mut u, &mut g, &bx, &bz, &bp);
            let total = terms.total();
            if !total.is_finite() {
                return Ok(f64::INFINITY);
            }
            u.backward(
                self.net,
                self.stats,
                &g,
                self.fps,
                self.cfg.through_network,
                &mut dx,
                &mut dz,
                &mut dp,
            );
            for (dst, src) in grad
                .iter_mut()
                .zip(dx[..nx].iter().chain(&dz).chain(&dp[..np]))
            {
                *dst = *src as f64;
            }
            Ok(total)
        })?;
        for (dst, src) in x0[..nx].iter_mut().zip(&vars[..nx]) {
            *dst = *src as f32;
        }
        for (dst, src) in z[..nz].iter_mut().zip(&vars[nx..nx + nz]) {
            *dst = *src as f32;
        }
        for (dst, src) in phase[..np].iter_mut().zip(&vars[nx + nz..]) {
            *dst = *src as f32;
        }
        Ok(())
    }
}
