//! The prior network over every step of a clip at once, for collocation:
//! with every state free, step `t` reads only the given `x_{t−1}`, `z_t` and
//! `P_t`, so the `T` steps of a clip are independent and each layer is one
//! matrix product over `T` rows (the `gemm` crate, see [`super::dense`]) instead
//! of `T` matrix–vector products. The weights are then read once per
//! iteration rather than once per step.
//!
//! The same network and the same values as [`FrozenPrior::forward`] and
//! [`FrozenPrior::backward`] (up to the order of summation);
//! `tests/parity.rs` checks the two against each other. Every matrix is
//! row-major, one row per step (row `r` is frame `t = r + 1`).

#![allow(clippy::needless_range_loop)] // index loops over parallel slices read best in the kernels

use phasemp_prior::model::LOG_VAR_RANGE;

use super::network::FrozenPrior;
use super::sine::sine_activation;

/// The decoder's values over a clip, with what its backward pass needs.
#[derive(Clone, Debug)]
struct DecoderRows {
    /// Per layer (every sine layer, then the output layer), its input:
    /// `[T][state_dim + latent + P]` for the first, `[T][hidden + P]` after.
    inputs: Vec<Vec<f32>>,
    /// Per sine layer, `ω₀·cos(ω₀·a)`, `[T][hidden]`.
    slopes: Vec<Vec<f32>>,
    /// Pre-activations, then `d` pre-activations, `[T][hidden]`.
    pre: Vec<f32>,
    /// The output layer's values `[T][state_dim + contacts]` (forward) and
    /// the gradient with respect to them (backward).
    out: Vec<f32>,
    /// `x_t` (normalised) `[T][state_dim]` and contact logits `[T][contacts]`.
    next: Vec<f32>,
    logits: Vec<f32>,
    grad: Gradient,
}

/// The prior MLP's values over a clip, with what its backward pass needs.
#[derive(Clone, Debug)]
struct PriorRows {
    /// Per layer, its input: `[T][state_dim + P]`, then the ReLU outputs `[T][hidden]`.
    inputs: Vec<Vec<f32>>,
    /// Per hidden layer, the group-normalised values `[T][hidden]` and
    /// per-group `1/σ` `[T][groups]`.
    normalised: Vec<Vec<f32>>,
    inv_std: Vec<Vec<f32>>,
    /// Pre-activations / GroupNorm outputs, and their gradients, `[T][hidden]`.
    pre: Vec<f32>,
    affine: Vec<f32>,
    /// `[μ_p, log σ²_p]` `[T][2·latent]` (the log-variance clamped), whether
    /// each log-variance was clamped, and the gradient of the pair.
    out: Vec<f32>,
    clamped: Vec<bool>,
    d_out: Vec<f32>,
    grad: Gradient,
}

/// A branch's backward-pass buffers.
#[derive(Clone, Debug)]
struct Gradient {
    /// A layer's input gradient and the next one's, `[T][widest input]`.
    a: Vec<f32>,
    b: Vec<f32>,
    /// With respect to `x_{t−1}` `[T][state_dim]` and `P_t` `[T][P]`.
    prev: Vec<f32>,
    phase: Vec<f32>,
}

impl Gradient {
    fn new(rows: usize, widest: usize, state_dim: usize, phase: usize) -> Gradient {
        Gradient {
            a: vec![0.0; rows * widest],
            b: vec![0.0; rows * widest],
            prev: vec![0.0; rows * state_dim],
            phase: vec![0.0; rows * phase],
        }
    }
}

/// One run of consecutive steps (rows `first..first + rows` of the clip)
/// and its buffers.
#[derive(Clone, Debug)]
struct Part {
    first: usize,
    rows: usize,
    decoder: DecoderRows,
    prior: PriorRows,
}

/// Every buffer of a clip's batched pass, allocated once per clip. The
/// steps are split in two halves, one per core, each running the decoder
/// and the prior MLP on its rows (the two branches differ in size, the
/// halves do not).
#[derive(Clone, Debug)]
pub struct Batch {
    parts: [Part; 2],
}

/// What [`Batch::backward`] needs: the energy's gradients with respect to
/// the step outputs of frames 1…T.
pub struct StepGradients<'a> {
    /// `[T][state_dim]`, with respect to each step's prediction `x̂_t`.
    pub predicted: &'a [f32],
    /// `[T][contacts]`, `[T][latent]`, `[T][latent]`.
    pub logits: &'a [f32],
    pub mean: &'a [f32],
    pub log_var: &'a [f32],
}

impl Batch {
    pub fn new(net: &FrozenPrior, steps: usize) -> Batch {
        let half = steps.div_ceil(2);
        Batch {
            parts: [Part::new(net, 0, half), Part::new(net, half, steps - half)],
        }
    }

    /// The part holding frame `t ≥ 1` and the frame's row in it.
    fn row(&self, t: usize) -> (&Part, usize) {
        let r = t - 1;
        let part = if r < self.parts[1].first {
            &self.parts[0]
        } else {
            &self.parts[1]
        };
        (part, r - part.first)
    }

    /// The decoder's prediction `x̂_t` (normalised) of frame `t ≥ 1`.
    pub fn predicted(&self, t: usize, state_dim: usize) -> &[f32] {
        let (part, r) = self.row(t);
        &part.decoder.next[r * state_dim..(r + 1) * state_dim]
    }

    /// Contact logits of frame `t ≥ 1`.
    pub fn logits(&self, t: usize, contacts: usize) -> &[f32] {
        let (part, r) = self.row(t);
        &part.decoder.logits[r * contacts..(r + 1) * contacts]
    }

    /// `μ_p`, `log σ²_p` of `p(z_t | x_{t−1}, P_t)`, frame `t ≥ 1`.
    pub fn prior(&self, t: usize, latent: usize) -> (&[f32], &[f32]) {
        let (part, r) = self.row(t);
        part.prior.out[r * 2 * latent..(r + 1) * 2 * latent].split_at(latent)
    }

    /// Every step of a clip forward, the two halves side by side
    /// (`rayon::join`). # Shapes: `states` `[(T+1)][state_dim]` (normalised;
    /// frame `t − 1` feeds step `t`), `z` `[T][latent]`, `phase` `[(T+1)][P]`
    /// (frame 0's unused).
    pub fn forward(&mut self, net: &FrozenPrior, states: &[f32], z: &[f32], phase: &[f32]) {
        let [a, b] = &mut self.parts;
        rayon::join(
            || a.forward(net, states, z, phase),
            || b.forward(net, states, z, phase),
        );
    }

    /// Every step backward from `g`. **Adds** to `d_states` `[(T+1)][state_dim]`
    /// (row `t − 1` gets `g.predicted` of row `t` plus `through_network` ×
    /// the networks' Jacobians), to `d_z` `[T][latent]` and to `d_phase`
    /// `[(T+1)][P]` (rows 1…T).
    pub fn backward(
        &mut self,
        net: &FrozenPrior,
        g: &StepGradients,
        through_network: f32,
        d_states: &mut [f32],
        d_z: &mut [f32],
        d_phase: &mut [f32],
    ) {
        let c = &net.config;
        let (sd, l, p) = (c.state_dim, c.latent, c.phase_features);
        let [a, b] = &mut self.parts;
        // Each half adds to its own rows: x_{t−1}, z_t and P_t of its steps.
        let n = a.rows;
        let (states_a, states_b) = d_states.split_at_mut(n * sd);
        let (z_a, z_b) = d_z.split_at_mut(n * l);
        let (phase_a, phase_b) = d_phase[p..].split_at_mut(n * p);
        rayon::join(
            || a.backward(net, g, through_network, states_a, z_a, phase_a),
            || b.backward(net, g, through_network, states_b, z_b, phase_b),
        );
    }
}

impl Part {
    fn new(net: &FrozenPrior, first: usize, rows: usize) -> Part {
        let c = &net.config;
        let (sd, l, p, h) = (c.state_dim, c.latent, c.phase_features, c.hidden);
        let widest = (h + p).max(sd + l + p);
        let zeros = |width: usize| vec![0.0f32; rows * width];
        let decoder = DecoderRows {
            inputs: net
                .sines
                .iter()
                .map(|layer| zeros(layer.inputs))
                .chain(std::iter::once(zeros(net.output.inputs)))
                .collect(),
            slopes: net.sines.iter().map(|_| zeros(h)).collect(),
            pre: zeros(h),
            out: zeros(sd + c.contacts),
            next: zeros(sd),
            logits: zeros(c.contacts),
            grad: Gradient::new(rows, widest, sd, p),
        };
        let hidden_layers = net.mlp.len() - 1;
        let mlp_widest = net.mlp.iter().map(|d| d.inputs).max().unwrap_or(0);
        let prior = PriorRows {
            inputs: net.mlp.iter().map(|layer| zeros(layer.inputs)).collect(),
            normalised: (0..hidden_layers).map(|_| zeros(h)).collect(),
            inv_std: (0..hidden_layers).map(|_| zeros(c.groups)).collect(),
            pre: zeros(h),
            affine: zeros(h),
            out: zeros(2 * l),
            clamped: vec![false; rows * l],
            d_out: zeros(2 * l),
            grad: Gradient::new(rows, mlp_widest, sd, p),
        };
        Part {
            first,
            rows,
            decoder,
            prior,
        }
    }

    /// This part's steps forward (shapes as [`Batch::forward`], whole clip).
    fn forward(&mut self, net: &FrozenPrior, states: &[f32], z: &[f32], phase: &[f32]) {
        if self.rows == 0 {
            return;
        }
        let c = &net.config;
        let (sd, l, p) = (c.state_dim, c.latent, c.phase_features);
        // Row r of this part is step t = first + r + 1.
        let (states, z, phase) = (
            &states[self.first * sd..],
            &z[self.first * l..],
            &phase[self.first * p..],
        );
        decoder_forward(net, self.rows, states, z, phase, &mut self.decoder);
        prior_forward(net, self.rows, states, phase, &mut self.prior);
    }

    /// This part's steps backward. `g` covers the whole clip; `d_states`,
    /// `d_z` and `d_phase` are this part's rows only (`x_{t−1}`, `z_t`, `P_t`
    /// of its steps).
    fn backward(
        &mut self,
        net: &FrozenPrior,
        g: &StepGradients,
        through_network: f32,
        d_states: &mut [f32],
        d_z: &mut [f32],
        d_phase: &mut [f32],
    ) {
        let c = &net.config;
        let (sd, l, p, ct) = (c.state_dim, c.latent, c.phase_features, c.contacts);
        let (rows, f) = (self.rows, self.first);
        let predicted = &g.predicted[f * sd..(f + rows) * sd];
        // Through the networks with respect to x_{t−1} only if it is used.
        let through_state = through_network != 0.0;
        decoder_backward(
            net,
            rows,
            through_state,
            predicted,
            &g.logits[f * ct..(f + rows) * ct],
            &mut self.decoder,
            d_z,
        );
        prior_backward(
            net,
            rows,
            through_state,
            &g.mean[f * l..(f + rows) * l],
            &g.log_var[f * l..(f + rows) * l],
            &mut self.prior,
        );
        let (dec, pri) = (&self.decoder, &self.prior);
        for r in 0..rows {
            let span = r * sd..(r + 1) * sd;
            let (d_prev, direct) = (&mut d_states[span.clone()], &predicted[span.clone()]);
            let (dd, dp) = (&dec.grad.prev[span.clone()], &pri.grad.prev[span]);
            if through_state {
                for i in 0..sd {
                    d_prev[i] += direct[i] + through_network * (dd[i] + dp[i]);
                }
            } else {
                for i in 0..sd {
                    d_prev[i] += direct[i];
                }
            }
            for i in r * p..(r + 1) * p {
                d_phase[i] += dec.grad.phase[i] + pri.grad.phase[i];
            }
        }
    }
}

/// `x̂_t = x_{t−1} + a + b ⊙ Δ̂` and the contact logits for every step.
fn decoder_forward(
    net: &FrozenPrior,
    rows: usize,
    states: &[f32],
    z: &[f32],
    phase: &[f32],
    d: &mut DecoderRows,
) {
    let c = &net.config;
    let (sd, l, p, h) = (c.state_dim, c.latent, c.phase_features, c.hidden);
    let width = sd + l + p;
    for r in 0..rows {
        let row = &mut d.inputs[0][r * width..(r + 1) * width];
        row[..sd].copy_from_slice(&states[r * sd..(r + 1) * sd]);
        row[sd..sd + l].copy_from_slice(&z[r * l..(r + 1) * l]);
        row[sd + l..].copy_from_slice(&phase[(r + 1) * p..(r + 2) * p]);
    }
    for (k, layer) in net.sines.iter().enumerate() {
        let (done, rest) = d.inputs.split_at_mut(k + 1);
        layer.forward_rows(rows, &done[k], &mut d.pre);
        let target = &mut rest[0];
        let slope = &mut d.slopes[k];
        for r in 0..rows {
            let out = &mut target[r * (h + p)..(r + 1) * (h + p)];
            sine_activation(
                c.siren_omega,
                &d.pre[r * h..(r + 1) * h],
                &mut out[..h],
                &mut slope[r * h..(r + 1) * h],
            );
            out[h..].copy_from_slice(&phase[(r + 1) * p..(r + 2) * p]);
        }
    }
    let width = sd + c.contacts;
    net.output
        .forward_rows(rows, &d.inputs[net.sines.len()], &mut d.out);
    for r in 0..rows {
        let (out, prev) = (&d.out[r * width..(r + 1) * width], &states[r * sd..]);
        for i in 0..sd {
            d.next[r * sd + i] = prev[i] + net.a[i] + net.b[i] * out[i];
        }
        d.logits[r * c.contacts..(r + 1) * c.contacts].copy_from_slice(&out[sd..]);
    }
}

/// `p(z_t | x_{t−1}, P_t)` for every step.
fn prior_forward(net: &FrozenPrior, rows: usize, states: &[f32], phase: &[f32], m: &mut PriorRows) {
    let c = &net.config;
    let (sd, l, p, h, groups) = (c.state_dim, c.latent, c.phase_features, c.hidden, c.groups);
    for r in 0..rows {
        let row = &mut m.inputs[0][r * (sd + p)..(r + 1) * (sd + p)];
        row[..sd].copy_from_slice(&states[r * sd..(r + 1) * sd]);
        row[sd..].copy_from_slice(&phase[(r + 1) * p..(r + 2) * p]);
    }
    let hidden_layers = net.mlp.len() - 1;
    for k in 0..hidden_layers {
        let (done, rest) = m.inputs.split_at_mut(k + 1);
        net.mlp[k].forward_rows(rows, &done[k], &mut m.pre);
        for r in 0..rows {
            let span = r * h..(r + 1) * h;
            net.norms[k].forward(
                &m.pre[span.clone()],
                &mut m.normalised[k][span.clone()],
                &mut m.inv_std[k][r * groups..(r + 1) * groups],
                &mut m.affine[span.clone()],
            );
            for (a, v) in rest[0][span.clone()].iter_mut().zip(&m.affine[span]) {
                *a = v.max(0.0);
            }
        }
    }
    net.mlp[hidden_layers].forward_rows(rows, &m.inputs[hidden_layers], &mut m.out);
    for r in 0..rows {
        for i in 0..l {
            let v = &mut m.out[r * 2 * l + l + i];
            m.clamped[r * l + i] = !(LOG_VAR_RANGE.0..=LOG_VAR_RANGE.1).contains(v);
            *v = v.clamp(LOG_VAR_RANGE.0, LOG_VAR_RANGE.1);
        }
    }
}

/// The decoder's part: writes `d.grad.prev`, `d.grad.phase`, adds to `d_z`.
///
/// Without `through_state` (the gradient through the network with respect
/// to `x_{t−1}` is not wanted) the first layer's backward pass computes the
/// `z_t` and `P_t` columns only, and `d.grad.prev` is left as it was.
fn decoder_backward(
    net: &FrozenPrior,
    rows: usize,
    through_state: bool,
    d_next: &[f32],
    d_logits: &[f32],
    d: &mut DecoderRows,
    d_z: &mut [f32],
) {
    let c = &net.config;
    let (sd, l, p, h) = (c.state_dim, c.latent, c.phase_features, c.hidden);
    let width = sd + c.contacts;
    for r in 0..rows {
        let out = &mut d.out[r * width..(r + 1) * width];
        for i in 0..sd {
            out[i] = net.b[i] * d_next[r * sd + i];
        }
        out[sd..].copy_from_slice(&d_logits[r * c.contacts..(r + 1) * c.contacts]);
    }
    d.grad.phase[..rows * p].fill(0.0);
    // Output layer → d [h, P].
    let inputs = net.output.inputs;
    d.grad.a[..rows * inputs].fill(0.0);
    net.output.backward_rows(rows, &d.out, &mut d.grad.a);
    add_phase_columns(rows, &d.grad.a, inputs, p, &mut d.grad.phase);
    for k in (0..net.sines.len()).rev() {
        // d pre-activation = d h ⊙ ω₀·cos(ω₀·pre).
        let inputs = net.sines[k].inputs;
        let above = match net.sines.get(k + 1) {
            Some(next) => next.inputs,
            None => net.output.inputs,
        };
        for ((pre, slope), d_h) in d.pre[..rows * h]
            .chunks_exact_mut(h)
            .zip(d.slopes[k].chunks_exact(h))
            .zip(d.grad.a.chunks_exact(above))
        {
            for ((v, s), g) in pre.iter_mut().zip(slope).zip(&d_h[..h]) {
                *v = g * s;
            }
        }
        d.grad.b[..rows * inputs].fill(0.0);
        let from = if k == 0 && !through_state { sd } else { 0 };
        net.sines[k].backward_rows_from(rows, from, &d.pre, &mut d.grad.b);
        if k > 0 {
            add_phase_columns(rows, &d.grad.b, inputs, p, &mut d.grad.phase);
        }
        std::mem::swap(&mut d.grad.a, &mut d.grad.b);
    }
    // d.grad.a = d [x_{t−1}, z_t, P_t], `[T][sd + l + p]`.
    let width = sd + l + p;
    for r in 0..rows {
        let row = &d.grad.a[r * width..(r + 1) * width];
        if through_state {
            d.grad.prev[r * sd..(r + 1) * sd].copy_from_slice(&row[..sd]);
        }
        for i in 0..l {
            d_z[r * l + i] += row[sd + i];
        }
        for i in 0..p {
            d.grad.phase[r * p + i] += row[sd + l + i];
        }
    }
}

/// The prior MLP's part: `d [μ, log σ²]` → `m.grad.prev`, `m.grad.phase`.
///
/// Without `through_state` only `m.grad.phase` is written: the first layer's
/// backward pass computes the `P_t` columns only, and nothing at all runs
/// without phase features.
fn prior_backward(
    net: &FrozenPrior,
    rows: usize,
    through_state: bool,
    d_mean: &[f32],
    d_log_var: &[f32],
    m: &mut PriorRows,
) {
    let c = &net.config;
    let (sd, l, p, h, groups) = (c.state_dim, c.latent, c.phase_features, c.hidden, c.groups);
    if !through_state && p == 0 {
        return;
    }
    for r in 0..rows {
        for i in 0..l {
            m.d_out[r * 2 * l + i] = d_mean[r * l + i];
            m.d_out[r * 2 * l + l + i] = if m.clamped[r * l + i] {
                0.0
            } else {
                d_log_var[r * l + i]
            };
        }
    }
    let hidden_layers = net.mlp.len() - 1;
    let inputs = net.mlp[hidden_layers].inputs;
    m.grad.a[..rows * inputs].fill(0.0);
    net.mlp[hidden_layers].backward_rows(rows, &m.d_out, &mut m.grad.a);
    for k in (0..hidden_layers).rev() {
        // ReLU, then GroupNorm: d pre-activation into `m.pre`.
        for r in 0..rows {
            let span = r * h..(r + 1) * h;
            let (active, d_active) = (&m.inputs[k + 1][span.clone()], &m.grad.a[span.clone()]);
            for ((v, a), g) in m.affine[span.clone()].iter_mut().zip(active).zip(d_active) {
                *v = if *a > 0.0 { *g } else { 0.0 };
            }
            net.norms[k].backward(
                &m.affine[span.clone()],
                &m.normalised[k][span.clone()],
                &m.inv_std[k][r * groups..(r + 1) * groups],
                &mut m.pre[span],
            );
        }
        let inputs = net.mlp[k].inputs;
        m.grad.b[..rows * inputs].fill(0.0);
        let from = if k == 0 && !through_state { sd } else { 0 };
        net.mlp[k].backward_rows_from(rows, from, &m.pre, &mut m.grad.b);
        std::mem::swap(&mut m.grad.a, &mut m.grad.b);
    }
    // m.grad.a = d [x_{t−1}, P_t], `[T][sd + p]`.
    for r in 0..rows {
        let row = &m.grad.a[r * (sd + p)..(r + 1) * (sd + p)];
        if through_state {
            m.grad.prev[r * sd..(r + 1) * sd].copy_from_slice(&row[..sd]);
        }
        m.grad.phase[r * p..(r + 1) * p].copy_from_slice(&row[sd..]);
    }
}

/// `d_phase[r] += m[r][width − p..]` (the phase columns, last in every
/// layer input) for a `[rows][width]` matrix `m`.
fn add_phase_columns(rows: usize, m: &[f32], width: usize, p: usize, d_phase: &mut [f32]) {
    for r in 0..rows {
        let src = &m[(r + 1) * width - p..(r + 1) * width];
        for (d, v) in d_phase[r * p..(r + 1) * p].iter_mut().zip(src) {
            *d += v;
        }
    }
}
