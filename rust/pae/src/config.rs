//! Configuration of the network ([`PaeConfig`]), of training ([`TrainingConfig`]),
//! and the normalisation statistics saved beside the weights ([`NormStats`]).
//!
//! # Window and context
//! The FFT layer analyses `window` latent frames centred on a frame (default
//! 61 frames = 2.03 s at 30 fps: a slow walk's stride, heel strike to heel
//! strike of the same foot, takes 1.2–1.5 s, so at least one full cycle fits,
//! and the frequency resolution is fps / window ≈ 0.49 Hz).
//!
//! **Deviation from the seed (documented):** the seed's encoder convolutions pad
//! by 15 ("same"), so the latent at a window's edges sees zeros and the phase of
//! every frame needs its own network pass. Here the two encoder convolutions are
//! *valid* (unpadded) over a longer input of `window + 2·(kernel − 1)` frames
//! (121 by default: the window plus 30 frames of context on each side). The
//! encoder is then translation-equivariant, and the phase of a whole motion is
//! one encoder pass over the sequence plus, per frame, a DFT and a linear layer
//! over a slice of the latent — exactly what evaluating every window on its own
//! would give. The decoder (used only for the training loss) keeps the seed's
//! "same" padding and rebuilds the `window` centre frames of the input.

use burn::config::Config;
use serde::{Deserialize, Serialize};

use crate::error::{PaeError, Result};

/// The periodic autoencoder's shape. `PaeConfig::init(&device)` builds the
/// module ([`crate::model::Pae`]).
#[derive(Config, Debug, PartialEq)]
pub struct PaeConfig {
    /// Input features per frame: 3 velocity components of each input joint.
    #[config(default = 63)]
    pub input_channels: usize,
    /// Channels between the two convolutions of the encoder and of the decoder
    /// (DeepPhase: a third of the input channels).
    #[config(default = 21)]
    pub hidden_channels: usize,
    /// Latent (phase) channels.
    #[config(default = 8)]
    pub latent_channels: usize,
    /// Kernel of every convolution (odd).
    #[config(default = 31)]
    pub kernel_size: usize,
    /// Frames the FFT layer analyses, centred on the frame whose phase it gives (odd).
    #[config(default = 61)]
    pub window: usize,
    /// Frame rate the network works at.
    #[config(default = 30.0)]
    pub fps: f32,
    /// Batch-norm running-statistics momentum.
    #[config(default = 0.1)]
    pub batch_norm_momentum: f64,
}

impl PaeConfig {
    /// Frames of input the network reads for one window: `window + 2·(kernel − 1)`.
    pub fn input_frames(&self) -> usize {
        self.window + 2 * (self.kernel_size - 1)
    }

    /// Frames of input needed on each side of a frame to give its phase:
    /// `(window − 1) / 2 + kernel − 1` (60 by default).
    pub fn context(&self) -> usize {
        (self.window - 1) / 2 + self.kernel_size - 1
    }

    /// Shortest motion (in frames at `fps`) that phase extraction accepts: one
    /// window. Shorter motions cannot be reflected at their ends far enough to
    /// give every frame its context.
    pub fn min_frames(&self) -> usize {
        self.window.max(self.context() + 1)
    }

    /// Positive frequency bins of the DFT (`window / 2`).
    pub fn bins(&self) -> usize {
        self.window / 2
    }

    /// Checks the values that the network's construction relies on.
    pub fn validate(&self) -> Result<()> {
        let bad = |m: String| Err(PaeError::Invalid(m));
        if self.input_channels == 0 || self.hidden_channels == 0 || self.latent_channels == 0 {
            return bad("channel counts must be positive".into());
        }
        if self.kernel_size == 0 || self.kernel_size.is_multiple_of(2) {
            return bad(format!("kernel_size must be odd, got {}", self.kernel_size));
        }
        if self.window < 3 || self.window.is_multiple_of(2) {
            return bad(format!(
                "window must be odd and at least 3, got {}",
                self.window
            ));
        }
        if !(self.fps.is_finite() && self.fps > 0.0) {
            return bad(format!("fps must be positive, got {}", self.fps));
        }
        if !(self.batch_norm_momentum.is_finite()
            && (0.0..=1.0).contains(&self.batch_norm_momentum))
        {
            return bad(format!(
                "batch_norm_momentum must lie in [0, 1], got {}",
                self.batch_norm_momentum
            ));
        }
        Ok(())
    }

    /// The values the weights' shapes and meaning depend on, as stored inside
    /// the weights file (see [`crate::model::Pae`]): a weights file checks
    /// itself against the config it is loaded with.
    pub fn signature(&self) -> [f32; 6] {
        [
            self.input_channels as f32,
            self.hidden_channels as f32,
            self.latent_channels as f32,
            self.kernel_size as f32,
            self.window as f32,
            self.fps,
        ]
    }
}

/// How to train (see [`crate::training::train`]).
#[derive(Config, Debug, PartialEq)]
pub struct TrainingConfig {
    pub model: PaeConfig,
    /// Passes over `windows_per_epoch` randomly drawn training windows.
    #[config(default = 40)]
    pub epochs: usize,
    /// Windows drawn per epoch (uniformly over every frame of every training
    /// clip, with replacement): the epoch is a sample, not a full pass, so that
    /// training fits the CPU budget.
    #[config(default = 12288)]
    pub windows_per_epoch: usize,
    #[config(default = 64)]
    pub batch_size: usize,
    /// Peak learning rate of AdamW.
    #[config(default = 2e-3)]
    pub learning_rate: f64,
    /// The learning rate decays by a cosine to `learning_rate · final_lr_fraction`.
    #[config(default = 0.05)]
    pub final_lr_fraction: f64,
    /// Linear warm-up, optimiser steps.
    #[config(default = 100)]
    pub warmup_steps: usize,
    #[config(default = 1e-4)]
    pub weight_decay: f32,
    /// Seeds the weights and the order of windows.
    #[config(default = 0)]
    pub seed: u64,
    /// Validation windows are centred on every `val_stride`-th frame of each
    /// validation clip.
    #[config(default = 10)]
    pub val_stride: usize,
    /// Standard deviations below this (m/s) are raised to it when normalising.
    #[config(default = 1e-2)]
    pub min_std: f64,
}

impl TrainingConfig {
    pub fn validate(&self) -> Result<()> {
        self.model.validate()?;
        if self.epochs == 0
            || self.windows_per_epoch == 0
            || self.batch_size == 0
            || self.val_stride == 0
        {
            return Err(PaeError::Invalid(
                "epochs, windows_per_epoch, batch_size and val_stride must be positive".into(),
            ));
        }
        if !(self.learning_rate.is_finite() && self.learning_rate > 0.0) {
            return Err(PaeError::Invalid(format!(
                "learning_rate must be positive, got {}",
                self.learning_rate
            )));
        }
        Ok(())
    }

    /// Optimiser steps per epoch.
    pub fn steps_per_epoch(&self) -> usize {
        self.windows_per_epoch.div_ceil(self.batch_size)
    }
}

/// Per-feature mean and standard deviation of the training split's inputs
/// (joint velocities, m/s). The network sees `(x − mean) / std`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NormStats {
    pub mean: Vec<f32>,
    pub std: Vec<f32>,
}

impl NormStats {
    /// Mean 0 and standard deviation 1 for `features` features.
    pub fn identity(features: usize) -> NormStats {
        NormStats {
            mean: vec![0.0; features],
            std: vec![1.0; features],
        }
    }

    pub fn features(&self) -> usize {
        self.mean.len()
    }

    /// Checks the lengths against the config and that every std is positive.
    pub fn validate(&self, config: &PaeConfig) -> Result<()> {
        if self.mean.len() != config.input_channels || self.std.len() != config.input_channels {
            return Err(PaeError::ConfigMismatch(format!(
                "normalisation statistics have {} means and {} stds for {} input channels",
                self.mean.len(),
                self.std.len(),
                config.input_channels
            )));
        }
        if let Some(i) = self.std.iter().position(|s| !(s.is_finite() && *s > 0.0)) {
            return Err(PaeError::Invalid(format!(
                "normalisation std {i} is {}",
                self.std[i]
            )));
        }
        if let Some(i) = self.mean.iter().position(|m| !m.is_finite()) {
            return Err(PaeError::Invalid(format!(
                "normalisation mean {i} is {}",
                self.mean[i]
            )));
        }
        Ok(())
    }

    /// Normalises `[frames * features]` in place.
    pub fn normalise(&self, x: &mut [f32]) {
        let n = self.features();
        for row in x.chunks_exact_mut(n) {
            for ((v, m), s) in row.iter_mut().zip(&self.mean).zip(&self.std) {
                *v = (*v - m) / s;
            }
        }
    }
}
