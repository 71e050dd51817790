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
pub mod observe;
pub mod observed;

use phasemp_motion::Motion;

use crate::learned::{Candidate, Start};
use crate::stage3::ClipReport;

pub use denoise::{denoise, DenoiseConfig};
pub use inbetween::{inbetween, InbetweenConfig, KeyCurve};
pub use observe::{anchored, full_poses, Anchor};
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
    /// Energy terms per 90-frame clip, at its start and at the result
    /// (empty where stage 3 did not run).
    pub clips: Vec<ClipReport>,
    /// Where the result started: the seed's fit from the classical start,
    /// the learned fit from the network's (or, quality, whichever won).
    pub start: Start,
    /// A quality fit's candidate starts and the energy stage 3 reached from
    /// each (empty otherwise).
    pub candidates: Vec<Candidate>,
    /// Learned denoising: the network's share of the answer (1: its own, 0:
    /// Butterworth's; between where it was blended towards the filter's,
    /// see `learned::NetworkConfig::blend_ratio`). `None` for other fits.
    pub network_share: Option<f32>,
}

impl FitOutput {
    /// Whether any clip diverged (its best iterate was returned).
    pub fn diverged(&self) -> bool {
        self.clips.iter().any(|c| c.diverged)
    }
}

/// Turns the rotations of `fitted` (decoded from stage 3's states) until its
/// joints follow `world` (`[frames * JOINTS]`, the positions stage 3's
/// energies scored): a state carries joint positions and rotations side by
/// side, the energies act on the positions, and a motion is written from the
/// rotations, so this inverse-kinematics pass (stage 1's solver, every joint
/// observed, stage 1's light smoothness) makes the written motion the one that was fitted.
pub fn follow_positions(
    fitted: &Motion,
    world: &[glam::Vec3],
    iterations: usize,
) -> crate::Result<Motion> {
    let frames = fitted.frames();
    let mut obs = crate::energy::Observations::empty(frames);
    obs.positions.copy_from_slice(world);
    obs.weights.fill(1.0);
    let config = crate::stage1::Stage1Config {
        root_iterations: 0,
        body_iterations: iterations,
        smooth_weight: 0.1,
        translation_rate: 0.005,
        rotation_rate: 0.01,
        ..crate::stage1::Stage1Config::default()
    };
    Ok(crate::stage1::fit(fitted, &obs, &config, &mut crate::Control::none())?.0)
}

/// Inverse-kinematics iterations of [`follow_positions`] after stage 3.
pub const FOLLOW_ITERATIONS: usize = 40;
