//! The prior network (seed C.2, after HuMoR) as a burn module.
//!
//! ```text
//! prior    [x_{t−1}, P_t]       ─ (Linear ─ GroupNorm ─ ReLU)×4 ─ Linear ─> μ_p, log σ²_p   [B, 48] each
//! encoder  [x_{t−1}, x_t, P_t]  ─ (Linear ─ GroupNorm ─ ReLU)×4 ─ Linear ─> μ_q, log σ²_q
//! decoder  [x_{t−1}, z_t, P_t]  ─ sin(ω₀·Linear) ─ [·, P_t] ─ sin(ω₀·Linear) … ×4 ─ [·, P_t] ─ Linear ─> Δ̂, contact logits
//! x_t = x_{t−1} + a + b ⊙ Δ̂     (normalised state units; a, b from the data statistics)
//! ```
//! All states are normalised by [`crate::stats::NormStats`]; `P_t` is the
//! normalised phase feature vector of the frame being predicted (absent in the
//! no-phase ablation, `phase_features = 0`).

use burn::module::Param;
use burn::nn::{GroupNorm, GroupNormConfig, Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::activation::{log_sigmoid, relu};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::config::PriorConfig;
use crate::error::{PriorError, Result};

/// Log-variances are clamped to this range (σ from 0.0067 to 148) so that an
/// early bad step cannot produce infinities.
pub const LOG_VAR_RANGE: (f32, f32) = (-10.0, 10.0);

/// An MLP to the mean and log-variance of a diagonal Gaussian.
#[derive(Module, Debug)]
pub struct GaussianMlp {
    pub layers: Vec<Linear>,
    pub norms: Vec<GroupNorm>,
    latent: usize,
}

impl GaussianMlp {
    fn new(input: usize, c: &PriorConfig, device: &Device) -> GaussianMlp {
        let mut layers = Vec::new();
        let mut norms = Vec::new();
        let mut width = input;
        for _ in 0..c.mlp_layers - 1 {
            layers.push(LinearConfig::new(width, c.hidden).init(device));
            norms.push(GroupNormConfig::new(c.groups, c.hidden).init(device));
            width = c.hidden;
        }
        layers.push(LinearConfig::new(width, 2 * c.latent).init(device));
        GaussianMlp {
            layers,
            norms,
            latent: c.latent,
        }
    }

    /// # Shapes
    /// `x`: `[batch, input]` → (mean, log-variance), each `[batch, latent]`.
    pub fn forward(&self, x: Tensor<2>) -> (Tensor<2>, Tensor<2>) {
        let mut h = x;
        let last = self.layers.len() - 1;
        for (i, layer) in self.layers.iter().enumerate() {
            h = layer.forward(h);
            if i < last {
                h = relu(self.norms[i].forward(h));
            }
        }
        let [b, _] = h.dims();
        let mean = h.clone().slice(s![.., 0..self.latent]);
        let log_var = h
            .slice(s![.., self.latent..2 * self.latent])
            .clamp(LOG_VAR_RANGE.0, LOG_VAR_RANGE.1);
        debug_assert_eq!(mean.dims(), [b, self.latent]);
        (mean, log_var)
    }
}

/// The SIREN decoder with the phase skip-connected into every layer.
#[derive(Module, Debug)]
pub struct SirenDecoder {
    /// Sine layers; the first reads `[x_{t−1}, z_t, P_t]`, the others `[h, P_t]`.
    pub sines: Vec<Linear>,
    /// Linear output layer on `[h, P_t]`: `state_dim + contacts` values.
    pub output: Linear,
    omega: f32,
    state_dim: usize,
}

impl SirenDecoder {
    fn new(c: &PriorConfig, device: &Device) -> SirenDecoder {
        let p = c.phase_features;
        let mut sines = vec![LinearConfig::new(c.state_dim + c.latent + p, c.hidden).init(device)];
        for _ in 1..c.siren_layers {
            sines.push(LinearConfig::new(c.hidden + p, c.hidden).init(device));
        }
        SirenDecoder {
            sines,
            output: LinearConfig::new(c.hidden + p, c.state_dim + c.contacts).init(device),
            omega: c.siren_omega,
            state_dim: c.state_dim,
        }
    }

    /// # Shapes
    /// `x_prev` `[B, state_dim]`, `z` `[B, latent]`, `phase` `[B, P]` or `None`
    /// → (Δ̂ `[B, state_dim]`, contact logits `[B, contacts]`).
    pub fn forward(
        &self,
        x_prev: Tensor<2>,
        z: Tensor<2>,
        phase: Option<Tensor<2>>,
    ) -> (Tensor<2>, Tensor<2>) {
        let with_phase = |h: Tensor<2>| match &phase {
            Some(p) => Tensor::cat(vec![h, p.clone()], 1),
            None => h,
        };
        let mut h = with_phase(Tensor::cat(vec![x_prev, z], 1));
        for layer in &self.sines {
            h = with_phase(layer.forward(h).mul_scalar(self.omega).sin());
        }
        let out = self.output.forward(h);
        let [_, n] = out.dims();
        let delta = out.clone().slice(s![.., 0..self.state_dim]);
        let contacts = out.slice(s![.., self.state_dim..n]);
        (delta, contacts)
    }
}

/// Prior, encoder and decoder together.
#[derive(Module, Debug)]
pub struct Prior {
    pub prior: GaussianMlp,
    pub encoder: GaussianMlp,
    pub decoder: SirenDecoder,
    /// [`PriorConfig::signature`], stored with the weights and never trained.
    signature: Param<Tensor<1>>,
    phase_features: usize,
    /// 1 when the encoder reads the normalised change instead of `x_t`
    /// ([`PriorConfig::encoder_reads_change`]).
    encoder_reads_change: usize,
}

/// One decoded step.
#[derive(Clone, Debug)]
pub struct Step {
    /// `[B, state_dim]`, normalised.
    pub next: Tensor<2>,
    /// `[B, contacts]`.
    pub contact_logits: Tensor<2>,
}

impl PriorConfig {
    /// Builds the module on `device` (burn's default initialisation; use
    /// [`PriorConfig::init_seeded`] for the SIREN initialisation and
    /// reproducible weights).
    ///
    /// # Panics
    /// When the config is invalid ([`PriorConfig::validate`] says why).
    pub fn init(&self, device: &Device) -> Prior {
        if let Err(e) = self.validate() {
            panic!("PriorConfig::init: {e}");
        }
        let p = self.phase_features;
        let sig = self.signature();
        Prior {
            prior: GaussianMlp::new(self.state_dim + p, self, device),
            encoder: GaussianMlp::new(2 * self.state_dim + p, self, device),
            decoder: SirenDecoder::new(self, device),
            signature: Param::from_tensor(Tensor::from_data(
                TensorData::new(sig.to_vec(), [sig.len()]),
                device,
            ))
            .set_require_grad(false),
            phase_features: p,
            encoder_reads_change: usize::from(self.reads_change()),
        }
    }

    /// Builds the module with weights drawn from a ChaCha8 generator seeded by
    /// `seed` (the same weights on any machine):
    /// * prior and encoder: weights and biases uniform in `±1/√fan_in`
    ///   (PyTorch's default); GroupNorm γ = 1, β = 0;
    /// * decoder (SIREN, Sitzmann et al. 2020): the first sine layer's weights
    ///   uniform in `±1/fan_in`, the other sine layers' and the output layer's
    ///   in `±√(6/fan_in)/ω₀`; biases uniform in `±1/√fan_in`.
    pub fn init_seeded(&self, device: &Device, seed: u64) -> Prior {
        let mut m = self.init(device);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let omega = self.siren_omega;
        for layer in m.prior.layers.iter_mut().chain(m.encoder.layers.iter_mut()) {
            let fan_in = layer.weight.lazy_shape()[0];
            set_uniform(layer, 1.0 / (fan_in as f32).sqrt(), &mut rng, device);
        }
        for (i, layer) in m
            .decoder
            .sines
            .iter_mut()
            .chain(std::iter::once(&mut m.decoder.output))
            .enumerate()
        {
            let fan_in = layer.weight.lazy_shape()[0] as f32;
            let bound = if i == 0 {
                1.0 / fan_in
            } else {
                (6.0 / fan_in).sqrt() / omega
            };
            set_uniform(layer, bound, &mut rng, device);
            // Biases keep the linear default.
            let out = layer.weight.lazy_shape()[1];
            let b = 1.0 / fan_in.sqrt();
            layer.bias = Some(Param::from_data(
                uniform_data(vec![out], b, &mut rng),
                device,
            ));
        }
        m
    }
}

fn uniform_data(shape: Vec<usize>, bound: f32, rng: &mut ChaCha8Rng) -> TensorData {
    let n: usize = shape.iter().product();
    let v: Vec<f32> = (0..n).map(|_| rng.random_range(-bound..=bound)).collect();
    TensorData::new(v, shape)
}

/// Weights `[in, out]` and bias `[out]` uniform in `±bound`.
fn set_uniform(layer: &mut Linear, bound: f32, rng: &mut ChaCha8Rng, device: &Device) {
    let dims = layer.weight.lazy_shape().to_vec();
    layer.weight = Param::from_data(uniform_data(dims.clone(), bound, rng), device);
    layer.bias = Some(Param::from_data(
        uniform_data(vec![dims[1]], bound, rng),
        device,
    ));
}

impl Prior {
    pub fn uses_phase(&self) -> bool {
        self.phase_features > 0
    }

    /// Checks the signature stored in the weights against `config`.
    pub fn check_signature(&self, config: &PriorConfig) -> Result<()> {
        let stored: Vec<f32> = self
            .signature
            .val()
            .into_data()
            .try_into_vec()
            .map_err(|e| {
                PriorError::ConfigMismatch(format!("unreadable weights signature: {e:?}"))
            })?;
        let expected = config.signature();
        if stored.as_slice() != expected.as_slice() {
            return Err(PriorError::ConfigMismatch(format!(
                "the weights were made for the config with signature {stored:?}, not {expected:?} \
                 (state_dim, phase_features, latent, hidden, mlp_layers, groups, siren_layers, omega, fps[, encoder reads the change])"
            )));
        }
        Ok(())
    }

    fn cond(&self, mut parts: Vec<Tensor<2>>, phase: &Option<Tensor<2>>) -> Tensor<2> {
        if let Some(p) = phase {
            parts.push(p.clone());
        }
        Tensor::cat(parts, 1)
    }

    /// `p(z_t | x_{t−1}, P_t)`: (mean, log-variance) `[B, latent]`.
    pub fn prior_dist(
        &self,
        x_prev: Tensor<2>,
        phase: &Option<Tensor<2>>,
    ) -> (Tensor<2>, Tensor<2>) {
        self.prior.forward(self.cond(vec![x_prev], phase))
    }

    /// `q(z_t | x_{t−1}, x_t, P_t)`: (mean, log-variance) `[B, latent]`.
    /// `affine` is the decoder's `(a, b)` (`[1, state_dim]` each): with
    /// [`PriorConfig::encoder_reads_change`] the encoder reads
    /// `(x_t − x_{t−1} − a) / b` in place of `x_t`.
    pub fn posterior(
        &self,
        x_prev: Tensor<2>,
        x_next: Tensor<2>,
        phase: &Option<Tensor<2>>,
        affine: (&Tensor<2>, &Tensor<2>),
    ) -> (Tensor<2>, Tensor<2>) {
        let second = if self.encoder_reads_change == 1 {
            (x_next - x_prev.clone() - affine.0.clone()) / affine.1.clone()
        } else {
            x_next
        };
        self.encoder.forward(self.cond(vec![x_prev, second], phase))
    }

    /// Decodes one step: `x_t = x_{t−1} + a + b ⊙ Δ̂` (`a`, `b`: `[1, state_dim]`,
    /// see [`crate::stats::NormStats::delta_affine`]).
    pub fn decode(
        &self,
        x_prev: Tensor<2>,
        z: Tensor<2>,
        phase: &Option<Tensor<2>>,
        a: &Tensor<2>,
        b: &Tensor<2>,
    ) -> Step {
        let (delta, contact_logits) = self.decoder.forward(x_prev.clone(), z, phase.clone());
        Step {
            next: x_prev + a.clone() + b.clone() * delta,
            contact_logits,
        }
    }
}

/// `KL(q ‖ p)` of diagonal Gaussians, summed over the latent: `[B]`.
pub fn gaussian_kl(
    mean_q: Tensor<2>,
    log_var_q: Tensor<2>,
    mean_p: Tensor<2>,
    log_var_p: Tensor<2>,
) -> Tensor<1> {
    let diff = mean_q - mean_p;
    let ratio = (log_var_q.clone() - log_var_p.clone()).exp();
    let term =
        ratio + diff.powi_scalar(2) * log_var_p.clone().neg().exp() - 1.0 + log_var_p - log_var_q;
    let [b, _] = term.dims();
    term.sum_dim(1).reshape([b]).mul_scalar(0.5)
}

/// Binary cross-entropy of logits against 0/1 labels, mean over everything.
pub fn bce_with_logits(logits: Tensor<2>, labels: Tensor<2>) -> Tensor<1> {
    let pos = log_sigmoid(logits.clone());
    let neg = log_sigmoid(logits.neg());
    (labels.clone() * pos + (labels.neg() + 1.0) * neg)
        .mean()
        .neg()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small() -> PriorConfig {
        PriorConfig::new()
            .with_hidden(32)
            .with_groups(4)
            .with_latent(6)
    }

    #[test]
    fn shapes_with_and_without_phase() {
        let device = Device::flex();
        for c in [
            small(),
            small().with_phase_features(0),
            small().with_encoder_reads_change(Some(true)),
        ] {
            let m = c.init_seeded(&device, 1);
            let x = Tensor::<2>::zeros([5, c.state_dim], &device);
            let phase = c
                .uses_phase()
                .then(|| Tensor::<2>::ones([5, c.phase_features], &device));
            let a = Tensor::<2>::zeros([1, c.state_dim], &device);
            let b = a.clone().add_scalar(1.0);
            let (mp, lp) = m.prior_dist(x.clone(), &phase);
            let (mq, lq) = m.posterior(x.clone(), x.clone(), &phase, (&a, &b));
            for t in [&mp, &lp, &mq, &lq] {
                assert_eq!(t.dims(), [5, 6]);
            }
            let step = m.decode(x, mq, &phase, &a, &b);
            assert_eq!(step.next.dims(), [5, c.state_dim]);
            assert_eq!(step.contact_logits.dims(), [5, c.contacts]);
        }
    }

    #[test]
    fn siren_initialisation_follows_the_paper() {
        let device = Device::flex();
        let c = PriorConfig::new();
        let m = c.init_seeded(&device, 3);
        let values =
            |l: &Linear| -> Vec<f32> { l.weight.val().into_data().try_into_vec().unwrap() };
        let first = values(&m.decoder.sines[0]);
        let fan = (c.state_dim + c.latent + c.phase_features) as f32;
        let bound = 1.0 / fan;
        assert!(first.iter().all(|w| w.abs() <= bound));
        // Uniform in ±bound: variance bound²/3.
        let var = first.iter().map(|w| w * w).sum::<f32>() / first.len() as f32;
        assert!((var / (bound * bound / 3.0) - 1.0).abs() < 0.05, "{var}");
        let hidden = values(&m.decoder.sines[1]);
        let fan = (c.hidden + c.phase_features) as f32;
        let bound = (6.0 / fan).sqrt() / c.siren_omega;
        assert!(hidden.iter().all(|w| w.abs() <= bound));
        let var = hidden.iter().map(|w| w * w).sum::<f32>() / hidden.len() as f32;
        assert!((var / (bound * bound / 3.0) - 1.0).abs() < 0.05, "{var}");
        // With that initialisation, ω₀·(W·h) of a hidden layer fed sin outputs
        // (variance 1/2) has variance 6·½/3 = 1: the activations neither vanish nor saturate.
        assert_eq!(m.decoder.sines.len(), c.siren_layers);
        // Same seed, same weights; another seed, others.
        assert_eq!(values(&c.init_seeded(&device, 3).decoder.sines[1]), hidden);
        assert_ne!(values(&c.init_seeded(&device, 4).decoder.sines[1]), hidden);
    }

    #[test]
    fn the_kl_of_identical_gaussians_is_zero() {
        let device = Device::flex();
        let m = Tensor::<2>::from_data(
            TensorData::new(vec![0.3f32, -1.0, 2.0, 0.0], [2, 2]),
            &device,
        );
        let l = Tensor::<2>::from_data(
            TensorData::new(vec![0.1f32, -2.0, 1.5, 0.0], [2, 2]),
            &device,
        );
        let kl: Vec<f32> = gaussian_kl(m.clone(), l.clone(), m.clone(), l.clone())
            .into_data()
            .try_into_vec()
            .unwrap();
        assert!(kl.iter().all(|v| v.abs() < 1e-6), "{kl:?}");
        // KL(N(1, 1) ‖ N(0, 1)) = ½ per dimension.
        let one = Tensor::<2>::ones([1, 3], &device);
        let zero = Tensor::<2>::zeros([1, 3], &device);
        let kl: Vec<f32> = gaussian_kl(one, zero.clone(), zero.clone(), zero)
            .into_data()
            .try_into_vec()
            .unwrap();
        assert!((kl[0] - 1.5).abs() < 1e-6);
    }

    #[test]
    fn bce_matches_its_definition() {
        let device = Device::flex();
        let logits = Tensor::<2>::from_data(TensorData::new(vec![2.0f32, -1.0], [1, 2]), &device);
        let labels = Tensor::<2>::from_data(TensorData::new(vec![1.0f32, 1.0], [1, 2]), &device);
        let got: f32 = bce_with_logits(logits, labels).into_scalar();
        let s = |x: f32| 1.0 / (1.0 + (-x).exp());
        let want = -(s(2.0).ln() + s(-1.0).ln()) / 2.0;
        assert!((got - want).abs() < 1e-5);
    }
}
