//! The network's shape ([`CompletionConfig`]) and training settings ([`TrainingConfig`]).

use burn::config::Config;
use serde::{Deserialize, Serialize};

use crate::augment::Augmentation;
use crate::error::{CompletionError, Result};
use crate::features::{INPUT, OUTPUT, POSITION_INPUT};

/// Phase features per frame with the default PAE (8 channels).
pub const PHASE_FEATURES: usize = 24;

/// The completion network: a per-frame embedding, `dilations.len()` residual
/// temporal blocks (each a kernel-3 convolution over frames at its dilation,
/// written as a shift-and-concatenate and a two-layer MLP, pre-LayerNorm), a
/// LayerNorm and a linear output layer (zero at initialisation, so an
/// untrained network returns the classical fill).
///
/// With dilations 1, 2, 4, 8, 16, 32 a frame sees ±63 frames (about 2 s at
/// 30 fps). `phase_features = 0` is the no-phase ablation.
#[derive(Config, Debug, PartialEq)]
pub struct CompletionConfig {
    #[config(default = 24)]
    pub phase_features: usize,
    /// Width of the per-frame features between blocks.
    #[config(default = 128)]
    pub width: usize,
    /// Hidden width of each block's MLP.
    #[config(default = 256)]
    pub hidden: usize,
    /// Dilation of each block's temporal convolution, frames.
    #[config(default = "vec![1, 2, 4, 8, 16, 32, 1, 4]")]
    pub dilations: Vec<usize>,
    /// Frame rate the network works at.
    #[config(default = 30.0)]
    pub fps: f32,
    /// Longest window completed in one pass, frames.
    #[config(default = 121)]
    pub max_frames: usize,
    /// The network also reads observed joint positions ([`POSITION_INPUT`]
    /// values per frame after the phase features): markers, trackers, a lifted
    /// video. Off in networks made before it existed.
    #[config(default = false)]
    pub observed_positions: bool,
    /// Spans of a window-wide block in the middle of the network (0: none):
    /// the window's features averaged over this many equal spans of frames,
    /// mixed by one MLP across all spans, and added back to every frame
    /// ([`crate::model::WindowBlock`]). The temporal blocks see ±63 frames
    /// through a narrow per-frame stream; this block sees the whole window
    /// at once, as a flat MLP over the window does. Missing from the JSON of
    /// networks made before it (read as 0, [`with_added_fields`]).
    #[config(default = 0)]
    pub window_spans: usize,
    /// Per-span width of the window-wide block's input.
    #[config(default = 32)]
    pub window_span_width: usize,
    /// Hidden width of the window-wide block's MLP.
    #[config(default = 512)]
    pub window_hidden: usize,
}

/// `model`, a [`CompletionConfig`] as JSON, with the fields added since
/// networks were first saved filled in with their defaults where missing.
pub fn with_added_fields(model: &mut serde_json::Value) {
    let defaults = CompletionConfig::new();
    if let Some(fields) = model.as_object_mut() {
        for (name, value) in [
            ("window_spans", defaults.window_spans),
            ("window_span_width", defaults.window_span_width),
            ("window_hidden", defaults.window_hidden),
        ] {
            fields.entry(name).or_insert(value.into());
        }
    }
}

impl CompletionConfig {
    pub fn no_phase() -> CompletionConfig {
        CompletionConfig::new().with_phase_features(0)
    }

    pub fn uses_phase(&self) -> bool {
        self.phase_features > 0
    }

    /// Input values per frame.
    pub fn input(&self) -> usize {
        INPUT
            + self.phase_features
            + if self.observed_positions {
                POSITION_INPUT
            } else {
                0
            }
    }

    pub fn output(&self) -> usize {
        OUTPUT
    }

    pub fn validate(&self) -> Result<()> {
        let bad = |m: String| Err(CompletionError::Invalid(m));
        if self.width == 0 || self.hidden == 0 {
            return bad("width and hidden must be positive".into());
        }
        if self.dilations.is_empty() || self.dilations.contains(&0) {
            return bad("dilations must be a non-empty list of positive frame counts".into());
        }
        if self.window_spans > 0 && (self.window_span_width == 0 || self.window_hidden == 0) {
            return bad(
                "the window-wide block's span width and hidden width must be positive".into(),
            );
        }
        if !(self.fps > 0.0) {
            return bad(format!("fps {} must be positive", self.fps));
        }
        if self.max_frames < 64 {
            return bad(format!(
                "max_frames {} is below the PAE's 61-frame minimum margin (64)",
                self.max_frames
            ));
        }
        Ok(())
    }

    /// A fingerprint of the shape, stored with the weights.
    pub fn signature(&self) -> Vec<f32> {
        let mut v = vec![
            self.phase_features as f32,
            self.width as f32,
            self.hidden as f32,
            self.dilations.len() as f32,
        ];
        v.extend(self.dilations.iter().map(|&d| d as f32));
        if self.observed_positions {
            // Appended only when set, so that older networks keep their signature.
            v.push(POSITION_INPUT as f32);
        }
        if self.window_spans > 0 {
            // Likewise appended only when there is a window-wide block.
            v.extend([
                -1.0,
                self.window_spans as f32,
                self.window_span_width as f32,
                self.window_hidden as f32,
            ]);
        }
        v
    }
}

/// How to train ([`crate::training::train`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainingConfig {
    pub model: CompletionConfig,
    /// Windows per optimiser step.
    pub batch_size: usize,
    /// Optimiser steps per epoch (validation and a checkpoint after each).
    pub steps_per_epoch: usize,
    pub epochs: usize,
    pub learning_rate: f64,
    /// Linear warm-up steps before the cosine decay.
    pub warmup_steps: usize,
    pub weight_decay: f32,
    pub grad_clip: f32,
    /// Window lengths a batch is drawn at (one per batch, in turn).
    pub window_frames: Vec<usize>,
    /// Time-warp augmentation: a window plays at a speed drawn from `[1/s, s]`.
    pub max_speed_factor: f32,
    /// Left–right mirrored clips join the training set.
    pub mirror: bool,
    /// Loss weights: joint positions (per cm), velocities (per cm/frame), rotations (matrix entries).
    pub position_weight: f32,
    pub velocity_weight: f32,
    pub rotation_weight: f32,
    /// Loss weight of the feet's velocity error (cm/frame) at the frames
    /// where the capture's foot is planted (moves under
    /// [`crate::training::CONTACT_SPEED`]): in-betweens that step, not glide.
    #[serde(default)]
    pub contact_weight: f32,
    /// Posture augmentation: half the windows get, per joint of the spine,
    /// neck, head and arms, one turn of N(0, σ) radians held over the whole
    /// window (a new way of carrying the body: styles the data lacks). 0: none.
    #[serde(default)]
    pub posture_sigma: f32,
    /// Swing augmentation: half the windows get, per joint of the spine, neck,
    /// head and arms, its motion about its mean over the window scaled by a
    /// factor in `[1/a, a]` (a stiffer or looser carriage). 1: none.
    #[serde(default = "no_swing")]
    pub swing_factor: f32,
    /// Share of each temporal block's hidden units dropped at every training
    /// step (0: none). Not stored with the weights: inference never drops.
    #[serde(default)]
    pub dropout: f32,
    /// Share of each batch's windows drawn from the replay data
    /// ([`crate::driver::TrainRequest::replay_data`]; 0: none).
    #[serde(default)]
    pub replay_share: f32,
    /// Val windows per part (dataset-1, dataset-2) and task family.
    pub val_windows: usize,
    pub seed: u64,
}

/// Serde's default of [`TrainingConfig::swing_factor`] (configs saved before it).
fn no_swing() -> f32 {
    1.0
}

impl TrainingConfig {
    pub fn new(model: CompletionConfig) -> TrainingConfig {
        TrainingConfig {
            model,
            batch_size: 32,
            steps_per_epoch: 250,
            epochs: 40,
            learning_rate: 1e-3,
            warmup_steps: 200,
            weight_decay: 1e-4,
            grad_clip: 1.0,
            window_frames: vec![121, 91, 65],
            max_speed_factor: 1.25,
            mirror: true,
            position_weight: 1.0,
            velocity_weight: 1.0,
            rotation_weight: 10.0,
            contact_weight: 0.0,
            posture_sigma: 0.0,
            swing_factor: 1.0,
            dropout: 0.0,
            replay_share: 0.0,
            val_windows: 24,
            seed: 0,
        }
    }

    pub fn validate(&self) -> Result<()> {
        self.model.validate()?;
        let bad = |m: String| Err(CompletionError::Invalid(m));
        if self.batch_size == 0 || self.steps_per_epoch == 0 || self.epochs == 0 {
            return bad("batch size, steps per epoch and epochs must be positive".into());
        }
        if self.window_frames.is_empty()
            || self
                .window_frames
                .iter()
                .any(|&f| f < 64 || f > self.model.max_frames)
        {
            return bad(format!(
                "window lengths {:?} must lie in 64..={}",
                self.window_frames, self.model.max_frames
            ));
        }
        if !(self.posture_sigma >= 0.0 && self.posture_sigma < 1.0) {
            return bad("the posture augmentation's σ must lie in [0, 1) radians".into());
        }
        if !(self.swing_factor >= 1.0 && self.swing_factor <= 3.0) {
            return bad("the swing augmentation's factor must lie in [1, 3]".into());
        }
        if !(0.0..0.5).contains(&self.dropout) {
            return bad("the dropout rate must lie in [0, 0.5)".into());
        }
        if !(0.0..1.0).contains(&self.replay_share) {
            return bad("the replay share must lie in [0, 1)".into());
        }
        if !(self.max_speed_factor >= 1.0) {
            return bad("the speed factor must be at least 1".into());
        }
        Ok(())
    }

    /// What is done to every clean training window.
    pub fn augmentation(&self) -> Augmentation {
        Augmentation {
            posture_sigma: self.posture_sigma,
            swing_factor: self.swing_factor,
        }
    }

    /// Warm-up then cosine decay to 5 % of the peak.
    pub fn learning_rate_at(&self, step: usize, total: usize) -> f64 {
        if step < self.warmup_steps {
            return self.learning_rate * (step + 1) as f64 / self.warmup_steps as f64;
        }
        let t = (step - self.warmup_steps) as f64
            / (total.saturating_sub(self.warmup_steps)).max(1) as f64;
        let c = 0.5 * (1.0 + (std::f64::consts::PI * t.min(1.0)).cos());
        self.learning_rate * (0.05 + 0.95 * c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_training_config_saved_before_the_swing_augmentation_reads_as_none() {
        let config = TrainingConfig::new(CompletionConfig::new());
        let mut json = serde_json::to_value(&config).unwrap();
        json.as_object_mut().unwrap().remove("swing_factor");
        json.as_object_mut().unwrap().remove("dropout");
        let read: TrainingConfig = serde_json::from_value(json).unwrap();
        assert_eq!(read.swing_factor, 1.0);
        assert_eq!(read.dropout, 0.0);
        assert_eq!(read.augmentation(), Augmentation::NONE);
        let mut wild = config.clone();
        wild.swing_factor = 0.5;
        assert!(wild.validate().is_err());
        wild.swing_factor = 1.4;
        assert!(wild.validate().is_ok());
        wild.dropout = 0.5;
        assert!(wild.validate().is_err());
        wild.dropout = 0.1;
        assert!(wild.validate().is_ok());
    }
}
