//! A frozen linear layer `y = W·u + b` on plain `f32` slices, with the
//! backward pass to its input only (the weights never change at test time):
//! one input at a time (dot products and `axpy`s), or many at once as one
//! matrix product (`gemm`, the crate burn's CPU backend uses).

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

impl Dense {
    /// `Y = U·Wᵀ + b` for `rows` inputs at once, as one matrix product (the
    /// weights are read once, not once per row).
    /// # Shapes: `u` `[rows][inputs]`, `y` `[rows][outputs]`, row-major; only
    /// the first `rows` rows of each are used.
    pub fn forward_rows(&self, rows: usize, u: &[f32], y: &mut [f32]) {
        let (i, o) = (self.inputs, self.outputs);
        let y = &mut y[..rows * o];
        for row in y.chunks_exact_mut(o) {
            row.copy_from_slice(&self.bias);
        }
        // Wᵀ[i][o] = W[o·I + i]: row stride 1, column stride I.
        multiply_add(rows, i, o, &u[..rows * i], i, &self.weight, (1, i), y, o);
    }

    /// `dU += dY·W` for `rows` rows at once (accumulates).
    /// # Shapes: `dy` `[rows][outputs]`, `du` `[rows][inputs]`, row-major.
    pub fn backward_rows(&self, rows: usize, dy: &[f32], du: &mut [f32]) {
        self.backward_rows_from(rows, 0, dy, du);
    }

    /// The same for the input columns `from..inputs` only (the others are
    /// left alone): `dU[:, from..] += dY·W[:, from..]`.
    pub fn backward_rows_from(&self, rows: usize, from: usize, dy: &[f32], du: &mut [f32]) {
        let (i, o) = (self.inputs, self.outputs);
        assert!(from <= i, "column {from} of {i}");
        if rows == 0 {
            // A half of a one-step batch: nothing to add (and `du` may be empty).
            return;
        }
        multiply_add(
            rows,
            o,
            i - from,
            &dy[..rows * o],
            o,
            &self.weight[from..],
            (i, 1),
            &mut du[from..rows * i],
            i,
        );
    }
}

/// `C += A·B` with `A` `[m][k]` row-major (row stride `a_rows`), `B` a
/// `k × n` view of `b` with strides `(row, column)`, `C` `m × n` row-major
/// (row stride `c_rows`). Every index the product reads or writes lies
/// inside the slices (checked).
#[allow(clippy::too_many_arguments)]
fn multiply_add(
    m: usize,
    k: usize,
    n: usize,
    a: &[f32],
    a_rows: usize,
    b: &[f32],
    (b_row, b_col): (usize, usize),
    c: &mut [f32],
    c_rows: usize,
) {
    if m == 0 || n == 0 {
        return;
    }
    assert!(
        a.len() >= (m - 1) * a_rows + k && a_rows >= k,
        "A is [m][k]"
    );
    assert!(
        k == 0 || b.len() > (k - 1) * b_row + (n - 1) * b_col,
        "B is k × n"
    );
    assert!(c.len() >= (m - 1) * c_rows + n && c_rows >= n, "C is m × n");
    // SAFETY: the asserts above keep every element gemm touches inside `a`,
    // `b` and `c`; `c` is borrowed mutably, so it aliases neither input.
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            c.as_mut_ptr(),
            1,
            c_rows as isize,
            true,
            a.as_ptr(),
            1,
            a_rows as isize,
            b.as_ptr(),
            b_col as isize,
            b_row as isize,
            1.0,
            1.0,
            false,
            false,
            false,
            gemm::Parallelism::None,
        );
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

    #[test]
    fn rows_at_once_match_one_row_at_a_time() {
        let device = phasemp_pae::default_device();
        let dense = Dense::from_linear(&LinearConfig::new(13, 7).init(&device));
        let rows = 5;
        let u: Vec<f32> = (0..rows * 13).map(|i| (i as f32 * 0.37).sin()).collect();
        let dy: Vec<f32> = (0..rows * 7).map(|i| (i as f32 * 0.11).cos()).collect();
        // One spare row each, which the batch must leave alone.
        let mut y = vec![9.0; (rows + 1) * 7];
        dense.forward_rows(rows, &u, &mut y);
        let mut du = vec![0.5; (rows + 1) * 13];
        dense.backward_rows(rows, &dy, &mut du);
        for r in 0..rows {
            let mut y1 = vec![0.0; 7];
            dense.forward(&u[r * 13..(r + 1) * 13], &mut y1);
            let mut du1 = vec![0.5; 13];
            dense.backward(&dy[r * 7..(r + 1) * 7], &mut du1);
            for (a, b) in y[r * 7..(r + 1) * 7].iter().zip(&y1) {
                assert!((a - b).abs() < 1e-5, "row {r}: {a} vs {b}");
            }
            for (a, b) in du[r * 13..(r + 1) * 13].iter().zip(&du1) {
                assert!((a - b).abs() < 1e-5, "row {r}: {a} vs {b}");
            }
        }
        assert!(y[rows * 7..].iter().all(|v| *v == 9.0));
        assert!(du[rows * 13..].iter().all(|v| *v == 0.5));
        // Columns 4.. only: the same values there, the first four untouched.
        let mut part = vec![0.5; rows * 13];
        dense.backward_rows_from(rows, 4, &dy, &mut part);
        for r in 0..rows {
            for i in 0..13 {
                let want = if i < 4 { 0.5 } else { du[r * 13 + i] };
                assert!((part[r * 13 + i] - want).abs() < 1e-6, "row {r} column {i}");
            }
        }
    }
}
