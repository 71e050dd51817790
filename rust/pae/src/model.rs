//! The periodic autoencoder (DeepPhase, seed C.1) as a burn module.
//!
//! ```text
//! x [B, 63, W+60] ─ conv(k31, valid) ─ BN ─ tanh ─ conv(k31, valid) ─> latent [B, 8, W]
//! latent ─ DFT ─> f, A, b [B, 8]        latent ─ linear per channel ─> (sx, sy) ─ atan2 ─> s [B, 8]
//! A·sin(2π(f·t + s)) + b ─> signal [B, 8, W] ─ conv(k31, same) ─ BN ─ tanh ─ conv(k31, same) ─> y [B, 63, W]
//! ```
//! The loss compares `y` with the `W` centre frames of `x`. `t` runs over the
//! window in seconds with `t = 0` at its centre, so `s` is the phase of the
//! centre frame. See [`crate::config`] for why the encoder is unpadded.

use burn::module::Param;
use burn::nn::conv::{Conv1d, Conv1dConfig};
use burn::nn::{BatchNorm, BatchNormConfig, Initializer, PaddingConfig1d};
use burn::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::config::PaeConfig;
use crate::dft::{Dft, Spectrum};
use crate::error::{PaeError, Result};

/// Per channel a linear map of the channel's window to a 2D vector `(sx, sy)`;
/// the phase shift is `atan2(sy, sx) / 2π`, in cycles, in `(−0.5, 0.5]`.
#[derive(Module, Debug)]
pub struct PhaseShift {
    /// `[channels, window, 2]`
    pub weight: Param<Tensor<3>>,
    /// `[channels, 2]`
    pub bias: Param<Tensor<2>>,
}

impl PhaseShift {
    pub fn new(channels: usize, window: usize, device: &Device) -> PhaseShift {
        // As a torch Linear(window, 2): U(−1/√window, 1/√window).
        let bound = 1.0 / (window as f64).sqrt();
        let init = Initializer::Uniform {
            min: -bound,
            max: bound,
        };
        PhaseShift {
            weight: init.init([channels, window, 2], device),
            bias: init.init([channels, 2], device),
        }
    }

    /// The 2D phase vectors before the angle.
    ///
    /// # Shapes
    /// * `latent`: `[batch, channels, window]`
    /// * output: `[batch, channels, 2]`
    pub fn vectors(&self, latent: Tensor<3>) -> Tensor<3> {
        let per_channel = latent.swap_dims(0, 1); // [C, B, W]
        let v = per_channel.matmul(self.weight.val()); // [C, B, 2]
        let v = v + self.bias.val().unsqueeze_dim::<3>(1); // [C, B, 2]
        v.swap_dims(0, 1) // [B, C, 2]
    }

    /// # Shapes
    /// * `latent`: `[batch, channels, window]`
    /// * output: `[batch, channels]`, cycles
    pub fn forward(&self, latent: Tensor<3>) -> Tensor<2> {
        let v = self.vectors(latent);
        let [b, c, _] = v.dims();
        let sx = v.clone().slice(s![.., .., 0..1]).reshape([b, c]);
        let sy = v.slice(s![.., .., 1..2]).reshape([b, c]);
        sy.atan2(sx).div_scalar(std::f32::consts::TAU)
    }
}

/// The periodic parameters of each window and latent channel.
///
/// # Shapes
/// Each `[batch, channels]`: `shift` in cycles (`(−0.5, 0.5]`), `frequency` in
/// Hz (≥ 0), `amplitude` (≥ 0) and `offset` in latent units.
#[derive(Clone, Debug)]
pub struct PeriodicParams {
    pub shift: Tensor<2>,
    pub frequency: Tensor<2>,
    pub amplitude: Tensor<2>,
    pub offset: Tensor<2>,
}

/// Everything one forward pass computes.
#[derive(Clone, Debug)]
pub struct PaeOutput {
    /// `[batch, input_channels, window]`
    pub reconstruction: Tensor<3>,
    /// `[batch, latent_channels, window]`: the encoder's output.
    pub latent: Tensor<3>,
    /// `[batch, latent_channels, window]`: `A·sin(2π(f·t + s)) + b`.
    pub signal: Tensor<3>,
    pub params: PeriodicParams,
}

/// The periodic autoencoder. Built by [`PaeConfig::init`].
#[derive(Module, Debug)]
pub struct Pae {
    conv1: Conv1d,
    norm1: BatchNorm,
    conv2: Conv1d,
    phase: PhaseShift,
    dft: Dft,
    deconv1: Conv1d,
    denorm1: BatchNorm,
    deconv2: Conv1d,
    /// `[1, 1, window]`: time of each window frame relative to its centre, s.
    times: Tensor<3>,
    /// `[6]`: [`PaeConfig::signature`], stored with the weights and never
    /// trained, so that a weights file knows the config it was made for.
    signature: Param<Tensor<1>>,
    window: usize,
    kernel_size: usize,
    input_channels: usize,
}

impl PaeConfig {
    /// Builds the module on `device` (weights drawn from the device's random
    /// generator: call `device.seed(..)` first for reproducible weights).
    ///
    /// # Panics
    /// When the config is invalid ([`PaeConfig::validate`] says why).
    pub fn init(&self, device: &Device) -> Pae {
        if let Err(e) = self.validate() {
            panic!("PaeConfig::init: {e}");
        }
        let k = self.kernel_size;
        let same = PaddingConfig1d::Explicit((k - 1) / 2, (k - 1) / 2);
        let conv = |i, o, padding| {
            Conv1dConfig::new(i, o, k)
                .with_padding(padding)
                .init(device)
        };
        let norm = |c| {
            BatchNormConfig::new(c)
                .with_momentum(self.batch_norm_momentum)
                .init(device)
        };
        let w = self.window;
        let half = (w - 1) as f32 / 2.0;
        let times: Vec<f32> = (0..w).map(|n| (n as f32 - half) / self.fps).collect();
        let signature = Tensor::from_data(TensorData::new(self.signature().to_vec(), [6]), device);
        Pae {
            conv1: conv(
                self.input_channels,
                self.hidden_channels,
                PaddingConfig1d::Valid,
            ),
            norm1: norm(self.hidden_channels),
            conv2: conv(
                self.hidden_channels,
                self.latent_channels,
                PaddingConfig1d::Valid,
            ),
            phase: PhaseShift::new(self.latent_channels, w, device),
            dft: Dft::new(w, self.fps, device),
            deconv1: conv(self.latent_channels, self.hidden_channels, same.clone()),
            denorm1: norm(self.hidden_channels),
            deconv2: conv(self.hidden_channels, self.input_channels, same),
            times: Tensor::from_data(TensorData::new(times, [1, 1, w]), device),
            signature: Param::from_tensor(signature).set_require_grad(false),
            window: w,
            kernel_size: k,
            input_channels: self.input_channels,
        }
    }
}

impl PaeConfig {
    /// Builds the module with weights drawn from a ChaCha8 generator seeded by
    /// `seed`: the same seed gives the same weights on any machine and thread
    /// (burn's device generator is global to the process). Weights and biases
    /// of every convolution and of the phase layer are uniform in
    /// `±1/√fan_in` (PyTorch's default); batch norms start at γ = 1, β = 0.
    pub fn init_seeded(&self, device: &Device, seed: u64) -> Pae {
        let mut m = self.init(device);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let uniform = |shape: Vec<usize>, fan_in: usize, rng: &mut ChaCha8Rng| {
            let bound = 1.0 / (fan_in as f32).sqrt();
            let n: usize = shape.iter().product();
            let v: Vec<f32> = (0..n).map(|_| rng.random_range(-bound..bound)).collect();
            TensorData::new(v, shape)
        };
        for conv in [&mut m.conv1, &mut m.conv2, &mut m.deconv1, &mut m.deconv2] {
            let dims = conv.weight.lazy_shape().to_vec();
            let fan_in = dims[1] * dims[2];
            conv.weight = Param::from_data(uniform(dims, fan_in, &mut rng), device);
            if let Some(b) = &conv.bias {
                let dims = b.lazy_shape().to_vec();
                conv.bias = Some(Param::from_data(uniform(dims, fan_in, &mut rng), device));
            }
        }
        let w = self.window;
        m.phase.weight = Param::from_data(
            uniform(vec![self.latent_channels, w, 2], w, &mut rng),
            device,
        );
        m.phase.bias =
            Param::from_data(uniform(vec![self.latent_channels, 2], w, &mut rng), device);
        m
    }
}

impl Pae {
    /// Frames of input one window needs: `window + 2·(kernel − 1)`.
    pub fn input_frames(&self) -> usize {
        self.window + 2 * (self.kernel_size - 1)
    }

    pub fn window(&self) -> usize {
        self.window
    }

    /// Checks the signature stored in the weights against `config`.
    pub fn check_signature(&self, config: &PaeConfig) -> Result<()> {
        let stored: Vec<f32> = self
            .signature
            .val()
            .into_data()
            .try_into_vec()
            .map_err(|e| {
                PaeError::ConfigMismatch(format!("unreadable weights signature: {e:?}"))
            })?;
        let expected = config.signature();
        if stored.len() != expected.len()
            || stored
                .iter()
                .zip(&expected)
                .any(|(a, b)| (a - b).abs() > 1e-4 * b.abs().max(1.0))
        {
            let names = [
                "input_channels",
                "hidden_channels",
                "latent_channels",
                "kernel_size",
                "window",
                "fps",
            ];
            let show = |v: &[f32]| {
                names
                    .iter()
                    .zip(v)
                    .map(|(n, x)| format!("{n}={x}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            return Err(PaeError::ConfigMismatch(format!(
                "the weights were made for {{{}}}, the config says {{{}}}",
                show(&stored),
                show(&expected)
            )));
        }
        Ok(())
    }

    /// The encoder. Valid convolutions: the output is `2·(kernel − 1)` frames
    /// shorter than the input, and its frame `i` sits over input frame
    /// `i + kernel − 1`.
    ///
    /// # Shapes
    /// * `x`: `[batch, input_channels, frames]` (normalised velocities)
    /// * output: `[batch, latent_channels, frames − 2·(kernel − 1)]`
    pub fn encode(&self, x: Tensor<3>) -> Tensor<3> {
        let h = self.conv1.forward(x); // [B, H, L − (k−1)]
        let h = self.norm1.forward(h).tanh();
        self.conv2.forward(h) // [B, C, L − 2(k−1)]
    }

    /// Periodic parameters of latent windows.
    ///
    /// # Shapes
    /// * `latent`: `[batch, latent_channels, window]`
    /// * output: each `[batch, latent_channels]`
    pub fn periodic(&self, latent: Tensor<3>) -> PeriodicParams {
        let Spectrum {
            frequency,
            amplitude,
            offset,
        } = self.dft.forward(latent.clone());
        let shift = self.phase.forward(latent);
        PeriodicParams {
            shift,
            frequency,
            amplitude,
            offset,
        }
    }

    /// `A·sin(2π(f·t + s)) + b` over the window.
    ///
    /// # Shapes
    /// * params: each `[batch, latent_channels]`
    /// * output: `[batch, latent_channels, window]`
    pub fn signal(&self, p: &PeriodicParams) -> Tensor<3> {
        let col = |t: &Tensor<2>| t.clone().unsqueeze_dim::<3>(2); // [B, C, 1]
        let arg = (col(&p.frequency) * self.times.clone() + col(&p.shift))
            .mul_scalar(std::f32::consts::TAU); // [B, C, W]
        col(&p.amplitude) * arg.sin() + col(&p.offset)
    }

    /// The decoder ("same" padding).
    ///
    /// # Shapes
    /// * `signal`: `[batch, latent_channels, window]`
    /// * output: `[batch, input_channels, window]`
    pub fn decode(&self, signal: Tensor<3>) -> Tensor<3> {
        let h = self.deconv1.forward(signal); // [B, H, W]
        let h = self.denorm1.forward(h).tanh();
        self.deconv2.forward(h) // [B, D, W]
    }

    /// # Shapes
    /// * `x`: `[batch, input_channels, input_frames]`
    pub fn forward(&self, x: Tensor<3>) -> PaeOutput {
        let latent = self.encode(x); // [B, C, W]
        let params = self.periodic(latent.clone());
        let signal = self.signal(&params);
        let reconstruction = self.decode(signal.clone());
        PaeOutput {
            reconstruction,
            latent,
            signal,
            params,
        }
    }

    /// The `window` centre frames of the input, what the decoder rebuilds.
    ///
    /// # Shapes
    /// * `x`: `[batch, input_channels, input_frames]`
    /// * output: `[batch, input_channels, window]`
    pub fn target(&self, x: Tensor<3>) -> Tensor<3> {
        let c = self.kernel_size - 1;
        x.slice(s![.., .., c..c + self.window])
    }

    /// Mean squared reconstruction error of each window.
    ///
    /// # Shapes
    /// * `x`: `[batch, input_channels, input_frames]`
    /// * output: `[batch]`
    pub fn window_errors(&self, x: Tensor<3>) -> Tensor<1> {
        let [b, _, _] = x.dims();
        let target = self.target(x.clone());
        let out = self.forward(x);
        (out.reconstruction - target)
            .square()
            .reshape([b as i64, -1])
            .mean_dim(1)
            .reshape([b])
    }

    /// The training loss: mean squared reconstruction error over the batch.
    ///
    /// # Shapes
    /// * `x`: `[batch, input_channels, input_frames]`
    /// * output: `[1]`
    pub fn loss(&self, x: Tensor<3>) -> Tensor<1> {
        let target = self.target(x.clone());
        let out = self.forward(x);
        (out.reconstruction - target).square().mean()
    }

    pub fn input_channels(&self) -> usize {
        self.input_channels
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::smoothing::wrap_half;

    fn values(t: Tensor<2>) -> Vec<f32> {
        t.into_data().try_into_vec().unwrap()
    }

    /// Sliding windows `[n, 1, window]` of a sampled sine of `f0` Hz starting at phase `p0` cycles.
    fn sine_windows(
        f0: f32,
        p0: f32,
        frames: usize,
        window: usize,
        fps: f32,
        device: &Device,
    ) -> Tensor<3> {
        let x: Vec<f32> = (0..frames)
            .map(|t| (std::f32::consts::TAU * (f0 * t as f32 / fps + p0)).sin())
            .collect();
        let n = frames + 1 - window;
        let data: Vec<f32> = (0..n).flat_map(|s| x[s..s + window].to_vec()).collect();
        Tensor::from_data(TensorData::new(data, [n, 1, window]), device)
    }

    /// A phase layer that projects a window on sin and cos of `f0` about its
    /// centre, so that `atan2` gives the phase of an `f0` sine at the centre.
    fn projecting_phase(f0: f32, window: usize, fps: f32, device: &Device) -> PhaseShift {
        let half = (window - 1) as f32 / 2.0;
        let mut w = Vec::with_capacity(window * 2);
        for n in 0..window {
            let a = std::f32::consts::TAU * f0 * (n as f32 - half) / fps;
            w.extend([a.sin(), a.cos()]); // (sx, sy)
        }
        PhaseShift {
            weight: Param::from_data(TensorData::new(w, [1, window, 2]), device),
            bias: Param::from_data(TensorData::new(vec![0.0f32; 2], [1, 2]), device),
        }
    }

    #[test]
    fn a_pure_sine_gives_its_frequency_and_a_phase_that_only_moves_forward() {
        let device = Device::flex();
        let (window, fps, frames) = (61usize, 30.0f32, 200usize);
        let on_bin = 3.0 * fps / window as f32;
        for (f0, tolerance) in [(on_bin, 1e-3f32), (1.1, 0.2)] {
            let windows = sine_windows(f0, 0.1, frames, window, fps, &device);
            let spectrum = Dft::new(window, fps, &device).forward(windows.clone());
            for f in values(spectrum.frequency) {
                assert!((f - f0).abs() < tolerance, "{f0} Hz sine: frequency {f}");
            }
            let s = values(projecting_phase(f0, window, fps, &device).forward(windows));
            let steps: Vec<f32> = s.windows(2).map(|p| wrap_half(p[1] - p[0])).collect();
            assert!(
                steps.iter().all(|d| *d > 0.0),
                "{f0} Hz sine: the phase moved backwards"
            );
            let mean = steps.iter().sum::<f32>() / steps.len() as f32;
            assert!(
                (mean - f0 / fps).abs() < 0.05 * f0 / fps,
                "{f0} Hz: mean step {mean}"
            );
            if f0 == on_bin {
                // Exactly the sine's phase at each window's centre.
                let half = (window - 1) / 2;
                for (i, v) in s.iter().enumerate() {
                    let expect = f0 * (i + half) as f32 / fps + 0.1;
                    assert!(
                        wrap_half(v - expect).abs() < 1e-3,
                        "window {i}: {v} vs {expect}"
                    );
                }
            }
        }
    }

    #[test]
    fn shapes_of_a_forward_pass() {
        let device = Device::flex();
        let c = PaeConfig::new()
            .with_hidden_channels(5)
            .with_latent_channels(3)
            .with_input_channels(7);
        let m = c.init_seeded(&device, 1);
        let x = Tensor::<3>::zeros([2, 7, c.input_frames()], &device);
        let out = m.forward(x.clone());
        assert_eq!(out.latent.dims(), [2, 3, 61]);
        assert_eq!(out.signal.dims(), [2, 3, 61]);
        assert_eq!(out.reconstruction.dims(), [2, 7, 61]);
        assert_eq!(out.params.shift.dims(), [2, 3]);
        assert_eq!(m.window_errors(x).dims(), [2]);
        assert!(m.check_signature(&c).is_ok());
        assert!(matches!(
            m.check_signature(&c.clone().with_fps(60.0)),
            Err(PaeError::ConfigMismatch(_))
        ));
    }

    #[test]
    fn seeded_init_is_reproducible() {
        let device = Device::flex();
        let c = PaeConfig::new()
            .with_hidden_channels(4)
            .with_latent_channels(2)
            .with_input_channels(6)
            .with_kernel_size(5)
            .with_window(9);
        let w = |seed| -> Vec<f32> {
            c.init_seeded(&device, seed)
                .conv1
                .weight
                .val()
                .into_data()
                .try_into_vec()
                .unwrap()
        };
        assert_eq!(w(5), w(5));
        assert_ne!(w(5), w(6));
    }
}
