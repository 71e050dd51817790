//! Configuration of the network ([`PriorConfig`]) and of training
//! ([`TrainingConfig`]).

use burn::config::Config;
use serde::{Deserialize, Serialize};

use crate::error::{PriorError, Result};
use crate::state::{CONTACTS, STATE_DIM};

/// Phase features per frame the prior reads with the default PAE (8 channels):
/// `(A·sin 2πs, A·cos 2πs)` per channel, then `f` per channel.
pub const PHASE_FEATURES: usize = 24;

/// The prior's shape. `PriorConfig::init(&device)` builds the module
/// ([`crate::model::Prior`]).
///
/// * prior `p(z_t | x_{t−1}, P_t)` and encoder `q(z_t | x_{t−1}, x_t, P_t)`:
///   `mlp_layers` linear layers, each but the last followed by GroupNorm
///   (`groups` groups) and ReLU, to the mean and log-variance of a
///   `latent`-dimensional Gaussian;
/// * decoder: `siren_layers` sine layers `sin(ω₀·(W·[h, P_t] + b))` (ω₀ =
///   `siren_omega`) and a linear output layer, with the phase concatenated to
///   every layer's input; it reads `[x_{t−1}, z_t]` and outputs the change of
///   the (normalised) state and `CONTACTS` contact logits.
///
/// `phase_features = 0` is the no-phase ablation: the same network without
/// the phase inputs.
#[derive(Config, Debug, PartialEq)]
pub struct PriorConfig {
    #[config(default = 257)]
    pub state_dim: usize,
    #[config(default = 24)]
    pub phase_features: usize,
    #[config(default = 48)]
    pub latent: usize,
    /// Width of every hidden layer (256 lets the test-time fit run at
    /// interactive speed on a CPU; the seed uses 1024 on a GPU).
    #[config(default = 256)]
    pub hidden: usize,
    /// Linear layers of the prior and of the encoder.
    #[config(default = 5)]
    pub mlp_layers: usize,
    /// GroupNorm groups in the prior and encoder.
    #[config(default = 16)]
    pub groups: usize,
    /// Sine layers of the decoder (a linear output layer follows).
    #[config(default = 4)]
    pub siren_layers: usize,
    /// SIREN frequency factor ω₀ (the seed: 60).
    #[config(default = 60.0)]
    pub siren_omega: f32,
    #[config(default = 2)]
    pub contacts: usize,
    /// Frame rate of the states.
    #[config(default = 30.0)]
    pub fps: f32,
    /// The encoder reads the change `Δ_t = (x_t − x_{t−1} − a) / b` (the
    /// decoder's target, unit variance) in place of `x_t` — the same
    /// information, but not buried under the state's own variance. `None`
    /// (what configs written before this option hold) reads `x_t`.
    pub encoder_reads_change: Option<bool>,
}

impl PriorConfig {
    /// The default config without phase inputs (the ablation).
    pub fn no_phase() -> PriorConfig {
        PriorConfig::new().with_phase_features(0)
    }

    pub fn uses_phase(&self) -> bool {
        self.phase_features > 0
    }

    /// [`PriorConfig::encoder_reads_change`], `None` as false.
    pub fn reads_change(&self) -> bool {
        self.encoder_reads_change == Some(true)
    }

    pub fn validate(&self) -> Result<()> {
        let bad = |m: String| Err(PriorError::Invalid(m));
        if self.state_dim != STATE_DIM {
            return bad(format!(
                "state_dim {} (this build's state layout has {STATE_DIM})",
                self.state_dim
            ));
        }
        if self.contacts != CONTACTS {
            return bad(format!(
                "contacts {} (this build predicts {CONTACTS})",
                self.contacts
            ));
        }
        if self.phase_features != 0 && self.phase_features != PHASE_FEATURES {
            return bad(format!(
                "phase_features {} (0 or {PHASE_FEATURES})",
                self.phase_features
            ));
        }
        if self.latent == 0 || self.hidden == 0 || self.mlp_layers < 2 || self.siren_layers < 1 {
            return bad("latent and hidden must be > 0, mlp_layers ≥ 2, siren_layers ≥ 1".into());
        }
        if self.groups == 0 || !self.hidden.is_multiple_of(self.groups) {
            return bad(format!(
                "hidden {} must be a multiple of groups {}",
                self.hidden, self.groups
            ));
        }
        if !(self.siren_omega.is_finite() && self.siren_omega > 0.0)
            || !(self.fps.is_finite() && self.fps > 0.0)
        {
            return bad("siren_omega and fps must be positive".into());
        }
        Ok(())
    }

    /// Numbers that identify the config, stored inside the weights: nine,
    /// and a tenth (1) when the encoder reads the change.
    pub fn signature(&self) -> Vec<f32> {
        let mut s = vec![
            self.state_dim as f32,
            self.phase_features as f32,
            self.latent as f32,
            self.hidden as f32,
            self.mlp_layers as f32,
            self.groups as f32,
            self.siren_layers as f32,
            self.siren_omega,
            self.fps,
        ];
        if self.reads_change() {
            s.push(1.0);
        }
        s
    }
}

/// How to train ([`crate::training::train`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainingConfig {
    pub model: PriorConfig,
    pub epochs: usize,
    /// 10-frame subsequences drawn per epoch.
    pub sequences_per_epoch: usize,
    /// Predicted frames per subsequence (the seed: 10).
    pub sequence_frames: usize,
    pub batch_size: usize,
    pub learning_rate: f64,
    pub warmup_steps: usize,
    /// The cosine schedule ends at `learning_rate · final_lr_fraction`.
    pub final_lr_fraction: f64,
    pub weight_decay: f32,
    /// Gradient-norm clipping.
    pub grad_clip: f32,
    /// Weight of the KL term once annealed.
    pub kl_weight: f64,
    /// Epochs over which the KL weight rises linearly from 0.
    pub kl_anneal_epochs: usize,
    /// Weight of the contact (binary cross-entropy) term.
    pub contact_weight: f64,
    /// Scheduled sampling: epochs fed the ground-truth previous state only…
    pub teacher_epochs: usize,
    /// …then epochs over which the chance of feeding the model's own
    /// prediction rises linearly from 0 to 1; the rest feed predictions only.
    pub mixed_epochs: usize,
    /// Every `val_stride`-th val subsequence start is validated.
    pub val_stride: usize,
    pub seed: u64,
    /// Standard deviation (normalised state units) of Gaussian noise added to
    /// every previous state the model reads in training, the target staying
    /// the data's next state: the model learns to pull a perturbed state back
    /// toward the data, which keeps long rollouts from drifting. 0 (the
    /// default, and what configs written before this option mean): none.
    #[serde(default)]
    pub input_noise: f32,
}

impl TrainingConfig {
    pub fn new(model: PriorConfig) -> TrainingConfig {
        TrainingConfig {
            model,
            epochs: 20,
            sequences_per_epoch: 16384,
            sequence_frames: 10,
            batch_size: 256,
            learning_rate: 5e-4,
            warmup_steps: 200,
            final_lr_fraction: 0.05,
            weight_decay: 1e-4,
            grad_clip: 1.0,
            kl_weight: 2e-4,
            kl_anneal_epochs: 4,
            contact_weight: 0.02,
            teacher_epochs: 5,
            mixed_epochs: 8,
            val_stride: 15,
            seed: 0,
            input_noise: 0.0,
        }
    }

    pub fn validate(&self) -> Result<()> {
        self.model.validate()?;
        let bad = |m: &str| Err(PriorError::Invalid(m.into()));
        if self.epochs == 0
            || self.sequences_per_epoch == 0
            || self.batch_size == 0
            || self.sequence_frames == 0
        {
            return bad("epochs, sequences_per_epoch, batch_size and sequence_frames must be > 0");
        }
        if !(self.learning_rate > 0.0) || !(0.0..=1.0).contains(&self.final_lr_fraction) {
            return bad("learning_rate must be > 0 and final_lr_fraction in [0, 1]");
        }
        if !(self.kl_weight >= 0.0) || !(self.contact_weight >= 0.0) || !(self.grad_clip > 0.0) {
            return bad("kl_weight and contact_weight must be ≥ 0, grad_clip > 0");
        }
        if self.val_stride == 0 {
            return bad("val_stride must be ≥ 1");
        }
        if !(self.input_noise.is_finite() && self.input_noise >= 0.0) {
            return bad("input_noise must be a finite value ≥ 0");
        }
        Ok(())
    }

    pub fn steps_per_epoch(&self) -> usize {
        self.sequences_per_epoch.div_ceil(self.batch_size)
    }

    /// KL weight during `epoch` (0-based).
    pub fn kl_weight_at(&self, epoch: usize) -> f64 {
        if self.kl_anneal_epochs == 0 {
            return self.kl_weight;
        }
        self.kl_weight * ((epoch + 1) as f64 / self.kl_anneal_epochs as f64).min(1.0)
    }

    /// Chance of feeding the model's own prediction as the previous state
    /// during `epoch` (scheduled sampling, three stages).
    pub fn sampling_probability(&self, epoch: usize) -> f64 {
        if epoch < self.teacher_epochs {
            0.0
        } else if epoch < self.teacher_epochs + self.mixed_epochs {
            (epoch - self.teacher_epochs + 1) as f64 / (self.mixed_epochs + 1) as f64
        } else {
            1.0
        }
    }

    /// Learning rate at optimiser step `step` of `total`: linear warm-up, then
    /// a cosine to `learning_rate · final_lr_fraction`.
    pub fn learning_rate_at(&self, step: usize, total: usize) -> f64 {
        let peak = self.learning_rate;
        let warm = self.warmup_steps.min(total / 2);
        if step < warm {
            return peak * (step + 1) as f64 / warm as f64;
        }
        let progress = ((step - warm) as f64 / (total - warm).max(1) as f64).min(1.0);
        let floor = peak * self.final_lr_fraction;
        floor + (peak - floor) * 0.5 * (1.0 + (std::f64::consts::PI * progress).cos())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_the_ablation_differs_only_in_phase() {
        PriorConfig::new().validate().unwrap();
        let a = PriorConfig::no_phase();
        a.validate().unwrap();
        assert_eq!(
            a.clone().with_phase_features(PHASE_FEATURES),
            PriorConfig::new()
        );
        assert!(PriorConfig::new().with_hidden(250).validate().is_err());
        assert!(PriorConfig::new()
            .with_phase_features(7)
            .validate()
            .is_err());
        TrainingConfig::new(PriorConfig::new()).validate().unwrap();
    }

    #[test]
    fn scheduled_sampling_has_three_stages() {
        let c = TrainingConfig::new(PriorConfig::new());
        assert_eq!(c.sampling_probability(0), 0.0);
        assert_eq!(c.sampling_probability(c.teacher_epochs - 1), 0.0);
        let p1 = c.sampling_probability(c.teacher_epochs);
        let p2 = c.sampling_probability(c.teacher_epochs + c.mixed_epochs - 1);
        assert!(0.0 < p1 && p1 < p2 && p2 < 1.0);
        assert_eq!(
            c.sampling_probability(c.teacher_epochs + c.mixed_epochs),
            1.0
        );
        assert!(c.kl_weight_at(0) < c.kl_weight_at(c.kl_anneal_epochs - 1));
        assert_eq!(c.kl_weight_at(100), c.kl_weight);
    }
}
