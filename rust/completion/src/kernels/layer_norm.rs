//! LayerNorm over the last axis (biased variance, `ε` inside the square root,
//! per-channel scale and shift: burn's definition) in one pass forward and one
//! pass backward. burn's autodiff has no LayerNorm of its own and records the
//! composition (mean, subtract, square, mean, add, root, divide, scale,
//! shift) with a backward step each.
//!
//! Backward, per row of `C` values with `x̂ = (x − μ)·r`, `r = 1/√(σ² + ε)`
//! and the incoming gradient `g`:
//! `∂x = r·(gγ − mean(gγ) − x̂·mean(gγ·x̂))`, `∂γ = Σ_rows g·x̂`, `∂β = Σ_rows g`.

use burn::backend::autodiff::checkpoint::base::Checkpointer;
use burn::backend::autodiff::checkpoint::strategy::CheckpointStrategy;
use burn::backend::autodiff::grads::Gradients;
use burn::backend::autodiff::ops::{Backward, Ops, OpsKind};
use burn::backend::autodiff::Autodiff;
use burn::backend::flex::FlexTensor;
use burn::backend::ops::ModuleOps;
use burn::backend::tensor::FloatTensor;
use burn::backend::{backend_extension, Backend, Dispatch, Flex, TensorMetadata};
use burn::nn::LayerNorm;
use burn::prelude::*;
use rayon::prelude::*;

use super::{contiguous_f32, on_flex, values, CHUNK};

/// The fused LayerNorm as a backend extension.
#[backend_extension(Flex, Autodiff)]
pub trait LayerNormOps: Backend {
    /// `x̂·γ + β` over the last axis of `x` (`γ`, `β`: `[C]`).
    fn fused_layer_norm(
        x: FloatTensor<Self>,
        gamma: FloatTensor<Self>,
        beta: FloatTensor<Self>,
        epsilon: f64,
    ) -> FloatTensor<Self>;

    /// The gradients `(∂x, ∂γ, ∂β)` of [`LayerNormOps::fused_layer_norm`]
    /// at `x`, given the output's gradient `grad` (shaped like `x`).
    fn fused_layer_norm_backward(
        x: FloatTensor<Self>,
        gamma: FloatTensor<Self>,
        grad: FloatTensor<Self>,
        epsilon: f64,
    ) -> (FloatTensor<Self>, FloatTensor<Self>, FloatTensor<Self>);
}

/// `norm` applied to `x` (`[.., C]`): the fused kernels on flex, burn's
/// module elsewhere (and for a norm without a shift). `epsilon` must be the
/// one `norm` was built with (burn keeps it private).
pub fn layer_norm<const D: usize>(norm: &LayerNorm, x: Tensor<D>, epsilon: f64) -> Tensor<D> {
    let Some(beta) = norm.beta.as_ref() else {
        return norm.forward(x);
    };
    if !on_flex(&x.device()) {
        return norm.forward(x);
    }
    Tensor::from_dispatch(<Dispatch as LayerNormOps>::fused_layer_norm(
        x.into_dispatch(),
        norm.gamma.val().into_dispatch(),
        beta.val().into_dispatch(),
        epsilon,
    ))
}

/// The mean and `1/√(σ² + ε)` of one row.
#[inline(always)]
fn row_moments(row: &[f32], epsilon: f32) -> (f32, f32) {
    let n = row.len() as f32;
    let mean = row.iter().sum::<f32>() / n;
    let var = row.iter().map(|&v| (v - mean) * (v - mean)).sum::<f32>() / n;
    (mean, 1.0 / (var + epsilon).sqrt())
}

fn forward_rows(out: &mut [f32], x: &[f32], gamma: &[f32], beta: &[f32], epsilon: f32) {
    let c = gamma.len();
    let one = |o: &mut [f32], row: &[f32]| {
        let (mean, r) = row_moments(row, epsilon);
        for ((o, &v), (&g, &b)) in o.iter_mut().zip(row).zip(gamma.iter().zip(beta)) {
            *o = (v - mean) * r * g + b;
        }
    };
    let rows_per_chunk = (CHUNK / c).max(1);
    if x.len() <= CHUNK {
        out.chunks_mut(c)
            .zip(x.chunks(c))
            .for_each(|(o, r)| one(o, r));
    } else {
        out.par_chunks_mut(rows_per_chunk * c)
            .zip(x.par_chunks(rows_per_chunk * c))
            .for_each(|(o, x)| {
                o.chunks_mut(c)
                    .zip(x.chunks(c))
                    .for_each(|(o, r)| one(o, r))
            });
    }
}

/// `∂x` into `dx`, and `(∂γ, ∂β)` summed over the rows.
fn backward_rows(
    dx: &mut [f32],
    x: &[f32],
    gamma: &[f32],
    grad: &[f32],
    epsilon: f32,
) -> (Vec<f32>, Vec<f32>) {
    let c = gamma.len();
    // One chunk of rows: ∂x of its rows and its partial sums of ∂γ, ∂β.
    let chunk = |dx: &mut [f32], x: &[f32], grad: &[f32]| -> (Vec<f32>, Vec<f32>) {
        let (mut dgamma, mut dbeta) = (vec![0f32; c], vec![0f32; c]);
        for ((d, row), g) in dx.chunks_mut(c).zip(x.chunks(c)).zip(grad.chunks(c)) {
            let (mean, r) = row_moments(row, epsilon);
            let (mut a, mut b) = (0f32, 0f32);
            for i in 0..c {
                let xhat = (row[i] - mean) * r;
                let gg = g[i] * gamma[i];
                a += gg;
                b += gg * xhat;
                dgamma[i] += g[i] * xhat;
                dbeta[i] += g[i];
            }
            let (a, b) = (a / c as f32, b / c as f32);
            for i in 0..c {
                let xhat = (row[i] - mean) * r;
                d[i] = r * (g[i] * gamma[i] - a - xhat * b);
            }
        }
        (dgamma, dbeta)
    };
    let rows_per_chunk = (CHUNK / c).max(1);
    let add = |(mut ga, mut ba): (Vec<f32>, Vec<f32>), (gb, bb): (Vec<f32>, Vec<f32>)| {
        ga.iter_mut().zip(gb).for_each(|(a, b)| *a += b);
        ba.iter_mut().zip(bb).for_each(|(a, b)| *a += b);
        (ga, ba)
    };
    if x.len() <= CHUNK {
        chunk(dx, x, grad)
    } else {
        let step = rows_per_chunk * c;
        dx.par_chunks_mut(step)
            .zip(x.par_chunks(step).zip(grad.par_chunks(step)))
            .map(|(d, (x, g))| chunk(d, x, g))
            .reduce(|| (vec![0f32; c], vec![0f32; c]), add)
    }
}

impl LayerNormOps for Flex {
    fn fused_layer_norm(
        x: FlexTensor,
        gamma: FlexTensor,
        beta: FlexTensor,
        epsilon: f64,
    ) -> FlexTensor {
        let shape = x.shape();
        let Some([xc, gc, bc]) = contiguous_f32([&x, &gamma, &beta]) else {
            return Flex::layer_norm(x, gamma, Some(beta), epsilon);
        };
        let mut out = vec![0f32; values(&xc).len()];
        forward_rows(
            &mut out,
            values(&xc),
            values(&gc),
            values(&bc),
            epsilon as f32,
        );
        FlexTensor::from_data(TensorData::new(out, shape))
    }

    fn fused_layer_norm_backward(
        x: FlexTensor,
        gamma: FlexTensor,
        grad: FlexTensor,
        epsilon: f64,
    ) -> (FlexTensor, FlexTensor, FlexTensor) {
        let shape = x.shape();
        let c = gamma.shape().num_elements();
        let [xc, gc, dc] = contiguous_f32([&x, &gamma, &grad])
            .expect("the fused LayerNorm's forward ran on f32 tensors");
        let mut dx = vec![0f32; values(&xc).len()];
        let (dgamma, dbeta) = backward_rows(
            &mut dx,
            values(&xc),
            values(&gc),
            values(&dc),
            epsilon as f32,
        );
        (
            FlexTensor::from_data(TensorData::new(dx, shape)),
            FlexTensor::from_data(TensorData::new(dgamma, [c])),
            FlexTensor::from_data(TensorData::new(dbeta, [c])),
        )
    }
}

impl<B: Backend + LayerNormOps, C: CheckpointStrategy> LayerNormOps for Autodiff<B, C> {
    fn fused_layer_norm(
        x: FloatTensor<Self>,
        gamma: FloatTensor<Self>,
        beta: FloatTensor<Self>,
        epsilon: f64,
    ) -> FloatTensor<Self> {
        #[derive(Debug)]
        struct FusedLayerNormBackward;

        impl<B: Backend + LayerNormOps> Backward<B, 3> for FusedLayerNormBackward {
            /// The forward's input and scale, and `ε`.
            type State = (FloatTensor<B>, FloatTensor<B>, f64);

            fn backward(
                self,
                ops: Ops<Self::State, 3>,
                grads: &mut Gradients,
                _checkpointer: &mut Checkpointer,
            ) {
                let [node_x, node_gamma, node_beta] = ops.parents;
                let grad = grads.consume::<B>(&ops.node);
                let (x, gamma, epsilon) = ops.state;
                let (dx, dgamma, dbeta) = B::fused_layer_norm_backward(x, gamma, grad, epsilon);
                if let Some(node) = node_x {
                    grads.register::<B>(node.id, dx);
                }
                if let Some(node) = node_gamma {
                    grads.register::<B>(node.id, dgamma);
                }
                if let Some(node) = node_beta {
                    grads.register::<B>(node.id, dbeta);
                }
            }
        }

        match FusedLayerNormBackward
            .prepare::<C>([x.node(), gamma.node(), beta.node()])
            .compute_bound()
            .stateful()
        {
            OpsKind::Tracked(prep) => {
                let (xp, gp) = (x.primitive().clone(), gamma.primitive().clone());
                let out =
                    B::fused_layer_norm(xp.clone(), gp.clone(), beta.into_primitive(), epsilon);
                prep.finish((xp, gp, epsilon), out)
            }
            OpsKind::UnTracked(prep) => prep.finish(B::fused_layer_norm(
                x.into_primitive(),
                gamma.into_primitive(),
                beta.into_primitive(),
                epsilon,
            )),
        }
    }

    fn fused_layer_norm_backward(
        _x: FloatTensor<Self>,
        _gamma: FloatTensor<Self>,
        _grad: FloatTensor<Self>,
        _epsilon: f64,
    ) -> (FloatTensor<Self>, FloatTensor<Self>, FloatTensor<Self>) {
        unreachable!(
            "the fused LayerNorm's backward runs on the inner backend, never differentiated"
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::nn::LayerNormConfig;

    const EPSILON: f64 = 1e-5;

    #[test]
    fn the_fused_layer_norm_gives_burns_values_and_gradients() {
        let device = Device::flex().autodiff();
        assert!(on_flex(&device), "the fused path is the one under test");
        let c = 128;
        let rows = 300; // 38,400 values: the parallel path
        let values: Vec<f32> = (0..rows * c)
            .map(|i| ((i * 7919 % 1009) as f32 - 504.0) / 97.0 + (i / c) as f32 * 0.01)
            .collect();
        let mut norm = LayerNormConfig::new(c).with_epsilon(EPSILON).init(&device);
        norm.gamma = burn::module::Param::from_data(
            TensorData::new(
                (0..c)
                    .map(|i| 0.5 + i as f32 / c as f32)
                    .collect::<Vec<_>>(),
                [c],
            ),
            &device,
        );
        norm.beta = Some(burn::module::Param::from_data(
            TensorData::new(
                (0..c)
                    .map(|i| (i as f32 - 64.0) / 100.0)
                    .collect::<Vec<_>>(),
                [c],
            ),
            &device,
        ));
        let weights = Tensor::<3>::from_data(
            TensorData::new(
                (0..rows * c)
                    .map(|i| (i % 11) as f32 - 5.0)
                    .collect::<Vec<_>>(),
                [3, rows / 3, c],
            ),
            &device,
        );
        let input = || {
            Tensor::<3>::from_data(TensorData::new(values.clone(), [3, rows / 3, c]), &device)
                .require_grad()
        };
        let (a, b) = (input(), input());
        let ya = layer_norm(&norm, a.clone(), EPSILON);
        let yb = norm.forward(b.clone());
        let ga = (ya.clone() * weights.clone()).sum().backward();
        let gb = (yb.clone() * weights).sum().backward();
        let worst = |p: Tensor<3>, q: Tensor<3>| (p - q).abs().max().into_scalar::<f32>();
        assert!(worst(ya, yb) < 1e-5);
        assert!(worst(a.grad(&ga).unwrap(), b.grad(&gb).unwrap()) < 1e-4);
        let gamma_a = norm.gamma.grad(&ga).unwrap();
        let gamma_b = norm.gamma.grad(&gb).unwrap();
        let rel = (gamma_a.clone() - gamma_b).abs().max().into_scalar::<f32>()
            / gamma_a.abs().max().into_scalar::<f32>();
        assert!(rel < 1e-4, "∂γ relative error {rel}");
        let beta = norm.beta.as_ref().unwrap();
        let (beta_a, beta_b) = (beta.grad(&ga).unwrap(), beta.grad(&gb).unwrap());
        let rel = (beta_a.clone() - beta_b).abs().max().into_scalar::<f32>()
            / beta_a.abs().max().into_scalar::<f32>();
        assert!(rel < 1e-4, "∂β relative error {rel}");
    }
}
