//! The frozen prior network on plain `f32` slices: one step's forward pass
//! with everything its backward pass needs, and the backward pass to the
//! step's inputs `x_{t−1}` and `z_t` (never to the weights).
//!
//! ```text
//! prior    [x_{t−1}, P_t] ─ (Dense ─ GroupNorm ─ ReLU)×(L−1) ─ Dense ─> μ_p, log σ²_p (clamped)
//! decoder  [x_{t−1}, z_t, P_t] ─ sin(ω₀·Dense) ─ [·, P_t] … ─ Dense ─> Δ̂, contact logits
//! x_t = x_{t−1} + a + b ⊙ Δ̂
//! ```
//! The same network as `phasemp_prior::model::Prior` (whose weights it
//! copies); `tests/parity.rs` checks values and gradients against burn's
//! autodiff.

#![allow(clippy::needless_range_loop)] // index loops over parallel slices read best in the kernels

use phasemp_prior::config::PriorConfig;
use phasemp_prior::model::{Prior, LOG_VAR_RANGE};
use phasemp_prior::rollout::PriorModel;

use super::dense::Dense;
use super::sine::sine_activation;

/// A GroupNorm over the channels of one vector (burn's definition: biased
/// variance, `ε` inside the square root, per-channel affine).
#[derive(Clone, Debug)]
pub(super) struct Norm {
    pub(super) groups: usize,
    gamma: Vec<f32>,
    beta: Vec<f32>,
    epsilon: f32,
}

impl Norm {
    fn from_burn(n: &burn::nn::GroupNorm) -> Norm {
        let read = |p: &Option<burn::module::Param<burn::prelude::Tensor<1>>>, fill: f32| match p {
            Some(p) => p
                .val()
                .into_data()
                .convert::<f32>()
                .try_into_vec::<f32>()
                .expect("f32"),
            None => vec![fill; n.num_channels],
        };
        Norm {
            groups: n.num_groups,
            gamma: read(&n.gamma, 1.0),
            beta: read(&n.beta, 0.0),
            epsilon: n.epsilon as f32,
        }
    }

    /// `y = γ ⊙ n + β` with `n` the group-normalised `h`; stores `n` and the
    /// per-group `1/σ`.
    pub(super) fn forward(
        &self,
        h: &[f32],
        normalised: &mut [f32],
        inv_std: &mut [f32],
        y: &mut [f32],
    ) {
        let m = h.len() / self.groups;
        for g in 0..self.groups {
            let r = g * m..(g + 1) * m;
            let mean = h[r.clone()].iter().sum::<f32>() / m as f32;
            let var = h[r.clone()]
                .iter()
                .map(|v| (v - mean) * (v - mean))
                .sum::<f32>()
                / m as f32;
            let s = 1.0 / (var + self.epsilon).sqrt();
            inv_std[g] = s;
            let (n, y) = (&mut normalised[r.clone()], &mut y[r.clone()]);
            let (gamma, beta) = (&self.gamma[r.clone()], &self.beta[r.clone()]);
            for i in 0..m {
                n[i] = (h[r.start + i] - mean) * s;
                y[i] = gamma[i] * n[i] + beta[i];
            }
        }
    }

    /// `dh` from `dy` (overwrites `dh`).
    pub(super) fn backward(&self, dy: &[f32], normalised: &[f32], inv_std: &[f32], dh: &mut [f32]) {
        let m = dy.len() / self.groups;
        for g in 0..self.groups {
            let r = g * m..(g + 1) * m;
            let (gamma, dy, n) = (
                &self.gamma[r.clone()],
                &dy[r.clone()],
                &normalised[r.clone()],
            );
            let (mut mean_dn, mut mean_dn_n) = (0.0f32, 0.0f32);
            for i in 0..m {
                let dn = gamma[i] * dy[i];
                mean_dn += dn;
                mean_dn_n += dn * n[i];
            }
            mean_dn /= m as f32;
            mean_dn_n /= m as f32;
            let dh = &mut dh[r];
            for i in 0..m {
                let dn = gamma[i] * dy[i];
                dh[i] = inv_std[g] * (dn - mean_dn - n[i] * mean_dn_n);
            }
        }
    }
}

/// What the decoder's forward pass leaves for its backward pass, and its outputs.
#[derive(Clone, Debug)]
pub struct DecoderCache {
    /// Input `[x_{t−1}, z_t, P_t]`.
    input: Vec<f32>,
    /// Per sine layer: the layer's input (`[h, P_t]` from the second on) and `ω₀·cos(ω₀·a)`.
    sine_inputs: Vec<Vec<f32>>,
    sine_slopes: Vec<Vec<f32>>,
    /// Input of the output layer `[h, P_t]`.
    out_input: Vec<f32>,
    /// `x_t` (normalised), `[state_dim]`.
    pub next: Vec<f32>,
    /// Contact logits, `[contacts]`.
    pub logits: Vec<f32>,
}

/// What the prior MLP's forward pass leaves for its backward pass, and its outputs.
#[derive(Clone, Debug)]
pub struct PriorCache {
    /// Input `[x_{t−1}, P_t]`, then per hidden layer: normalised values,
    /// per-group `1/σ`, and the ReLU outputs (the next layer's input).
    input: Vec<f32>,
    normalised: Vec<Vec<f32>>,
    inv_std: Vec<Vec<f32>>,
    active: Vec<Vec<f32>>,
    /// `μ_p`, `log σ²_p` of `p(z_t | x_{t−1}, P_t)`, `[latent]` each.
    pub mean: Vec<f32>,
    pub log_var: Vec<f32>,
    /// Whether each log-variance was clamped (its gradient is then 0).
    clamped: Vec<bool>,
}

/// One step's caches; allocated once per frame and reused across iterations.
#[derive(Clone, Debug)]
pub struct StepCache {
    pub decoder: DecoderCache,
    pub prior: PriorCache,
}

/// Temporary vectors of one branch (decoder or prior MLP).
#[derive(Clone, Debug)]
struct Buffers {
    a: Vec<f32>,
    b: Vec<f32>,
    c: Vec<f32>,
    out: Vec<f32>,
    input: Vec<f32>,
    /// The branch's gradient with respect to `x_{t−1}` and `P_t`.
    d_prev: Vec<f32>,
    d_phase: Vec<f32>,
}

/// Temporary vectors of a step, one set per branch so that the decoder and
/// the prior MLP run side by side (`rayon::join`).
#[derive(Clone, Debug)]
pub struct Scratch {
    decoder: Buffers,
    prior: Buffers,
}

/// The prior network's frozen weights: the prior MLP and the decoder (the
/// encoder is not needed at test time), and the affine `a`, `b` of the
/// state change.
#[derive(Clone, Debug)]
pub struct FrozenPrior {
    pub config: PriorConfig,
    pub(super) mlp: Vec<Dense>,
    pub(super) norms: Vec<Norm>,
    pub(super) sines: Vec<Dense>,
    pub(super) output: Dense,
    pub(super) a: Vec<f32>,
    pub(super) b: Vec<f32>,
}

impl FrozenPrior {
    /// Copies the weights of a loaded model.
    pub fn new(model: &PriorModel) -> FrozenPrior {
        let (a, b) = model.stats().delta_affine();
        FrozenPrior::from_module(model.module(), model.config().clone(), a, b)
    }

    /// Copies the weights of a burn module (`a`, `b`: `[state_dim]`).
    pub fn from_module(
        module: &Prior,
        config: PriorConfig,
        a: Vec<f32>,
        b: Vec<f32>,
    ) -> FrozenPrior {
        FrozenPrior {
            mlp: module.prior.layers.iter().map(Dense::from_linear).collect(),
            norms: module.prior.norms.iter().map(Norm::from_burn).collect(),
            sines: module
                .decoder
                .sines
                .iter()
                .map(Dense::from_linear)
                .collect(),
            output: Dense::from_linear(&module.decoder.output),
            a,
            b,
            config,
        }
    }

    pub fn state_dim(&self) -> usize {
        self.config.state_dim
    }

    pub fn latent(&self) -> usize {
        self.config.latent
    }

    pub fn phase_features(&self) -> usize {
        self.config.phase_features
    }

    pub fn contacts(&self) -> usize {
        self.config.contacts
    }

    pub fn cache(&self) -> StepCache {
        let c = &self.config;
        let (h, p) = (c.hidden, c.phase_features);
        let hidden_layers = self.mlp.len() - 1;
        StepCache {
            decoder: DecoderCache {
                input: vec![0.0; c.state_dim + c.latent + p],
                sine_inputs: (1..self.sines.len()).map(|_| vec![0.0; h + p]).collect(),
                sine_slopes: self.sines.iter().map(|_| vec![0.0; h]).collect(),
                out_input: vec![0.0; h + p],
                next: vec![0.0; c.state_dim],
                logits: vec![0.0; c.contacts],
            },
            prior: PriorCache {
                input: vec![0.0; c.state_dim + p],
                normalised: (0..hidden_layers).map(|_| vec![0.0; h]).collect(),
                inv_std: (0..hidden_layers).map(|_| vec![0.0; c.groups]).collect(),
                active: (0..hidden_layers).map(|_| vec![0.0; h]).collect(),
                mean: vec![0.0; c.latent],
                log_var: vec![0.0; c.latent],
                clamped: vec![false; c.latent],
            },
        }
    }

    pub fn scratch(&self) -> Scratch {
        let c = &self.config;
        let widest = (c.hidden + c.phase_features).max(c.state_dim + c.latent + c.phase_features);
        let buffers = || Buffers {
            a: vec![0.0; widest],
            b: vec![0.0; widest],
            c: vec![0.0; widest],
            out: vec![0.0; (2 * c.latent).max(c.state_dim + c.contacts)],
            input: vec![0.0; widest],
            d_prev: vec![0.0; c.state_dim],
            d_phase: vec![0.0; c.phase_features],
        };
        Scratch {
            decoder: buffers(),
            prior: buffers(),
        }
    }

    /// One step forward: `x_t`, contact logits and `p(z_t | x_{t−1}, P_t)`
    /// into `cache` (the decoder and the prior MLP side by side).
    /// # Shapes: `x_prev` `[state_dim]`, `z` `[latent]`, `phase`
    /// `[phase_features]` (empty without phase).
    pub fn forward(
        &self,
        x_prev: &[f32],
        z: &[f32],
        phase: &[f32],
        cache: &mut StepCache,
        s: &mut Scratch,
    ) {
        debug_assert_eq!(phase.len(), self.config.phase_features);
        let (dc, pc) = (&mut cache.decoder, &mut cache.prior);
        let (ds, ps) = (&mut s.decoder, &mut s.prior);
        rayon::join(
            || self.decoder_forward(x_prev, z, phase, dc, ds),
            || self.prior_forward(x_prev, phase, pc, ps),
        );
    }

    fn decoder_forward(
        &self,
        x_prev: &[f32],
        z: &[f32],
        phase: &[f32],
        cache: &mut DecoderCache,
        s: &mut Buffers,
    ) {
        let c = &self.config;
        let (sd, l, h) = (c.state_dim, c.latent, c.hidden);
        cache.input[..sd].copy_from_slice(x_prev);
        cache.input[sd..sd + l].copy_from_slice(z);
        cache.input[sd + l..].copy_from_slice(phase);
        let pre = &mut s.a;
        for (k, layer) in self.sines.iter().enumerate() {
            let input: &[f32] = if k == 0 {
                &cache.input
            } else {
                &cache.sine_inputs[k - 1]
            };
            layer.forward(input, &mut pre[..h]);
            let target = if k + 1 < self.sines.len() {
                &mut cache.sine_inputs[k]
            } else {
                &mut cache.out_input
            };
            sine_activation(
                c.siren_omega,
                &pre[..h],
                &mut target[..h],
                &mut cache.sine_slopes[k],
            );
            target[h..].copy_from_slice(phase);
        }
        let out = &mut s.out;
        self.output
            .forward(&cache.out_input, &mut out[..sd + c.contacts]);
        for i in 0..sd {
            cache.next[i] = x_prev[i] + self.a[i] + self.b[i] * out[i];
        }
        cache.logits.copy_from_slice(&out[sd..sd + c.contacts]);
    }

    fn prior_forward(
        &self,
        x_prev: &[f32],
        phase: &[f32],
        cache: &mut PriorCache,
        s: &mut Buffers,
    ) {
        let c = &self.config;
        let (sd, l, h) = (c.state_dim, c.latent, c.hidden);
        cache.input[..sd].copy_from_slice(x_prev);
        cache.input[sd..].copy_from_slice(phase);
        let hidden_layers = self.mlp.len() - 1;
        for k in 0..hidden_layers {
            let input: &[f32] = if k == 0 {
                &cache.input
            } else {
                &cache.active[k - 1]
            };
            self.mlp[k].forward(input, &mut s.a[..h]);
            self.norms[k].forward(
                &s.a[..h],
                &mut cache.normalised[k],
                &mut cache.inv_std[k],
                &mut s.b[..h],
            );
            for i in 0..h {
                cache.active[k][i] = s.b[i].max(0.0);
            }
        }
        let input: &[f32] = if hidden_layers == 0 {
            &cache.input
        } else {
            &cache.active[hidden_layers - 1]
        };
        self.mlp[hidden_layers].forward(input, &mut s.out[..2 * l]);
        cache.mean.copy_from_slice(&s.out[..l]);
        for i in 0..l {
            let v = s.out[l + i];
            cache.clamped[i] = !(LOG_VAR_RANGE.0..=LOG_VAR_RANGE.1).contains(&v);
            cache.log_var[i] = v.clamp(LOG_VAR_RANGE.0, LOG_VAR_RANGE.1);
        }
    }

    /// One step backward. Given the gradients of an energy with respect to
    /// this step's outputs (`d_next` `[state_dim]`, `d_logits` `[contacts]`,
    /// `d_mean`, `d_log_var` `[latent]`), **adds** its gradients with respect
    /// to `x_{t−1}` (`d_prev`), `z_t` (`d_z`) and the phase features `P_t`
    /// (`d_phase`, `[phase_features]`).
    ///
    /// `through_network` scales the part of `d_prev` that passes through the
    /// networks' Jacobians (1 = the exact gradient); the residual path
    /// `x_t = x_{t−1} + …` always passes whole.
    #[allow(clippy::too_many_arguments)]
    pub fn backward(
        &self,
        cache: &StepCache,
        through_network: f32,
        d_next: &[f32],
        d_logits: &[f32],
        d_mean: &[f32],
        d_log_var: &[f32],
        s: &mut Scratch,
        d_prev: &mut [f32],
        d_z: &mut [f32],
        d_phase: &mut [f32],
    ) {
        let (ds, ps) = (&mut s.decoder, &mut s.prior);
        rayon::join(
            || self.decoder_backward(&cache.decoder, d_next, d_logits, ds, d_z),
            || self.prior_backward(&cache.prior, d_mean, d_log_var, ps),
        );
        let sd = self.config.state_dim;
        for i in 0..sd {
            d_prev[i] += d_next[i] + through_network * (ds.d_prev[i] + ps.d_prev[i]);
        }
        for (i, d) in d_phase.iter_mut().enumerate() {
            *d += ds.d_phase[i] + ps.d_phase[i];
        }
    }

    /// The decoder's part: writes `s.d_prev`, `s.d_phase`, adds to `d_z`.
    fn decoder_backward(
        &self,
        cache: &DecoderCache,
        d_next: &[f32],
        d_logits: &[f32],
        s: &mut Buffers,
        d_z: &mut [f32],
    ) {
        let c = &self.config;
        let (sd, l, p, h) = (c.state_dim, c.latent, c.phase_features, c.hidden);
        s.d_phase.fill(0.0);
        // x_t = x_{t−1} + a + b ⊙ Δ̂.
        for i in 0..sd {
            s.out[i] = self.b[i] * d_next[i];
        }
        s.out[sd..sd + c.contacts].copy_from_slice(d_logits);
        // Output layer → d[h, P]; keep d h in `a`.
        s.a[..h + p].fill(0.0);
        self.output
            .backward(&s.out[..sd + c.contacts], &mut s.a[..h + p]);
        for i in 0..p {
            s.d_phase[i] += s.a[h + i];
        }
        for k in (0..self.sines.len()).rev() {
            // d pre-activation = d h ⊙ ω₀·cos(ω₀·pre).
            for i in 0..h {
                s.b[i] = s.a[i] * cache.sine_slopes[k][i];
            }
            let width = self.sines[k].inputs;
            s.a[..width].fill(0.0);
            self.sines[k].backward(&s.b[..h], &mut s.a[..width]);
            if k > 0 {
                for i in 0..p {
                    s.d_phase[i] += s.a[h + i];
                }
            }
        }
        // s.a = d [x_{t−1}, z_t, P_t].
        s.d_prev.copy_from_slice(&s.a[..sd]);
        for i in 0..l {
            d_z[i] += s.a[sd + i];
        }
        for i in 0..p {
            s.d_phase[i] += s.a[sd + l + i];
        }
    }

    /// The prior MLP's part: `d [μ, log σ²]` → `s.d_prev`, `s.d_phase`.
    fn prior_backward(
        &self,
        cache: &PriorCache,
        d_mean: &[f32],
        d_log_var: &[f32],
        s: &mut Buffers,
    ) {
        let c = &self.config;
        let (sd, l, p, h) = (c.state_dim, c.latent, c.phase_features, c.hidden);
        s.d_prev.fill(0.0);
        s.d_phase.fill(0.0);
        let hidden_layers = self.mlp.len() - 1;
        for i in 0..l {
            s.out[i] = d_mean[i];
            s.out[l + i] = if cache.clamped[i] { 0.0 } else { d_log_var[i] };
        }
        if s.out[..2 * l].iter().all(|v| *v == 0.0) {
            return;
        }
        let width = self.mlp[hidden_layers].inputs;
        s.a[..width].fill(0.0);
        self.mlp[hidden_layers].backward(&s.out[..2 * l], &mut s.a[..width]);
        for k in (0..hidden_layers).rev() {
            // ReLU, then GroupNorm.
            for i in 0..h {
                s.b[i] = if cache.active[k][i] > 0.0 {
                    s.a[i]
                } else {
                    0.0
                };
            }
            self.norms[k].backward(
                &s.b[..h],
                &cache.normalised[k],
                &cache.inv_std[k],
                &mut s.c[..h],
            );
            let width = self.mlp[k].inputs;
            s.input[..width].fill(0.0);
            self.mlp[k].backward(&s.c[..h], &mut s.input[..width]);
            s.a[..width].copy_from_slice(&s.input[..width]);
        }
        s.d_prev.copy_from_slice(&s.a[..sd]);
        s.d_phase.copy_from_slice(&s.a[sd..sd + p]);
    }
}
