//! The completion network as a burn module.
//!
//! ```text
//! input [B, F, INPUT + P] ─ Linear ─> h [B, F, width]
//! block (×dilations):  h += W₂ · GELU(W₁ · [LN(h)_{f−d}, LN(h)_f, LN(h)_{f+d}])   (zeros past the ends)
//! window block (optional, after the first half of the blocks):
//!     h += Widen · Spread · MLP(flatten(Pool · Narrow · LN(h)))   (Pool [S, F], Spread [F, S])
//! LN ─ Linear (zero-initialised) ─> residual [B, F, OUTPUT]
//! ```
//!
//! Training may drop each block's hidden units ([`CompletionNet::with_dropout`]);
//! the rate is a training setting, not stored with the weights.

use burn::module::Param;
use burn::nn::{LayerNorm, LayerNormConfig, Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::ops::PadMode;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::config::CompletionConfig;
use crate::error::{CompletionError, Result};
#[cfg(feature = "flex")]
use crate::kernels::{gelu::gelu, layer_norm::layer_norm};
#[cfg(not(feature = "flex"))]
use burn::tensor::activation::gelu;

/// burn's LayerNorm where the fused kernels are not built.
#[cfg(not(feature = "flex"))]
fn layer_norm<const D: usize>(norm: &LayerNorm, x: Tensor<D>, _epsilon: f64) -> Tensor<D> {
    norm.forward(x)
}

/// `ε` of every LayerNorm (burn's default), which the fused kernel is given.
const LAYER_NORM_EPSILON: f64 = 1e-5;

/// One residual temporal block.
#[derive(Module, Debug)]
pub struct TemporalBlock {
    pub norm: LayerNorm,
    pub mix: Linear,
    pub project: Linear,
    dilation: usize,
    /// Share of the hidden units dropped in a forward pass on an autodiff
    /// device (training); 0 elsewhere or when not set.
    dropout: f64,
}

impl TemporalBlock {
    /// # Shapes
    /// `h`: `[B, F, width]` → `[B, F, width]`.
    pub fn forward(&self, h: Tensor<3>) -> Tensor<3> {
        let [_, frames, _] = h.dims();
        let x = layer_norm(&self.norm, h.clone(), LAYER_NORM_EPSILON);
        let d = self.dilation;
        let padded = x
            .clone()
            .pad([(0, 0), (d, d), (0, 0)], PadMode::Constant(0.0));
        let before = padded.clone().narrow(1, 0, frames); // x[f − d]
        let after = padded.narrow(1, 2 * d, frames); // x[f + d]
        let u = Tensor::cat(vec![before, x, after], 2);
        let hidden = gelu(self.mix.forward(u));
        h + self.project.forward(drop_units(hidden, self.dropout))
    }
}

/// Inverted dropout: each entry zeroed with probability `rate`, the rest
/// scaled by `1 / (1 − rate)`; `x` itself off an autodiff device or at rate 0.
/// Not `burn::nn::Dropout`: that module carries a `training` parameter, which
/// would join the stored record and set the shipped weights' files apart.
fn drop_units<const D: usize>(x: Tensor<D>, rate: f64) -> Tensor<D> {
    if rate <= 0.0 || !x.device().is_autodiff() {
        return x;
    }
    let keep = 1.0 - rate;
    let mask = x.random_like(burn::tensor::Distribution::Bernoulli(keep));
    (x * mask).mul_scalar(1.0 / keep)
}

/// The window-wide block: every frame's features (layer-normed, narrowed to
/// a span width) averaged over `spans` equal spans of the window, one MLP
/// over all spans at once, its output widened back, spread to the frames by
/// linear interpolation between the spans' centres and added to them. Its
/// last layer starts at zero, so a network grown by it computes what it did.
#[derive(Module, Debug)]
pub struct WindowBlock {
    pub norm: LayerNorm,
    pub narrow: Linear,
    pub mix: Linear,
    pub project: Linear,
    pub widen: Linear,
    spans: usize,
}

/// `[spans, frames]` averaging each span's frames and `[frames, spans]`
/// interpolating between the spans' centres (rows sum to 1). Span `s` covers
/// frames `⌊s·F/S⌋ .. max(⌊(s+1)·F/S⌋, ⌊s·F/S⌋ + 1)`.
pub fn span_matrices(frames: usize, spans: usize) -> (Vec<f32>, Vec<f32>) {
    let mut pool = vec![0.0f32; spans * frames];
    let mut centres = Vec::with_capacity(spans);
    for s in 0..spans {
        let start = (s * frames / spans).min(frames - 1);
        let end = ((s + 1) * frames / spans).max(start + 1).min(frames);
        for f in start..end {
            pool[s * frames + f] = 1.0 / (end - start) as f32;
        }
        centres.push(0.5 * (start + end - 1) as f32);
    }
    let mut spread = vec![0.0f32; frames * spans];
    for f in 0..frames {
        let x = f as f32;
        let row = &mut spread[f * spans..(f + 1) * spans];
        match centres.iter().position(|&c| c > x) {
            Some(0) => row[0] = 1.0,
            None => row[spans - 1] = 1.0,
            Some(hi) => {
                let lo = hi - 1;
                let gap = centres[hi] - centres[lo];
                let t = if gap > 0.0 {
                    (x - centres[lo]) / gap
                } else {
                    1.0
                };
                row[lo] += 1.0 - t;
                row[hi] += t;
            }
        }
    }
    (pool, spread)
}

impl WindowBlock {
    /// # Shapes
    /// `h`: `[B, F, width]` → `[B, F, width]`.
    pub fn forward(&self, h: Tensor<3>) -> Tensor<3> {
        let [batch, frames, _] = h.dims();
        let device = h.device();
        let spans = self.spans;
        let (pool, spread) = span_matrices(frames, spans);
        let pool = Tensor::<2>::from_data(TensorData::new(pool, [spans, frames]), &device)
            .unsqueeze::<3>()
            .expand([batch, spans, frames]);
        let spread = Tensor::<2>::from_data(TensorData::new(spread, [frames, spans]), &device)
            .unsqueeze::<3>()
            .expand([batch, frames, spans]);
        let x = self
            .narrow
            .forward(layer_norm(&self.norm, h.clone(), LAYER_NORM_EPSILON));
        let span_width = x.dims()[2];
        let flat = pool.matmul(x).reshape([batch, 1, spans * span_width]);
        let mixed = self.project.forward(gelu(self.mix.forward(flat)));
        let per_span = mixed.reshape([batch, spans, span_width]);
        h + self.widen.forward(spread.matmul(per_span))
    }
}

#[derive(Module, Debug)]
pub struct CompletionNet {
    pub embed: Linear,
    pub blocks: Vec<TemporalBlock>,
    /// After the first half of `blocks` ([`CompletionConfig::window_spans`]).
    pub window: Option<WindowBlock>,
    pub norm: LayerNorm,
    pub output: Linear,
    /// [`CompletionConfig::signature`], stored with the weights and never trained.
    signature: Param<Tensor<1>>,
}

impl CompletionConfig {
    /// The module with seeded weights (Kaiming-uniform layers, zero output layer).
    pub fn init(&self, device: &Device) -> CompletionNet {
        self.init_seeded(device, 0)
    }

    pub fn init_seeded(&self, device: &Device, seed: u64) -> CompletionNet {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut linear = |i: usize, o: usize, scale: f32| {
            let mut l = LinearConfig::new(i, o).init(device);
            let bound = scale / (i as f32).sqrt();
            let w: Vec<f32> = (0..i * o)
                .map(|_| rng.random_range(-bound..=bound))
                .collect();
            l.weight = Param::from_data(TensorData::new(w, [i, o]), device);
            l.bias = Some(Param::from_data(
                TensorData::new(vec![0.0f32; o], [o]),
                device,
            ));
            l
        };
        let w = self.width;
        let embed = linear(self.input(), w, 3f32.sqrt());
        let blocks = self
            .dilations
            .iter()
            .map(|&dilation| TemporalBlock {
                norm: LayerNormConfig::new(w)
                    .with_epsilon(LAYER_NORM_EPSILON)
                    .init(device),
                mix: linear(3 * w, self.hidden, 6f32.sqrt()),
                // Small so that the residual stream starts near the embedding.
                project: linear(self.hidden, w, 0.5),
                dilation,
                dropout: 0.0,
            })
            .collect();
        let window = (self.window_spans > 0).then(|| {
            let (spans, sw) = (self.window_spans, self.window_span_width);
            let mut widen = linear(sw, w, 0.0);
            widen.weight = Param::from_data(TensorData::new(vec![0.0f32; sw * w], [sw, w]), device);
            WindowBlock {
                norm: LayerNormConfig::new(w)
                    .with_epsilon(LAYER_NORM_EPSILON)
                    .init(device),
                narrow: linear(w, sw, 3f32.sqrt()),
                mix: linear(spans * sw, self.window_hidden, 6f32.sqrt()),
                project: linear(self.window_hidden, spans * sw, 0.5),
                widen,
                spans,
            }
        });
        let mut output = linear(w, self.output(), 0.0);
        output.weight = Param::from_data(
            TensorData::new(vec![0.0f32; w * self.output()], [w, self.output()]),
            device,
        );
        CompletionNet {
            embed,
            blocks,
            window,
            norm: LayerNormConfig::new(w)
                .with_epsilon(LAYER_NORM_EPSILON)
                .init(device),
            output,
            signature: Param::from_tensor(Tensor::from_data(
                TensorData::new(self.signature(), [self.signature().len()]),
                device,
            ))
            .set_require_grad(false),
        }
    }
}

impl CompletionNet {
    /// # Shapes
    /// `input`: `[B, F, INPUT + P]` (normalised) → residual `[B, F, OUTPUT]`.
    pub fn forward(&self, input: Tensor<3>) -> Tensor<3> {
        let mut h = self.embed.forward(input);
        let half = self.blocks.len() / 2;
        for (i, block) in self.blocks.iter().enumerate() {
            if i == half {
                if let Some(window) = &self.window {
                    h = window.forward(h);
                }
            }
            h = block.forward(h);
        }
        self.output
            .forward(layer_norm(&self.norm, h, LAYER_NORM_EPSILON))
    }

    /// This network grown to `config`'s shape, computing what it computed
    /// until it is trained: observed positions read after the inputs it
    /// reads (their embedding weights zero) and/or each block's hidden layer
    /// widened (the new units' incoming weights seeded as
    /// [`CompletionConfig::init_seeded`] would, their outgoing weights zero).
    /// `config` must equal this network's but for
    /// [`CompletionConfig::observed_positions`] and a hidden width no smaller.
    pub fn widened(
        self,
        from: &CompletionConfig,
        config: &CompletionConfig,
    ) -> Result<CompletionNet> {
        let mut same = config.clone();
        same.observed_positions = from.observed_positions;
        same.hidden = from.hidden;
        let adds_window = from.window_spans == 0 && config.window_spans > 0;
        if adds_window {
            same.window_spans = 0;
            same.window_span_width = from.window_span_width;
            same.window_hidden = from.window_hidden;
        }
        if &same != from || config.input() < from.input() || config.hidden < from.hidden {
            return Err(CompletionError::ConfigMismatch(
                "a network can only be widened to read observed positions besides what it reads, \
                 to a wider hidden layer or by a window-wide block, its other settings kept"
                    .into(),
            ));
        }
        let [rows, width] = self.embed.weight.dims();
        if rows != from.input() {
            return Err(CompletionError::ConfigMismatch(format!(
                "the network reads {rows} inputs, its config says {}",
                from.input()
            )));
        }
        let device = self.embed.weight.device();
        let mut out = config.init_seeded(&device, 0);
        let added = Tensor::<2>::zeros([config.input() - rows, width], &device);
        out.embed.weight = Param::from_tensor(Tensor::cat(vec![self.embed.weight.val(), added], 0));
        out.embed.bias = self.embed.bias;
        let extra = config.hidden - from.hidden;
        let blocks = std::mem::take(&mut out.blocks);
        out.blocks = self
            .blocks
            .into_iter()
            .zip(blocks)
            .map(|(old, mut new)| {
                if extra > 0 {
                    let fresh = new.mix.weight.val().narrow(1, from.hidden, extra);
                    new.mix.weight =
                        Param::from_tensor(Tensor::cat(vec![old.mix.weight.val(), fresh], 1));
                    new.mix.bias = old.mix.bias.map(|b| {
                        Param::from_tensor(Tensor::cat(
                            vec![b.val(), Tensor::zeros([extra], &device)],
                            0,
                        ))
                    });
                    new.project.weight = Param::from_tensor(Tensor::cat(
                        vec![
                            old.project.weight.val(),
                            Tensor::zeros([extra, width], &device),
                        ],
                        0,
                    ));
                    new.project.bias = old.project.bias;
                    new.norm = old.norm;
                    new
                } else {
                    old
                }
            })
            .collect();
        if !adds_window {
            out.window = self.window;
        }
        out.norm = self.norm;
        out.output = self.output;
        Ok(out)
    }

    /// This network with `rate` of every temporal block's hidden units dropped
    /// while it trains (on an autodiff device; inference is untouched).
    pub fn with_dropout(mut self, rate: f64) -> CompletionNet {
        for block in &mut self.blocks {
            block.dropout = rate;
        }
        self
    }

    /// Checks the signature stored in the weights against `config`.
    pub fn check_signature(&self, config: &CompletionConfig) -> Result<()> {
        let stored: Vec<f32> = self
            .signature
            .val()
            .into_data()
            .try_into_vec::<f32>()
            .map_err(|e| {
                CompletionError::ConfigMismatch(format!("unreadable weights signature: {e:?}"))
            })?;
        let expected = config.signature();
        if stored != expected {
            return Err(CompletionError::ConfigMismatch(format!(
                "the weights were made for the network with signature {stored:?}, not {expected:?}"
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dropout_zeroes_units_and_keeps_the_mean_only_where_a_backward_can_follow() {
        let device = phasemp_pae::default_device();
        let ones = || Tensor::<2>::ones([64, 64], &device);
        let same: Vec<f32> = drop_units(ones(), 0.25).into_data().to_vec().unwrap();
        assert!(same.iter().all(|&v| v == 1.0), "inference drops nothing");
        let training = device.clone().autodiff();
        training.seed(7);
        let x = Tensor::<2>::ones([64, 64], &training);
        let dropped: Vec<f32> = drop_units(x, 0.25).into_data().to_vec().unwrap();
        let zeros = dropped.iter().filter(|&&v| v == 0.0).count();
        let kept = dropped
            .iter()
            .filter(|&&v| (v - 4.0 / 3.0).abs() < 1e-5)
            .count();
        assert_eq!(
            zeros + kept,
            dropped.len(),
            "each unit is dropped or scaled by 1/(1 − p)"
        );
        let share = zeros as f64 / dropped.len() as f64;
        assert!((share - 0.25).abs() < 0.03, "dropped share {share}");
    }
}
