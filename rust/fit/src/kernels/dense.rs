//! A frozen linear layer `y = W·u + b` on plain `f32` slices, with the
//! backward pass to its input only (the weights never change at test time).

use burn::nn::Linear;

/// Weights stored one row per output (`[outputs][inputs]`, row-major), so
/// that the forward pass is a dot product per output and the backward pass
/// an `axpy` per output, both over contiguous memory.
#[derive(Clone, Debug)]
pub struct Dense {
    pub inputs: usize,
    pub outputs: usize,
    weight: Vec<f32>,
    bias: Vec<f32>,
}

impl Dense {
    /// Copies a burn layer (`O = I·W + b`, `W` `[d_input, d_output]`).
    pub fn from_linear(layer: &Linear) -> Dense {
        let w = layer.weight.val();
        let [inputs, outputs] = w.dims();
        let data: Vec<f32> = w
            .into_data()
            .convert::<f32>()
            .try_into_vec::<f32>()
            .expect("f32 weights");
        let mut weight = vec![0.0; inputs * outputs];
        for i in 0..inputs {
            for o in 0..outputs {
                weight[o * inputs + i] = data[i * outputs + o];
            }
        }
        let bias = match &layer.bias {
            Some(b) => b
                .val()
                .into_data()
                .convert::<f32>()
                .try_into_vec::<f32>()
                .expect("f32 bias"),
            None => vec![0.0; outputs],
        };
        Dense {
            inputs,
            outputs,
            weight,
            bias,
        }
    }

    /// `y = W·u + b`. # Shapes: `u` `[inputs]`, `y` `[outputs]`.
    #[inline]
    pub fn forward(&self, u: &[f32], y: &mut [f32]) {
        debug_assert_eq!(u.len(), self.inputs);
        debug_assert_eq!(y.len(), self.outputs);
        for (o, out) in y.iter_mut().enumerate() {
            *out = dot(&self.weight[o * self.inputs..(o + 1) * self.inputs], u) + self.bias[o];
        }
    }

    /// `du += Wᵀ·dy` (accumulates). # Shapes: `dy` `[outputs]`, `du` `[inputs]`.
    #[inline]
    pub fn backward(&self, dy: &[f32], du: &mut [f32]) {
        debug_assert_eq!(dy.len(), self.outputs);
        debug_assert_eq!(du.len(), self.inputs);
        for (o, &g) in dy.iter().enumerate() {
            if g != 0.0 {
                axpy(g, &self.weight[o * self.inputs..(o + 1) * self.inputs], du);
            }
        }
    }
}

/// Dot product with eight independent accumulators (vectorises).
#[inline]
pub fn dot(a: &[f32], b: &[f32]) -> f32 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f32; 8];
    let chunks = n / 8;
    for c in 0..chunks {
        let (x, y) = (&a[c * 8..c * 8 + 8], &b[c * 8..c * 8 + 8]);
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut s = acc.iter().sum::<f32>();
    for k in chunks * 8..n {
        s += a[k] * b[k];
    }
    s
}

/// `y += g·x`.
#[inline]
pub fn axpy(g: f32, x: &[f32], y: &mut [f32]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += g * xi;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::nn::LinearConfig;
    use burn::prelude::*;

    #[test]
    fn forward_and_backward_match_the_burn_layer() {
        let device = phasemp_pae::default_device();
        let layer = LinearConfig::new(13, 7).init(&device);
        let dense = Dense::from_linear(&layer);
        let u: Vec<f32> = (0..13).map(|i| (i as f32 * 0.37).sin()).collect();
        let reference: Vec<f32> = layer
            .forward(Tensor::<2>::from_data(
                TensorData::new(u.clone(), [1, 13]),
                &device,
            ))
            .into_data()
            .try_into_vec::<f32>()
            .unwrap();
        let mut y = vec![0.0; 7];
        dense.forward(&u, &mut y);
        for (a, b) in y.iter().zip(&reference) {
            assert!((a - b).abs() < 1e-5, "{a} vs {b}");
        }
        // Backward: du = Wᵀ·dy; check one input against the forward's finite difference.
        let dy: Vec<f32> = (0..7).map(|o| 1.0 + o as f32).collect();
        let mut du = vec![0.0; 13];
        dense.backward(&dy, &mut du);
        for i in [0, 6, 12] {
            let mut up = u.clone();
            up[i] += 1e-2;
            let mut y2 = vec![0.0; 7];
            dense.forward(&up, &mut y2);
            let fd: f32 = y2
                .iter()
                .zip(&y)
                .zip(&dy)
                .map(|((a, b), g)| (a - b) * g)
                .sum::<f32>()
                / 1e-2;
            assert!(
                (fd - du[i]).abs() < 1e-3 * (1.0 + fd.abs()),
                "input {i}: {fd} vs {}",
                du[i]
            );
        }
    }
}
