//! The FFT layer of the PAE as a fixed DFT matrix product (differentiable, any
//! window length): per latent channel, the power-weighted mean frequency (DC
//! left out), the amplitude and the offset of the window.
//!
//! For a window `x_0 … x_(N−1)` and bins `k = 0 … K` (`K = N / 2`, as a real FFT):
//! `Re_k = Σ_n x_n cos(2πkn/N)`, `Im_k = −Σ_n x_n sin(2πkn/N)`,
//! `p_k = Re_k² + Im_k²`, `f_k = k · fps / N` (Hz), and
//! * frequency `f = Σ_(k≥1) f_k p_k / Σ_(k≥1) p_k`,
//! * amplitude `A = 2 √(Σ_(k≥1) p_k) / N` (a sine of amplitude `a` at a bin frequency gives `A = a`),
//! * offset `b = Re_0 / N` (the window's mean).
//!
//! These are DeepPhase's definitions; the tests check them against `rustfft`.

use burn::prelude::*;

/// Keeps the divisions and the square root finite (and differentiable) for an
/// all-constant window.
const POWER_EPSILON: f32 = 1e-8;

/// Fixed DFT basis of one window length.
#[derive(Module, Debug)]
pub struct Dft {
    /// `[window, 1 + 2·bins]`: columns `cos(2πkn/N)` for `k = 0 … bins`, then
    /// `sin(2πkn/N)` for `k = 1 … bins`.
    basis: Tensor<2>,
    /// `[1, bins]`: frequencies of bins `1 … bins`, Hz.
    freqs: Tensor<2>,
    window: usize,
    bins: usize,
}

/// Frequency, amplitude and offset of each window and channel.
///
/// # Shapes
/// Each `[batch, channels]`.
#[derive(Clone, Debug)]
pub struct Spectrum {
    pub frequency: Tensor<2>,
    pub amplitude: Tensor<2>,
    pub offset: Tensor<2>,
}

/// The DFT basis as row-major `[window, 1 + 2·bins]` values (see [`Dft`]).
pub fn dft_basis(window: usize) -> Vec<f32> {
    let bins = window / 2;
    let cols = 1 + 2 * bins;
    let mut m = vec![0.0f32; window * cols];
    for n in 0..window {
        for k in 0..=bins {
            // Reduce k·n modulo N first so the angle stays accurate for long windows.
            let a = std::f64::consts::TAU * ((k * n) % window) as f64 / window as f64;
            m[n * cols + k] = a.cos() as f32;
            if k >= 1 {
                m[n * cols + bins + k] = a.sin() as f32;
            }
        }
    }
    m
}

impl Dft {
    /// The DFT of `window`-frame windows of a signal sampled at `fps`.
    pub fn new(window: usize, fps: f32, device: &Device) -> Dft {
        let bins = window / 2;
        let basis = Tensor::from_data(
            TensorData::new(dft_basis(window), [window, 1 + 2 * bins]),
            device,
        );
        let freqs: Vec<f32> = (1..=bins).map(|k| k as f32 * fps / window as f32).collect();
        let freqs = Tensor::from_data(TensorData::new(freqs, [1, bins]), device);
        Dft {
            basis,
            freqs,
            window,
            bins,
        }
    }

    pub fn window(&self) -> usize {
        self.window
    }

    /// # Shapes
    /// * `x`: `[batch, channels, window]`
    /// * output: [`Spectrum`], each `[batch, channels]`
    pub fn forward(&self, x: Tensor<3>) -> Spectrum {
        let [batch, channels, window] = x.dims();
        assert_eq!(
            window, self.window,
            "Dft: window of {window} frames for a {}-frame basis",
            self.window
        );
        let k = self.bins;
        let flat = x.reshape([batch * channels, window]); // [bc, N]
        let coef = flat.matmul(self.basis.clone()); // [bc, 1 + 2K]
        let dc = coef.clone().slice(s![.., 0..1]); // [bc, 1]
        let re = coef.clone().slice(s![.., 1..k + 1]); // [bc, K]
        let im = coef.slice(s![.., k + 1..2 * k + 1]); // [bc, K]
        let power = re.square() + im.square(); // [bc, K]
        let total = power.clone().sum_dim(1).add_scalar(POWER_EPSILON); // [bc, 1]
        let weighted = (power * self.freqs.clone()).sum_dim(1); // [bc, 1]
        let frequency = (weighted / total.clone()).reshape([batch, channels]);
        let amplitude = total
            .sqrt()
            .mul_scalar(2.0 / window as f32)
            .reshape([batch, channels]);
        let offset = dc.div_scalar(window as f32).reshape([batch, channels]);
        Spectrum {
            frequency,
            amplitude,
            offset,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use rustfft::num_complex::Complex;
    use rustfft::FftPlanner;

    fn values(t: Tensor<2>) -> Vec<f32> {
        t.into_data().try_into_vec().unwrap()
    }

    /// DeepPhase's frequency, amplitude and offset from a real FFT (rustfft), f64.
    fn reference(x: &[f32], fps: f64) -> (f64, f64, f64) {
        let n = x.len();
        let mut buf: Vec<Complex<f64>> = x.iter().map(|v| Complex::new(*v as f64, 0.0)).collect();
        FftPlanner::new().plan_fft_forward(n).process(&mut buf);
        let bins = n / 2;
        let power: Vec<f64> = (1..=bins).map(|k| buf[k].norm_sqr()).collect();
        let total: f64 = power.iter().sum();
        let freq = (1..=bins)
            .map(|k| k as f64 * fps / n as f64 * power[k - 1])
            .sum::<f64>()
            / total;
        (freq, 2.0 * total.sqrt() / n as f64, buf[0].re / n as f64)
    }

    #[test]
    fn agrees_with_rustfft_on_random_signals() {
        let device = Device::flex();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for (window, fps) in [(61usize, 30.0f32), (32, 60.0), (17, 24.0)] {
            let (b, c) = (3, 4);
            let x: Vec<f32> = (0..b * c * window)
                .map(|_| rng.random_range(-2.0f32..2.0) + 0.3)
                .collect();
            let dft = Dft::new(window, fps, &device);
            let s = dft.forward(Tensor::from_data(
                TensorData::new(x.clone(), [b, c, window]),
                &device,
            ));
            let (f, a, o) = (values(s.frequency), values(s.amplitude), values(s.offset));
            for i in 0..b * c {
                let (rf, ra, ro) = reference(&x[i * window..(i + 1) * window], fps as f64);
                assert!(
                    (f[i] as f64 - rf).abs() < 1e-4 * rf.max(1.0),
                    "window {window}: frequency {} vs {rf}",
                    f[i]
                );
                assert!(
                    (a[i] as f64 - ra).abs() < 1e-4 * ra.max(1.0),
                    "window {window}: amplitude {} vs {ra}",
                    a[i]
                );
                assert!(
                    (o[i] as f64 - ro).abs() < 1e-5,
                    "window {window}: offset {} vs {ro}",
                    o[i]
                );
            }
        }
    }

    #[test]
    fn a_sine_on_a_bin_gives_its_frequency_amplitude_and_offset() {
        let device = Device::flex();
        let (n, fps) = (61usize, 30.0f32);
        let f0 = 4.0 * fps / n as f32; // bin 4
        let x: Vec<f32> = (0..n)
            .map(|i| 1.7 * (std::f32::consts::TAU * f0 * i as f32 / fps + 0.4).sin() + 0.25)
            .collect();
        let s = Dft::new(n, fps, &device)
            .forward(Tensor::from_data(TensorData::new(x, [1, 1, n]), &device));
        assert!((values(s.frequency)[0] - f0).abs() < 1e-4);
        assert!((values(s.amplitude)[0] - 1.7).abs() < 1e-4);
        assert!((values(s.offset)[0] - 0.25).abs() < 1e-5);
    }

    #[test]
    fn gradients_agree_with_finite_differences() {
        let device = Device::flex();
        let ad = device.clone().autodiff();
        let (b, c, n, fps) = (1usize, 2usize, 16usize, 30.0f32);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let x: Vec<f32> = (0..b * c * n)
            .map(|_| rng.random_range(-1.0f32..1.0))
            .collect();
        let w: Vec<f32> = (0..3 * b * c)
            .map(|_| rng.random_range(-1.0f32..1.0))
            .collect();
        // A scalar of all three outputs, with fixed random weights.
        let objective = |x: Tensor<3>, dev: &Device| -> Tensor<1> {
            let s = Dft::new(n, fps, dev).forward(x);
            let wt = |k: usize| {
                Tensor::<2>::from_data(
                    TensorData::new(w[k * b * c..(k + 1) * b * c].to_vec(), [b, c]),
                    dev,
                )
            };
            (s.frequency * wt(0)).sum() + (s.amplitude * wt(1)).sum() + (s.offset * wt(2)).sum()
        };
        let xt = Tensor::<3>::from_data(TensorData::new(x.clone(), [b, c, n]), &ad).require_grad();
        let grads = objective(xt.clone(), &ad).backward();
        let g: Vec<f32> = xt.grad(&grads).unwrap().into_data().try_into_vec().unwrap();
        let eval = |v: &[f32]| -> f64 {
            objective(
                Tensor::from_data(TensorData::new(v.to_vec(), [b, c, n]), &device),
                &device,
            )
            .into_scalar::<f32>() as f64
        };
        let h = 1e-2f32;
        for i in 0..x.len() {
            let (mut up, mut down) = (x.clone(), x.clone());
            up[i] += h;
            down[i] -= h;
            let fd = (eval(&up) - eval(&down)) / (2.0 * h as f64);
            assert!(
                (g[i] as f64 - fd).abs() < 2e-2 * fd.abs().max(0.1),
                "d/dx[{i}]: autodiff {} vs finite difference {fd}",
                g[i]
            );
        }
    }
}
