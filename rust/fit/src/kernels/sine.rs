//! The SIREN activation `sin(ω₀·a)` with its slope `ω₀·cos(ω₀·a)`, eight
//! values at a time (`wide`'s vector `sin_cos`): the decoder takes four of
//! these per step on 256 channels, which scalar `libm` calls made a tenth
//! of stage 3's time.

use wide::f32x8;

/// `out[i] = sin(ω₀·pre[i])`, `slope[i] = ω₀·cos(ω₀·pre[i])`.
/// # Shapes: `pre`, `out`, `slope` of one length.
#[inline]
pub fn sine_activation(omega: f32, pre: &[f32], out: &mut [f32], slope: &mut [f32]) {
    debug_assert!(pre.len() == out.len() && pre.len() == slope.len());
    let n = pre.len();
    let lanes = n / 8 * 8;
    let w = f32x8::splat(omega);
    for ((p, o), s) in pre[..lanes]
        .chunks_exact(8)
        .zip(out[..lanes].chunks_exact_mut(8))
        .zip(slope[..lanes].chunks_exact_mut(8))
    {
        let a = f32x8::from(<[f32; 8]>::try_from(p).expect("8 lanes")) * w;
        let (sn, co) = a.sin_cos();
        o.copy_from_slice(&sn.to_array());
        s.copy_from_slice(&(co * w).to_array());
    }
    for i in lanes..n {
        let (sn, co) = (omega * pre[i]).sin_cos();
        out[i] = sn;
        slope[i] = omega * co;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_scalar_sine_and_cosine() {
        // 8 lanes twice and a tail of 3, over several periods of ω₀·a.
        let pre: Vec<f32> = (0..19).map(|i| -3.0 + 0.37 * i as f32).collect();
        let (mut out, mut slope) = (vec![0.0; 19], vec![0.0; 19]);
        sine_activation(5.0, &pre, &mut out, &mut slope);
        for i in 0..19 {
            let (sn, co) = (5.0 * pre[i]).sin_cos();
            assert!((out[i] - sn).abs() < 1e-6, "sin at {i}: {} vs {sn}", out[i]);
            assert!(
                (slope[i] - 5.0 * co).abs() < 5e-6,
                "cos at {i}: {} vs {}",
                slope[i],
                5.0 * co
            );
        }
    }
}
