//! Normalisation of the network's inputs: per-value mean and standard
//! deviation over training windows, saved beside the weights.

use serde::{Deserialize, Serialize};

use crate::error::{CompletionError, Result};

/// Smallest standard deviation used (0/1 mask values that never vary, constants).
pub const MIN_STD: f32 = 1e-2;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InputStats {
    pub mean: Vec<f32>,
    pub std: Vec<f32>,
}

impl InputStats {
    /// From rows of `width` values.
    pub fn from_rows<'a>(rows: impl Iterator<Item = &'a [f32]>, width: usize) -> InputStats {
        let mut sum = vec![0f64; width];
        let mut sq = vec![0f64; width];
        let mut n = 0f64;
        for r in rows {
            for (i, &x) in r.iter().enumerate() {
                sum[i] += x as f64;
                sq[i] += (x as f64) * (x as f64);
            }
            n += 1.0;
        }
        let n = n.max(1.0);
        let mean: Vec<f32> = sum.iter().map(|s| (s / n) as f32).collect();
        let std = sq
            .iter()
            .zip(&mean)
            .map(|(q, &m)| {
                (((q / n) - (m as f64) * (m as f64)).max(0.0).sqrt() as f32).max(MIN_STD)
            })
            .collect();
        InputStats { mean, std }
    }

    pub fn width(&self) -> usize {
        self.mean.len()
    }

    pub fn normalise(&self, row: &mut [f32]) {
        for ((x, m), s) in row.iter_mut().zip(&self.mean).zip(&self.std) {
            *x = (*x - m) / s;
        }
    }

    pub fn validate(&self, width: usize) -> Result<()> {
        if self.mean.len() != width || self.std.len() != width {
            return Err(CompletionError::ConfigMismatch(format!(
                "input statistics for {} values, the network reads {width}",
                self.mean.len()
            )));
        }
        if self.std.iter().chain(&self.mean).any(|v| !v.is_finite())
            || self.std.iter().any(|&s| s <= 0.0)
        {
            return Err(CompletionError::ConfigMismatch(
                "input statistics hold non-finite or non-positive values".into(),
            ));
        }
        Ok(())
    }
}
