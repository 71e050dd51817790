//! GELU (the exact, erf form the network was trained with) in one pass
//! forward and one pass backward on the CPU backend.
//!
//! burn's flex backend computes `gelu` and its backward through libm's scalar
//! `erff` and `expf`, about a quarter of a training step of the completion
//! network on one core (`perf record` of `phasemp train completion`). Here
//! `erf` is Abramowitz & Stegun's 7.1.26 (|error| ≤ 1.5e-7) and `exp` a
//! range-reduced polynomial, both branch-free loops the compiler vectorises;
//! the same `exp(−x²/2)` serves the forward erf and the backward density.
//!
//! Other backends (wgpu, cuda) take burn's own `gelu`.

use burn::backend::autodiff::checkpoint::base::Checkpointer;
use burn::backend::autodiff::checkpoint::strategy::CheckpointStrategy;
use burn::backend::autodiff::grads::Gradients;
use burn::backend::autodiff::ops::{unary, Backward, Ops, OpsKind};
use burn::backend::autodiff::Autodiff;
use burn::backend::flex::FlexTensor;
use burn::backend::ops::ActivationOps;
use burn::backend::tensor::FloatTensor;
use burn::backend::{backend_extension, Backend, Dispatch, Flex, TensorMetadata};
use burn::prelude::*;
use burn::tensor::activation;
use rayon::prelude::*;

use super::{contiguous_f32, on_flex, values, CHUNK};

/// The fused GELU as a backend extension: flex's kernels here, autodiff's
/// backward by [`GeluOps::fused_gelu_backward`].
#[backend_extension(Flex, Autodiff)]
pub trait GeluOps: Backend {
    /// `GELU(x) = x·Φ(x)`, element-wise.
    fn fused_gelu(x: FloatTensor<Self>) -> FloatTensor<Self>;
    /// `grad · GELU′(x)`, element-wise (same shapes).
    fn fused_gelu_backward(x: FloatTensor<Self>, grad: FloatTensor<Self>) -> FloatTensor<Self>;
}

/// GELU of any tensor: the fused kernels on flex (with or without autodiff),
/// burn's `gelu` elsewhere.
pub fn gelu<const D: usize>(x: Tensor<D>) -> Tensor<D> {
    if on_flex(&x.device()) {
        Tensor::from_dispatch(<Dispatch as GeluOps>::fused_gelu(x.into_dispatch()))
    } else {
        activation::gelu(x)
    }
}

const FRAC_1_SQRT_2: f32 = std::f32::consts::FRAC_1_SQRT_2;
/// 1/√(2π).
const INV_SQRT_2PI: f32 = 0.398_942_3;

/// `e^y` for `y ≤ 0` (the only arguments here): `2^n · e^r` with
/// `n = round(y·log₂e)`, `|r| ≤ ln2/2`, `e^r` by its degree-6 Taylor
/// polynomial (relative error below 3e-7); 0 below −87.
#[inline(always)]
fn exp_nonpositive(y: f32) -> f32 {
    const LOG2E: f32 = std::f32::consts::LOG2_E;
    const LN2_HI: f32 = 0.693_145_75;
    const LN2_LO: f32 = 1.428_606_8e-6;
    // Adding and subtracting 1.5·2²³ rounds to the nearest integer without a branch.
    const ROUND: f32 = 12_582_912.0;
    let y = y.max(-87.0);
    let n = (y * LOG2E + ROUND) - ROUND;
    let r = (y - n * LN2_HI) - n * LN2_LO;
    let p = 1.0
        + r * (1.0
            + r * (0.5
                + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0 + r * (1.0 / 720.0))))));
    let scale = f32::from_bits(((n as i32 + 127) as u32) << 23);
    p * scale
}

/// `Φ(x)` (the standard normal CDF) and `φ(x)` (its density).
#[inline(always)]
fn cdf_pdf(x: f32) -> (f32, f32) {
    // Abramowitz & Stegun 7.1.26 for erf(z), z = |x|/√2 ≥ 0.
    const P: f32 = 0.327_591_1;
    const A1: f32 = 0.254_829_6;
    const A2: f32 = -0.284_496_74;
    const A3: f32 = 1.421_413_7;
    const A4: f32 = -1.453_152;
    const A5: f32 = 1.061_405_4;
    let z = x.abs() * FRAC_1_SQRT_2;
    let t = 1.0 / (1.0 + P * z);
    let e = exp_nonpositive(-z * z);
    let erf = 1.0 - t * (A1 + t * (A2 + t * (A3 + t * (A4 + t * A5)))) * e;
    let half = 0.5 * erf.copysign(x);
    (0.5 + half, INV_SQRT_2PI * e)
}

#[inline(always)]
fn gelu_scalar(x: f32) -> f32 {
    x * cdf_pdf(x).0
}

#[inline(always)]
fn gelu_grad_scalar(x: f32, g: f32) -> f32 {
    let (cdf, pdf) = cdf_pdf(x);
    g * (cdf + x * pdf)
}

fn map_into(out: &mut [f32], x: &[f32], f: impl Fn(f32) -> f32 + Sync) {
    if x.len() <= CHUNK {
        out.iter_mut().zip(x).for_each(|(o, &v)| *o = f(v));
    } else {
        out.par_chunks_mut(CHUNK)
            .zip(x.par_chunks(CHUNK))
            .for_each(|(o, x)| o.iter_mut().zip(x).for_each(|(o, &v)| *o = f(v)));
    }
}

fn zip_into(out: &mut [f32], x: &[f32], g: &[f32], f: impl Fn(f32, f32) -> f32 + Sync) {
    if x.len() <= CHUNK {
        out.iter_mut()
            .zip(x.iter().zip(g))
            .for_each(|(o, (&a, &b))| *o = f(a, b));
    } else {
        out.par_chunks_mut(CHUNK)
            .zip(x.par_chunks(CHUNK).zip(g.par_chunks(CHUNK)))
            .for_each(|(o, (x, g))| {
                o.iter_mut()
                    .zip(x.iter().zip(g))
                    .for_each(|(o, (&a, &b))| *o = f(a, b))
            });
    }
}

impl GeluOps for Flex {
    fn fused_gelu(x: FlexTensor) -> FlexTensor {
        let Some([xc]) = contiguous_f32([&x]) else {
            return Flex::gelu(x);
        };
        let mut out = vec![0f32; values(&xc).len()];
        map_into(&mut out, values(&xc), gelu_scalar);
        FlexTensor::from_data(TensorData::new(out, x.shape()))
    }

    fn fused_gelu_backward(x: FlexTensor, grad: FlexTensor) -> FlexTensor {
        let Some([xc, gc]) = contiguous_f32([&x, &grad]) else {
            return Flex::gelu_backward(x, grad);
        };
        debug_assert_eq!(values(&xc).len(), values(&gc).len());
        let mut out = vec![0f32; values(&xc).len()];
        zip_into(&mut out, values(&xc), values(&gc), gelu_grad_scalar);
        FlexTensor::from_data(TensorData::new(out, x.shape()))
    }
}

impl<B: Backend + GeluOps, C: CheckpointStrategy> GeluOps for Autodiff<B, C> {
    fn fused_gelu(x: FloatTensor<Self>) -> FloatTensor<Self> {
        #[derive(Debug)]
        struct FusedGeluBackward;

        impl<B: Backend + GeluOps> Backward<B, 1> for FusedGeluBackward {
            /// The forward's input.
            type State = FloatTensor<B>;

            fn backward(
                self,
                ops: Ops<Self::State, 1>,
                grads: &mut Gradients,
                _checkpointer: &mut Checkpointer,
            ) {
                let x = ops.state;
                unary::<B, _>(ops.parents, ops.node, grads, |grad| {
                    B::fused_gelu_backward(x, grad)
                });
            }
        }

        match FusedGeluBackward
            .prepare::<C>([x.node()])
            .compute_bound()
            .stateful()
        {
            OpsKind::Tracked(prep) => {
                let input = x.primitive().clone();
                prep.finish(input.clone(), B::fused_gelu(input))
            }
            OpsKind::UnTracked(prep) => prep.finish(B::fused_gelu(x.into_primitive())),
        }
    }

    fn fused_gelu_backward(x: FloatTensor<Self>, grad: FloatTensor<Self>) -> FloatTensor<Self> {
        // Only reached when differentiating twice; burn's own op is enough there.
        <Self as ActivationOps<Self>>::gelu_backward(x, grad)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn exact_gelu(x: f64) -> f64 {
        0.5 * x * (1.0 + reference_erf(x / std::f64::consts::SQRT_2))
    }

    /// erf by its Taylor series (|x| ≤ 3) or continued fraction, in f64: a
    /// reference independent of the kernel's approximation.
    fn reference_erf(x: f64) -> f64 {
        let s = x.signum();
        let x = x.abs();
        if x > 6.0 {
            return s;
        }
        if x < 3.0 {
            let (mut term, mut sum, mut n) = (x, x, 0.0f64);
            loop {
                n += 1.0;
                term *= -x * x / n;
                let add = term / (2.0 * n + 1.0);
                sum += add;
                if add.abs() < 1e-17 {
                    break;
                }
            }
            return s * sum * 2.0 / std::f64::consts::PI.sqrt();
        }
        // erfc by the continued fraction, evaluated bottom-up.
        let mut f = 0.0f64;
        for k in (1..60).rev() {
            f = (k as f64 / 2.0) / (x + f);
        }
        let erfc = (-x * x).exp() / std::f64::consts::PI.sqrt() / (x + f);
        s * (1.0 - erfc)
    }

    #[test]
    fn the_kernels_match_the_exact_gelu_and_its_derivative() {
        let mut worst = (0f64, 0f64, 0f64);
        for i in -2000..=2000 {
            let x = i as f64 * 0.005; // −10 … 10
            let got = gelu_scalar(x as f32) as f64;
            worst.0 = worst.0.max((got - exact_gelu(x)).abs());
            let h = 1e-4;
            let slope = (exact_gelu(x + h) - exact_gelu(x - h)) / (2.0 * h);
            let d = gelu_grad_scalar(x as f32, 1.0) as f64;
            worst.1 = worst.1.max((d - slope).abs());
            // Against the exponential of the same f32 argument, down to −87 (below: 0).
            let y = -(x * x) as f32;
            if y >= -87.0 {
                let reference = (y as f64).exp();
                let e = exp_nonpositive(y) as f64;
                worst.2 = worst.2.max((e - reference).abs() / reference);
            }
        }
        assert!(worst.0 < 2e-6, "GELU error {}", worst.0);
        assert!(worst.1 < 2e-6, "GELU′ error {}", worst.1);
        assert!(worst.2 < 1e-6, "exp relative error {}", worst.2);
    }

    #[test]
    fn the_fused_op_gives_burns_values_and_gradients() {
        let device = Device::flex().autodiff();
        assert!(on_flex(&device), "the fused path is the one under test");
        let values: Vec<f32> = (0..70_000)
            .map(|i| ((i * 37 % 1001) as f32 - 500.0) / 80.0)
            .collect();
        let make = || {
            Tensor::<2>::from_data(TensorData::new(values.clone(), [700, 100]), &device)
                .require_grad()
        };
        let weights = Tensor::<2>::from_data(
            TensorData::new(
                (0..70_000)
                    .map(|i| (i % 13) as f32 - 6.0)
                    .collect::<Vec<_>>(),
                [700, 100],
            ),
            &device,
        );
        let (a, b) = (make(), make());
        let ya = gelu(a.clone());
        let yb = activation::gelu(b.clone());
        let ga = (ya.clone() * weights.clone()).sum().backward();
        let gb = (yb.clone() * weights).sum().backward();
        let diff = |p: Tensor<2>, q: Tensor<2>| -> f32 { (p - q).abs().max().into_scalar::<f32>() };
        assert!(diff(ya, yb) < 1e-5);
        let (da, db) = (a.grad(&ga).unwrap(), b.grad(&gb).unwrap());
        assert!(diff(da, db) < 1e-4);
    }
}
