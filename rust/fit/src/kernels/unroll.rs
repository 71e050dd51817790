//! The differentiable rollout of stage 3: from `x_0` and latents `z_{1:T}`
//! the prior's decoder gives `x_1 … x_T` (normalised states); the heading
//! and the ground point are integrated from the predicted yaw rates and root
//! velocities, as `phasemp_prior::state::decode` does, to world joint
//! positions. [`Unroll::backward`] takes an energy's gradients with respect
//! to world positions, normalised states, contact logits and the prior's
//! Gaussians, and returns its gradients with respect to `x_0` and `z_{1:T}`.
//!
//! World positions: `p_{t,j} = G_t + R_y(θ_t)·P_{t,j}`, with `P` the state's
//! position slice, `θ_t = θ_{t−1} + ω_t/fps` and `G_t = G_{t−1} +
//! horizontal(R_y(θ_t)·v_t)/fps` (`θ_0`, `G_0` from the placement, fixed).

use glam::Vec3;
use phasemp_prior::state::{Placement, JOINTS, POSITIONS, ROOT_VELOCITY, YAW_RATE};
use phasemp_prior::stats::NormStats;

use super::batch::{Batch, StepGradients};
use super::network::{FrozenPrior, Scratch, StepCache};

/// `R_y(θ)·v` (glam's `Quat::from_rotation_y`).
#[inline]
fn rot(c: f32, s: f32, v: Vec3) -> Vec3 {
    Vec3::new(c * v.x + s * v.z, v.y, -s * v.x + c * v.z)
}

/// `R_y(θ)ᵀ·v`.
#[inline]
fn rot_t(c: f32, s: f32, v: Vec3) -> Vec3 {
    Vec3::new(c * v.x - s * v.z, v.y, s * v.x + c * v.z)
}

/// `dR_y(θ)/dθ · v`.
#[inline]
fn rot_d(c: f32, s: f32, v: Vec3) -> Vec3 {
    Vec3::new(-s * v.x + c * v.z, 0.0, -c * v.x - s * v.z)
}

/// The gradients an energy hands to [`Unroll::backward`]. Every buffer is
/// zeroed by [`Gradients::clear`] and filled by the energy terms.
#[derive(Clone, Debug)]
pub struct Gradients {
    /// `[(T+1) * JOINTS]`, with respect to world joint positions (metres).
    pub world: Vec<Vec3>,
    /// `[(T+1) * state_dim]`, with respect to the normalised states.
    pub states: Vec<f32>,
    /// `[T * contacts]`, with respect to the contact logits of frames 1…T.
    pub logits: Vec<f32>,
    /// `[T * latent]` each, with respect to `μ_p`, `log σ²_p` of frames 1…T.
    pub mean: Vec<f32>,
    pub log_var: Vec<f32>,
    /// `[T * latent]`, direct gradients with respect to `z` (e.g. the prior
    /// term's `(z − μ)/σ²`); [`Unroll::backward`] adds the decoder's.
    pub z: Vec<f32>,
    /// `[(T+1) * phase_features]`, direct gradients with respect to the
    /// normalised phase features (the phase term); the network's are added.
    pub phase: Vec<f32>,
    /// `[T * state_dim]`, with respect to each step's prediction of frames
    /// 1…T (collocation's dynamics term; unused by [`Unroll::backward`]).
    pub predicted: Vec<f32>,
}

impl Gradients {
    pub fn clear(&mut self) {
        self.world.fill(Vec3::ZERO);
        self.states.fill(0.0);
        self.logits.fill(0.0);
        self.mean.fill(0.0);
        self.log_var.fill(0.0);
        self.z.fill(0.0);
        self.phase.fill(0.0);
        self.predicted.fill(0.0);
    }
}

/// Buffers of a rollout of `T` steps, allocated once and reused every
/// iteration.
#[derive(Clone, Debug)]
pub struct Unroll {
    pub steps: usize,
    caches: Vec<StepCache>,
    scratch: Scratch,
    /// Every step at once, for free states ([`Unroll::forward_free`]).
    batch: Batch,
    /// Whether the last forward pass was [`Unroll::forward_free`].
    free: bool,
    /// Sizes of a step's outputs.
    state_dim: usize,
    latent: usize,
    contacts: usize,
    /// `[(T+1) * state_dim]`: `x_0 … x_T`, normalised.
    pub states: Vec<f32>,
    /// `[(T+1) * state_dim]`: the same in state units (metres, m/s, …).
    pub raw: Vec<f32>,
    /// `[(T+1) * JOINTS]`: world joint positions.
    pub world: Vec<Vec3>,
    /// `[T+1]`: heading `θ_t` (radians) and ground point `G_t`.
    pub headings: Vec<f32>,
    pub grounds: Vec<Vec3>,
    /// Gradient buffer of the normalised states, `[(T+1) * state_dim]`.
    d_states: Vec<f32>,
}

impl Unroll {
    pub fn new(net: &FrozenPrior, steps: usize) -> Unroll {
        let sd = net.state_dim();
        Unroll {
            steps,
            caches: (0..steps).map(|_| net.cache()).collect(),
            scratch: net.scratch(),
            batch: Batch::new(net, steps),
            free: false,
            state_dim: sd,
            latent: net.latent(),
            contacts: net.contacts(),
            states: vec![0.0; (steps + 1) * sd],
            raw: vec![0.0; (steps + 1) * sd],
            world: vec![Vec3::ZERO; (steps + 1) * JOINTS],
            headings: vec![0.0; steps + 1],
            grounds: vec![Vec3::ZERO; steps + 1],
            d_states: vec![0.0; (steps + 1) * sd],
        }
    }

    pub fn gradients(&self, net: &FrozenPrior) -> Gradients {
        let (t, sd, l, c) = (self.steps, net.state_dim(), net.latent(), net.contacts());
        Gradients {
            world: vec![Vec3::ZERO; (t + 1) * JOINTS],
            states: vec![0.0; (t + 1) * sd],
            logits: vec![0.0; t * c],
            mean: vec![0.0; t * l],
            log_var: vec![0.0; t * l],
            z: vec![0.0; t * l],
            phase: vec![0.0; (t + 1) * net.phase_features()],
            predicted: vec![0.0; t * sd],
        }
    }

    /// Contact logits of frame `t ≥ 1`.
    pub fn logits(&self, t: usize) -> &[f32] {
        if self.free {
            self.batch.logits(t, self.contacts)
        } else {
            &self.caches[t - 1].decoder.logits
        }
    }

    /// `μ_p`, `log σ²_p` of `p(z_t | x_{t−1}, P_t)`, frame `t ≥ 1`.
    pub fn prior(&self, t: usize) -> (&[f32], &[f32]) {
        if self.free {
            self.batch.prior(t, self.latent)
        } else {
            (
                &self.caches[t - 1].prior.mean,
                &self.caches[t - 1].prior.log_var,
            )
        }
    }

    /// Runs the rollout. # Shapes: `x0` `[state_dim]` (normalised), `z`
    /// `[T * latent]`, `phase` `[(T+1) * phase_features]` (frame `t`'s
    /// normalised features at `t * P`; frame 0's is unused).
    pub fn forward(
        &mut self,
        net: &FrozenPrior,
        stats: &NormStats,
        x0: &[f32],
        z: &[f32],
        phase: &[f32],
        start: Placement,
        fps: f32,
    ) {
        let (sd, l, p) = (net.state_dim(), net.latent(), net.phase_features());
        self.free = false;
        self.states[..sd].copy_from_slice(x0);
        for t in 1..=self.steps {
            let (before, after) = self.states.split_at_mut(t * sd);
            let prev = &before[(t - 1) * sd..];
            let cache = &mut self.caches[t - 1];
            net.forward(
                prev,
                &z[(t - 1) * l..t * l],
                &phase[t * p..(t + 1) * p],
                cache,
                &mut self.scratch,
            );
            after[..sd].copy_from_slice(&cache.decoder.next);
        }
        self.integrate(stats, start, fps, sd);
    }

    /// Free states (collocation): `states` `[(T+1) * state_dim]` (normalised)
    /// are the motion; each step's decoder predicts frame `t` from the given
    /// frame `t − 1` ([`Unroll::predicted`]), and the energy scores the
    /// difference. Shapes of `z` and `phase` as in [`Unroll::forward`].
    ///
    /// The steps do not depend on each other here, so they run as one batch
    /// (see [`super::batch`]).
    #[allow(clippy::too_many_arguments)]
    pub fn forward_free(
        &mut self,
        net: &FrozenPrior,
        stats: &NormStats,
        states: &[f32],
        z: &[f32],
        phase: &[f32],
        start: Placement,
        fps: f32,
    ) {
        self.free = true;
        self.states.copy_from_slice(states);
        self.batch.forward(net, &self.states, z, phase);
        self.integrate(stats, start, fps, net.state_dim());
    }

    /// The decoder's prediction of frame `t ≥ 1` (normalised) in the last forward pass.
    pub fn predicted(&self, t: usize) -> &[f32] {
        if self.free {
            self.batch.predicted(t, self.state_dim)
        } else {
            &self.caches[t - 1].decoder.next
        }
    }

    /// Raw states, headings, ground points and world positions from `self.states`.
    fn integrate(&mut self, stats: &NormStats, start: Placement, fps: f32, sd: usize) {
        for (i, (r, x)) in self.raw.iter_mut().zip(&self.states).enumerate() {
            let k = i % sd;
            *r = x * stats.state_std[k] + stats.state_mean[k];
        }
        let (mut heading, mut ground) = (start.heading, start.ground);
        for t in 0..=self.steps {
            let s = &self.raw[t * sd..(t + 1) * sd];
            if t > 0 {
                heading += s[YAW_RATE.start] / fps;
                let (sn, c) = heading.sin_cos();
                let v = rot(c, sn, Vec3::from_slice(&s[ROOT_VELOCITY]));
                ground += Vec3::new(v.x, 0.0, v.z) / fps;
            }
            self.headings[t] = heading;
            self.grounds[t] = ground;
            let (sn, c) = heading.sin_cos();
            for j in 0..JOINTS {
                let o = POSITIONS.start + 3 * j;
                self.world[t * JOINTS + j] = ground + rot(c, sn, Vec3::from_slice(&s[o..o + 3]));
            }
        }
    }

    /// Backpropagates `g` (see [`Gradients`]) through the last
    /// [`Unroll::forward`]: writes `d_x0` `[state_dim]` and `d_z` `[T * latent]`
    /// (`d_z` starts from `g.z`), and `d_phase` `[(T+1) * phase_features]`
    /// (frame 0's stays 0; starts from `g.phase`).
    ///
    /// `through_network` (1 = the exact gradient) scales what passes back
    /// through the networks' Jacobians with respect to the previous state:
    /// a trained decoder can amplify it by orders of magnitude per frame, so
    /// that the exact gradient of a long rollout overflows; with 0 each latent
    /// sees its own frame's decoder gradient, carried forward by the residual
    /// path `x_t = x_{t−1} + …` (see [`FrozenPrior::backward`]).
    #[allow(clippy::too_many_arguments)]
    pub fn backward(
        &mut self,
        net: &FrozenPrior,
        stats: &NormStats,
        g: &Gradients,
        fps: f32,
        through_network: f32,
        d_x0: &mut [f32],
        d_z: &mut [f32],
        d_phase: &mut [f32],
    ) {
        let p = net.phase_features();
        let (sd, l, c) = (net.state_dim(), net.latent(), net.contacts());
        self.states_gradient(stats, g, fps, sd);
        let d = &mut self.d_states;
        // Back through time.
        d_z.copy_from_slice(&g.z);
        d_phase.copy_from_slice(&g.phase);
        for t in (1..=self.steps).rev() {
            let (before, after) = d.split_at_mut(t * sd);
            let d_next = &after[..sd];
            let d_prev = &mut before[(t - 1) * sd..];
            net.backward(
                &self.caches[t - 1],
                through_network,
                d_next,
                &g.logits[(t - 1) * c..t * c],
                &g.mean[(t - 1) * l..t * l],
                &g.log_var[(t - 1) * l..t * l],
                &mut self.scratch,
                d_prev,
                &mut d_z[(t - 1) * l..t * l],
                &mut d_phase[t * p..(t + 1) * p],
            );
        }
        d_x0.copy_from_slice(&d[..sd]);
    }

    /// Backpropagates `g` through the last [`Unroll::forward_free`]: writes
    /// `d_states` `[(T+1) * state_dim]` (the free states) and, as
    /// [`Unroll::backward`], `d_z` and `d_phase`. `g.predicted` holds the
    /// energy's gradient with respect to each step's prediction.
    #[allow(clippy::too_many_arguments)]
    pub fn backward_free(
        &mut self,
        net: &FrozenPrior,
        stats: &NormStats,
        g: &Gradients,
        fps: f32,
        through_network: f32,
        d_states: &mut [f32],
        d_z: &mut [f32],
        d_phase: &mut [f32],
    ) {
        debug_assert!(self.free, "backward_free follows forward_free");
        self.states_gradient(stats, g, fps, net.state_dim());
        d_z.copy_from_slice(&g.z);
        d_phase.copy_from_slice(&g.phase);
        let steps = StepGradients {
            predicted: &g.predicted,
            logits: &g.logits,
            mean: &g.mean,
            log_var: &g.log_var,
        };
        self.batch.backward(
            net,
            &steps,
            through_network,
            &mut self.d_states,
            d_z,
            d_phase,
        );
        d_states.copy_from_slice(&self.d_states);
    }

    /// `self.d_states` ← the gradient of `g.world` (through the heading and
    /// ground integration) and `g.states` with respect to the normalised states.
    fn states_gradient(&mut self, stats: &NormStats, g: &Gradients, fps: f32, sd: usize) {
        // World positions → state units, then normalised.
        let d = &mut self.d_states;
        d.fill(0.0);
        let (mut ground_acc, mut heading_acc) = (Vec3::ZERO, 0.0f32);
        for t in (0..=self.steps).rev() {
            let s = &self.raw[t * sd..(t + 1) * sd];
            let ds = &mut d[t * sd..(t + 1) * sd];
            let (sn, co) = self.headings[t].sin_cos();
            for j in 0..JOINTS {
                let gp = g.world[t * JOINTS + j];
                let o = POSITIONS.start + 3 * j;
                let local = Vec3::from_slice(&s[o..o + 3]);
                let dl = rot_t(co, sn, gp);
                ds[o] += dl.x;
                ds[o + 1] += dl.y;
                ds[o + 2] += dl.z;
                heading_acc += gp.dot(rot_d(co, sn, local));
                ground_acc += Vec3::new(gp.x, 0.0, gp.z);
            }
            if t > 0 {
                // G_t = G_{t−1} + horizontal(R(θ_t)·v_t)/fps.
                let v = Vec3::from_slice(&s[ROOT_VELOCITY]);
                heading_acc += ground_acc.dot(rot_d(co, sn, v)) / fps;
                let dv = rot_t(co, sn, ground_acc) / fps;
                ds[ROOT_VELOCITY.start] += dv.x;
                ds[ROOT_VELOCITY.start + 1] += dv.y;
                ds[ROOT_VELOCITY.start + 2] += dv.z;
                // θ_t = θ_{t−1} + ω_t/fps.
                ds[YAW_RATE.start] += heading_acc / fps;
            }
        }
        for (i, v) in d.iter_mut().enumerate() {
            *v = *v * stats.state_std[i % sd] + g.states[i];
        }
    }
}
