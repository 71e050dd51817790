//! Normalisation statistics, saved beside the weights: per value of the
//! state, of the frame-to-frame change of the state, and of the phase features.

use burn::prelude::*;
use phasemp_motion::dataset::FeatureStats;
use serde::{Deserialize, Serialize};

use crate::config::PriorConfig;
use crate::error::{PriorError, Result};

/// Smallest standard deviation of a state value (6D components that barely
/// move, the Hips' own position in its heading frame, which is always 0).
pub const MIN_STATE_STD: f32 = 1e-2;
/// Smallest standard deviation of a state change.
pub const MIN_DELTA_STD: f32 = 1e-3;
/// Smallest standard deviation of a phase feature.
pub const MIN_PHASE_STD: f32 = 1e-3;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NormStats {
    pub state_mean: Vec<f32>,
    pub state_std: Vec<f32>,
    pub delta_mean: Vec<f32>,
    pub delta_std: Vec<f32>,
    /// Empty for the no-phase ablation.
    pub phase_mean: Vec<f32>,
    pub phase_std: Vec<f32>,
}

/// (mean, standard deviation floored at `min_std`) of accumulated statistics.
pub fn mean_std(stats: &FeatureStats, min_std: f32) -> (Vec<f32>, Vec<f32>) {
    let mean = stats.mean.iter().map(|m| *m as f32).collect();
    let std = stats
        .std(min_std as f64)
        .into_iter()
        .map(|s| s as f32)
        .collect();
    (mean, std)
}

impl NormStats {
    /// Statistics that change nothing (tests).
    pub fn identity(config: &PriorConfig) -> NormStats {
        let d = config.state_dim;
        let p = config.phase_features;
        NormStats {
            state_mean: vec![0.0; d],
            state_std: vec![1.0; d],
            delta_mean: vec![0.0; d],
            delta_std: vec![1.0; d],
            phase_mean: vec![0.0; p],
            phase_std: vec![1.0; p],
        }
    }

    pub fn validate(&self, config: &PriorConfig) -> Result<()> {
        let d = config.state_dim;
        let p = config.phase_features;
        let sizes = [
            (self.state_mean.len(), d, "state_mean"),
            (self.state_std.len(), d, "state_std"),
            (self.delta_mean.len(), d, "delta_mean"),
            (self.delta_std.len(), d, "delta_std"),
            (self.phase_mean.len(), p, "phase_mean"),
            (self.phase_std.len(), p, "phase_std"),
        ];
        for (got, want, name) in sizes {
            if got != want {
                return Err(PriorError::ConfigMismatch(format!(
                    "{name} has {got} values, the config needs {want}"
                )));
            }
        }
        let all = self
            .state_std
            .iter()
            .chain(&self.delta_std)
            .chain(&self.phase_std);
        if !all.clone().all(|s| s.is_finite() && *s > 0.0) {
            return Err(PriorError::ConfigMismatch(
                "a standard deviation is not positive and finite".into(),
            ));
        }
        Ok(())
    }

    /// Normalises a state in place.
    pub fn normalise_state(&self, x: &mut [f32]) {
        for (i, v) in x.iter_mut().enumerate() {
            *v = (*v - self.state_mean[i]) / self.state_std[i];
        }
    }

    /// Undoes [`NormStats::normalise_state`] in place.
    pub fn denormalise_state(&self, x: &mut [f32]) {
        for (i, v) in x.iter_mut().enumerate() {
            *v = *v * self.state_std[i] + self.state_mean[i];
        }
    }

    /// Normalises phase features in place.
    pub fn normalise_phase(&self, p: &mut [f32]) {
        for (i, v) in p.iter_mut().enumerate() {
            *v = (*v - self.phase_mean[i]) / self.phase_std[i];
        }
    }

    /// `(a, b)`, each `[state_dim]`: in normalised units the decoder's output
    /// `Δ̂` (normalised by the change statistics) moves the state by
    /// `a + b ⊙ Δ̂`, with `a = μ_Δ / σ_x` and `b = σ_Δ / σ_x`.
    pub fn delta_affine(&self) -> (Vec<f32>, Vec<f32>) {
        let a = self
            .delta_mean
            .iter()
            .zip(&self.state_std)
            .map(|(m, s)| m / s)
            .collect();
        let b = self
            .delta_std
            .iter()
            .zip(&self.state_std)
            .map(|(d, s)| d / s)
            .collect();
        (a, b)
    }

    /// [`NormStats::delta_affine`] as `[1, state_dim]` tensors.
    pub fn delta_affine_tensors(&self, device: &Device) -> (Tensor<2>, Tensor<2>) {
        let (a, b) = self.delta_affine();
        let d = a.len();
        (
            Tensor::from_data(TensorData::new(a, [1, d]), device),
            Tensor::from_data(TensorData::new(b, [1, d]), device),
        )
    }
}
