//! The tasks, one function each: a motion (or arrays) and a config in, a
//! [`FitOutput`] out.
//!
//! * [`inbetween`] — in-betweening from key poses (keys kept exactly).
//! * [`denoise`] — noisy full poses.
//! * [`observed`] — 3D positions with a visibility mask (occlusions, gaps,
//!   sparse trackers) or 2D keypoints and a camera (video).

pub mod denoise;
pub mod inbetween;
pub mod keys;
mod observe;
pub mod observed;

use phasemp_motion::Motion;

use crate::stage3::ClipReport;

pub use denoise::{denoise, DenoiseConfig};
pub use inbetween::{inbetween, InbetweenConfig, KeyCurve};
pub use observed::{check_observations, fit_observed, stage1_only, ObservedConfig, ObservedTask};

/// A task's result: the motion (canonical skeleton) and per-frame diagnostics.
#[derive(Clone, Debug)]
pub struct FitOutput {
    pub motion: Motion,
    /// `[frames * 2]` predicted toe contact probabilities (left, right).
    pub contacts: Vec<f32>,
    /// `[frames * phase_features]` the phase features the prior read
    /// (normalised; empty for the no-phase prior).
    pub phase: Vec<f32>,
    /// Energy terms per 90-frame clip, at its start and at the result.
    pub clips: Vec<ClipReport>,
}

impl FitOutput {
    /// Whether any clip diverged (its best iterate was returned).
    pub fn diverged(&self) -> bool {
        self.clips.iter().any(|c| c.diverged)
    }
}
