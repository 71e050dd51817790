//! Stage 3's settings: the seed's schedule, the energy weights, the step
//! sizes, and which formulation and optimiser run.

use crate::energy::Weights;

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
    /// L-BFGS with a strong-Wolfe line search (HuMoR's stage 3, [`crate::optim::lbfgs`]),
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

    /// Whether an iterate's energy `total` ends a clip: not finite, or above
    /// `divergence_factor` times the clip's starting energy `reference`.
    pub fn diverged(&self, total: f64, reference: f64) -> bool {
        !total.is_finite()
            || (reference.is_finite() && total > self.divergence_factor * reference.max(1e-6))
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
    /// ([`super::collocation`]).
    Collocation { dynamics: f32 },
}

#[cfg(test)]
mod tests {
    use super::*;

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
