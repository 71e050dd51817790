//! Stage 3 (seed D.3, D.5): optimise `x_0` and `z_{1:T}` through the prior
//! over clips of 90 frames, each clip starting from the last frame of the one
//! before. Per clip, the default schedule: the first 15 frames for 30
//! iterations (`x_0` and their latents), then the latents alone for 25, then
//! everything for 15. The phase features the rollout reads are refined with
//! the latents every iteration (gradient steps held near stage 2's phase by
//! the phase term). Adam; the best iterate of the full-clip iterations is
//! kept, and a non-finite or exploding energy stops the clip there.

use phasemp_prior::state::{Placement, States, JOINTS};
use phasemp_prior::stats::NormStats;

use crate::adam::Adam;
use crate::control::Control;
use crate::energy::{evaluate, Observations, Terms, Weights};
use crate::error::{FitError, Result};
use crate::kernels::{FrozenPrior, Unroll};
use crate::stage2::Initialisation;

/// Iterations of each part of a clip's optimisation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Schedule {
    /// Frames per clip (the seed: 90).
    pub clip_frames: usize,
    /// Frames of the warm-up part (the seed: 15)…
    pub warm_frames: usize,
    /// …and its iterations (30).
    pub warm_iterations: usize,
    /// Iterations on the latents alone, `x_0` fixed (25).
    pub latent_iterations: usize,
    /// Iterations on everything (15).
    pub joint_iterations: usize,
}

impl Default for Schedule {
    fn default() -> Schedule {
        Schedule {
            clip_frames: 90,
            warm_frames: 15,
            warm_iterations: 30,
            latent_iterations: 25,
            joint_iterations: 15,
        }
    }
}

impl Schedule {
    pub fn iterations_per_clip(&self) -> usize {
        self.warm_iterations + self.latent_iterations + self.joint_iterations
    }

    /// This schedule with `total` iterations per clip (≥ 1), split between its
    /// three parts in its own proportions (the seed's 30 : 25 : 15); the last
    /// part gets what rounding leaves. Collocation moves every variable in
    /// every iteration, so there only the total counts.
    pub fn with_iterations(self, total: usize) -> Schedule {
        let total = total.max(1);
        let own = self.iterations_per_clip().max(1);
        let part = |n: usize| (n * total + own / 2) / own;
        let warm_iterations = part(self.warm_iterations).min(total);
        let latent_iterations = part(self.latent_iterations).min(total - warm_iterations);
        Schedule {
            warm_iterations,
            latent_iterations,
            joint_iterations: total - warm_iterations - latent_iterations,
            ..self
        }
    }
}

/// Settings of stage 3.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stage3Config {
    pub schedule: Schedule,
    pub weights: Weights,
    /// Adam step sizes of `x_0` (normalised state units), of the latents and
    /// of the phase features (normalised units; 0 keeps stage 2's phase).
    pub state_rate: f32,
    pub latent_rate: f32,
    pub phase_rate: f32,
    /// Share of the gradient passed back through the decoder's Jacobian with
    /// respect to the previous state (1 = exact; see
    /// [`crate::kernels::Unroll::backward`]).
    pub through_network: f32,
    /// An energy above this many times the clip's starting energy counts as divergence.
    pub divergence_factor: f64,
    pub formulation: Formulation,
    /// What moves the variables of shooting (collocation always uses Adam).
    pub optimiser: Optimiser,
}

/// The optimiser of shooting's stage 3.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Optimiser {
    /// Adam, one gradient step per iteration of the [`Schedule`].
    Adam,
    /// L-BFGS with a strong-Wolfe line search (HuMoR's stage 3, [`crate::lbfgs`]),
    /// `evaluations` energy-and-gradient evaluations per clip, split between the
    /// schedule's three parts in its proportions (30 : 25 : 15). It needs the
    /// exact gradient: pair it with `through_network = 1`.
    Lbfgs { evaluations: usize },
}

impl Stage3Config {
    /// The defaults every task shares (the seed's schedule, Adam steps of
    /// 0.01 / 0.05 / 0.02 for states, latents and phase, residual-path
    /// gradients, divergence at 100× the starting energy, collocation with
    /// dynamics weight 10) with a task's energy weights.
    pub fn with_weights(weights: Weights) -> Stage3Config {
        Stage3Config {
            schedule: Schedule::default(),
            weights,
            state_rate: 0.01,
            latent_rate: 0.05,
            phase_rate: 0.02,
            through_network: 0.0,
            divergence_factor: 100.0,
            formulation: Formulation::Collocation { dynamics: 10.0 },
            optimiser: Optimiser::Adam,
        }
    }

    /// The same with collocation's dynamics weight set to `dynamics`.
    pub fn with_dynamics(mut self, dynamics: f32) -> Stage3Config {
        self.formulation = Formulation::Collocation { dynamics };
        self
    }
}

/// How the motion is parameterised.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Formulation {
    /// The seed's: `x_0` and `z_{1:T}`, every later state from the rollout.
    Shooting,
    /// Every state free, with `dynamics·Σ |x̂_t − x_t|²` (normalised state
    /// units) tying each to the prior's prediction from the frame before
    /// ([`crate::collocation`]).
    Collocation { dynamics: f32 },
}

/// What stage 3 gives back.
#[derive(Clone, Debug)]
pub struct Stage3Result {
    /// Raw states of every frame.
    pub states: States,
    /// Where frame 0 stands (as the initialisation).
    pub start: Placement,
    /// `[frames * contacts]` contact probabilities (frame 0 copies frame 1).
    pub contacts: Vec<f32>,
    /// `[frames * phase_features]` the refined phase features the rollout read
    /// (normalised; frame 0 keeps stage 2's).
    pub phase: Vec<f32>,
    /// Per clip: energy terms at the start and at the returned iterate.
    pub clips: Vec<ClipReport>,
    /// `[frames * JOINTS]` the world joint positions the energies scored
    /// (from the states' position slices; the rotations of `states` agree
    /// with them only approximately, see [`crate::tasks::follow_positions`]).
    pub world: Vec<glam::Vec3>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClipReport {
    pub first_frame: usize,
    pub frames: usize,
    pub initial: Terms,
    pub best: Terms,
    /// The energy became non-finite or exploded; the best iterate was returned.
    pub diverged: bool,
}

/// The clips `(first, last)` (frames, `last` inclusive, each clip starting
/// where the one before ends) of a motion of `frames` frames: `clip_frames`
/// each, except that a clip ends on a frame with a full pose (a key) when it
/// can, so that what comes after it is seen:
/// * when a full pose lies in the second half of the clip's span, the clip
///   ends on the last such frame;
/// * otherwise, when the next full pose is less than `clip_frames` frames
///   further, the clip runs on to it (at most twice `clip_frames`).
///
/// Without full poses (positions, keypoints) or with one at every frame
/// (denoising), the clips are the plain `clip_frames`-frame ones.
pub fn clip_spans(frames: usize, clip_frames: usize, full_pose: &[f32]) -> Vec<(usize, usize)> {
    let end = frames.saturating_sub(1);
    let is_key = |t: usize| full_pose.get(t).is_some_and(|w| *w > 0.0);
    let mut spans = Vec::new();
    let mut first = 0;
    while first < end {
        let plain = (first + clip_frames).min(end);
        let mut last = plain;
        if plain < end {
            let second_half = first + clip_frames.div_ceil(2)..=plain;
            if let Some(k) = second_half.rev().find(|&t| is_key(t)) {
                last = k;
            } else if let Some(k) =
                (plain + 1..=(first + 2 * clip_frames).min(end)).find(|&t| is_key(t))
            {
                last = k;
            }
        }
        spans.push((first, last));
        first = last;
    }
    if spans.is_empty() {
        spans.push((0, end));
    }
    spans
}

/// A scored iterate: total energy, its terms, `x_0`, latents, phase features.
pub(crate) type Iterate = (f64, Terms, Vec<f32>, Vec<f32>, Vec<f32>);

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

/// Writes the contact probabilities of a clip's frames `first + 1 … first +
/// steps` from the last forward pass of `u` into `contacts` (`[frames * c]`);
/// the motion's frame 0 copies frame 1.
pub(crate) fn write_contacts(
    u: &Unroll,
    first: usize,
    steps: usize,
    c: usize,
    contacts: &mut [f32],
) {
    for t in 1..=steps {
        for (ci, v) in u.logits(t).iter().enumerate() {
            contacts[(first + t) * c + ci] = sigmoid(*v);
        }
    }
    if first == 0 {
        let (head, tail) = contacts.split_at_mut(c);
        head.copy_from_slice(&tail[..c]);
    }
}

/// Runs stage 3 over the whole motion of `init`; `obs` covers the same frames.
pub fn run(
    net: &FrozenPrior,
    stats: &NormStats,
    init: &Initialisation,
    obs: &Observations,
    cfg: &Stage3Config,
    control: &mut Control,
) -> Result<Stage3Result> {
    if let Formulation::Collocation { dynamics } = cfg.formulation {
        return crate::collocation::run(net, stats, init, obs, cfg, dynamics, control);
    }
    let (sd, l, p, c) = (
        net.state_dim(),
        net.latent(),
        net.phase_features(),
        net.contacts(),
    );
    let frames = init.states.frames();
    let fps = init.states.fps;
    if obs.frames() != frames {
        return Err(FitError::Input(format!(
            "observations cover {} frames, the motion has {frames}",
            obs.frames()
        )));
    }
    let s = cfg.schedule;
    if s.clip_frames == 0 || s.warm_frames == 0 {
        return Err(FitError::Input(
            "clip_frames and warm_frames must be ≥ 1".into(),
        ));
    }
    let spans = clip_spans(frames, s.clip_frames, &obs.rotation_weights);
    let clips = spans.len();
    let per_clip = match cfg.optimiser {
        Optimiser::Adam => s.iterations_per_clip(),
        Optimiser::Lbfgs { evaluations } => evaluations.max(3),
    };
    let total_iterations = clips * per_clip;
    let mut done = 0usize;

    let mut out = init.states.values.clone();
    let mut contacts = vec![0.0f32; frames * c];
    let mut out_phase = init.phase.clone();
    let mut reports = Vec::with_capacity(clips);
    let mut world = vec![glam::Vec3::ZERO; frames * JOINTS];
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
        let (bx, bz, bp, initial, best_terms, diverged) = if let Optimiser::Lbfgs { evaluations } =
            cfg.optimiser
        {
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
                u.forward(net, stats, &x0, &z[..warm * l], &phase[..wp], start, fps);
                let terms = evaluate(
                    &u,
                    net,
                    stats,
                    obs,
                    first,
                    &z[..warm * l],
                    &phase[..wp],
                    &target[..wp],
                    &cfg.weights,
                    &mut g,
                );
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
                u.forward(net, stats, &x0, &z, &phase, start, fps);
                let terms = evaluate(
                    &u,
                    net,
                    stats,
                    obs,
                    first,
                    &z,
                    &phase,
                    target,
                    &cfg.weights,
                    &mut g,
                );
                let total = terms.total();
                if it == 0 {
                    initial = terms;
                    reference = total;
                }
                if !total.is_finite()
                    || (reference.is_finite()
                        && total > cfg.divergence_factor * reference.max(1e-6))
                {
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
                u.forward(net, stats, &x0, &z, &phase, start, fps);
                let terms = evaluate(
                    &u,
                    net,
                    stats,
                    obs,
                    first,
                    &z,
                    &phase,
                    target,
                    &cfg.weights,
                    &mut g,
                );
                if terms.total().is_finite() && best.as_ref().is_none_or(|b| terms.total() < b.0) {
                    best = Some((terms.total(), terms, x0.clone(), z.clone(), phase.clone()));
                }
            }
            let (_, best_terms, bx, bz, bp) = best.ok_or_else(|| FitError::Input("the energy was not finite at the first iterate (NaN in the observations or the initialisation?)".into()))?;
            (bx, bz, bp, initial, best_terms, diverged)
        };
        let mut u = Unroll::new(net, steps);
        u.forward(net, stats, &bx, &bz, &bp, start, fps);
        out[first * sd..(last + 1) * sd].copy_from_slice(&u.raw);
        world[first * JOINTS..(last + 1) * JOINTS].copy_from_slice(&u.world);
        out_phase[(first + 1) * p..(last + 1) * p].copy_from_slice(&bp[p..]);
        write_contacts(&u, first, steps, c, &mut contacts);
        reports.push(ClipReport {
            first_frame: first,
            frames: steps + 1,
            initial,
            best: best_terms,
            diverged,
        });
        // The next clip starts from this clip's last frame.
        x0.copy_from_slice(&u.states[steps * sd..]);
        start = Placement {
            ground: u.grounds[steps],
            heading: u.headings[steps],
        };
    }
    control.tick(total_iterations, total_iterations)?;
    Ok(Stage3Result {
        states: States { fps, values: out },
        start: init.start,
        contacts,
        phase: out_phase,
        clips: reports,
        world,
    })
}

/// One clip of shooting, as L-BFGS sees it: the variables `[x_0 (when
/// free), z_{1:n}, P_{0:n}]` (phase only with a phase rate > 0) of the first
/// `n` steps, packed into one vector.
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

    fn terms(&self, n: usize, x0: &[f32], z: &[f32], phase: &[f32]) -> Terms {
        let (l, p) = (self.net.latent(), self.net.phase_features());
        let mut u = Unroll::new(self.net, n);
        let mut g = u.gradients(self.net);
        u.forward(
            self.net,
            self.stats,
            x0,
            &z[..n * l],
            &phase[..(n + 1) * p],
            self.start,
            self.fps,
        );
        evaluate(
            &u,
            self.net,
            self.stats,
            self.obs,
            self.first,
            &z[..n * l],
            &phase[..(n + 1) * p],
            &self.target[..(n + 1) * p],
            &self.cfg.weights,
            &mut g,
        )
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
        let opt = crate::lbfgs::Lbfgs {
            max_evaluations: evaluations,
            ..crate::lbfgs::Lbfgs::default()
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
            u.forward(self.net, self.stats, &bx, &bz, &bp, self.start, self.fps);
            let terms = evaluate(
                &u,
                self.net,
                self.stats,
                self.obs,
                self.first,
                &bz,
                &bp,
                &self.target[..(n + 1) * p],
                &self.cfg.weights,
                &mut g,
            );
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clips_end_on_keys_when_they_can() {
        let keys = |frames: usize, every: usize| -> Vec<f32> {
            (0..frames)
                .map(|t| if t % every == 0 { 1.0 } else { 0.0 })
                .collect()
        };
        // Keys 60 apart: two clips of 60 instead of 90 + 30.
        assert_eq!(
            clip_spans(121, 90, &keys(121, 60)),
            vec![(0, 60), (60, 120)]
        );
        // Keys 120 apart: one clip runs on to the far key.
        assert_eq!(clip_spans(121, 90, &keys(121, 120)), vec![(0, 120)]);
        // Keys 30 apart over 91 frames: one clip, as before.
        assert_eq!(clip_spans(91, 90, &keys(91, 30)), vec![(0, 90)]);
        // Keys 30 apart over 300 frames: clips end on the last key of their span.
        assert_eq!(
            clip_spans(300, 90, &keys(300, 30)),
            vec![(0, 90), (90, 180), (180, 270), (270, 299)]
        );
        // No full poses, or one at every frame: plain clips.
        assert_eq!(
            clip_spans(200, 90, &[]),
            vec![(0, 90), (90, 180), (180, 199)]
        );
        assert_eq!(
            clip_spans(200, 90, &vec![1.0; 200]),
            vec![(0, 90), (90, 180), (180, 199)]
        );
        // Keys 1000 apart: plain clips where no key is near.
        let far = keys(331, 1000);
        assert_eq!(
            clip_spans(331, 90, &far),
            vec![(0, 90), (90, 180), (180, 270), (270, 330)]
        );
        assert_eq!(clip_spans(1, 90, &[]), vec![(0, 0)]);
    }

    #[test]
    fn a_schedule_scales_in_its_own_proportions() {
        let seed = Schedule::default();
        assert_eq!(seed.with_iterations(70), seed);
        let half = seed.with_iterations(35);
        assert_eq!(
            (
                half.warm_iterations,
                half.latent_iterations,
                half.joint_iterations
            ),
            (15, 13, 7)
        );
        for total in [1, 2, 3, 10, 21, 140] {
            let s = seed.with_iterations(total);
            assert_eq!(s.iterations_per_clip(), total, "{total}");
            assert_eq!((s.clip_frames, s.warm_frames), (90, 15));
        }
        assert_eq!(seed.with_iterations(0).iterations_per_clip(), 1);
    }
}
