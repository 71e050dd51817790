//! What a method is given and what it returns; the [`Method`] trait.
//!
//! Every window is on the 21-joint evaluation skeleton (Bandai's, `Hips` root,
//! `joint_Root` left out) and normalised as BENCHMARKS.md says.

use std::sync::Arc;

use glam::{Quat, Vec2, Vec3};
use phasemp_motion::{Motion, Skeleton};

use crate::camera::Camera;
use crate::error::Result;

/// The six tasks of BENCHMARKS.md.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TaskKind {
    Transition,
    Keys,
    Denoise,
    Occlusion,
    Sparse,
    Video,
}

impl TaskKind {
    pub const ALL: [TaskKind; 6] = [
        TaskKind::Transition,
        TaskKind::Keys,
        TaskKind::Denoise,
        TaskKind::Occlusion,
        TaskKind::Sparse,
        TaskKind::Video,
    ];

    pub fn name(self) -> &'static str {
        match self {
            TaskKind::Transition => "transition",
            TaskKind::Keys => "keys",
            TaskKind::Denoise => "denoise",
            TaskKind::Occlusion => "occlusion",
            TaskKind::Sparse => "sparse",
            TaskKind::Video => "video",
        }
    }

    pub fn parse(s: &str) -> Option<TaskKind> {
        TaskKind::ALL.into_iter().find(|t| t.name() == s)
    }
}

/// The observed input of one window.
#[derive(Clone, Debug)]
pub enum Observation {
    /// Full poses (root position and every local rotation) at the frames where
    /// `known` is true (context and target, or keys). Unknown frames of `motion`
    /// hold the rest pose at the origin: a method must not read them.
    Poses { motion: Motion, known: Vec<bool> },
    /// Full poses at every frame, corrupted by noise.
    Noisy { motion: Motion },
    /// Global 3D joint positions, `[frames * joints]` metres, with visibility
    /// `[frames * joints]`. `skeleton` carries the subject's bone lengths.
    Positions {
        skeleton: Arc<Skeleton>,
        fps: f32,
        positions: Vec<Vec3>,
        visible: Vec<bool>,
    },
    /// 2D keypoints `[frames * joints]` in pixels with confidences in `[0, 1]`
    /// (0 = dropped), and the camera that saw them.
    Keypoints {
        skeleton: Arc<Skeleton>,
        fps: f32,
        points: Vec<Vec2>,
        confidence: Vec<f32>,
        camera: Camera,
    },
}

impl Observation {
    pub fn skeleton(&self) -> &Arc<Skeleton> {
        match self {
            Observation::Poses { motion, .. } | Observation::Noisy { motion } => &motion.skeleton,
            Observation::Positions { skeleton, .. } | Observation::Keypoints { skeleton, .. } => {
                skeleton
            }
        }
    }

    pub fn frames(&self) -> usize {
        match self {
            Observation::Poses { motion, .. } | Observation::Noisy { motion } => motion.frames(),
            Observation::Positions {
                positions,
                skeleton,
                ..
            } => positions.len() / skeleton.len(),
            Observation::Keypoints {
                points, skeleton, ..
            } => points.len() / skeleton.len(),
        }
    }
}

/// A method's answer for one window.
///
/// # Shapes
/// `positions`: `[frames * joints]` global positions, metres. `motion`, when the
/// method produces full poses, is on the observation's skeleton and gives
/// `positions` by FK.
#[derive(Clone, Debug)]
pub struct Prediction {
    pub positions: Vec<Vec3>,
    pub motion: Option<Motion>,
}

impl Prediction {
    pub fn from_motion(motion: Motion) -> Prediction {
        Prediction {
            positions: motion.global_positions(),
            motion: Some(motion),
        }
    }

    pub fn from_positions(positions: Vec<Vec3>) -> Prediction {
        Prediction {
            positions,
            motion: None,
        }
    }

    /// Global rotations `[frames * joints]`, when the method produced poses.
    pub fn global_rotations(&self) -> Option<Vec<Quat>> {
        self.motion.as_ref().map(|m| m.global_rotations())
    }
}

/// A method that the harness can run: a classical baseline, or (later) the
/// learned PhaseMP fit and its ablations.
pub trait Method: Send + Sync {
    /// The name used on the command line and in reports (`interp`, `phasemp`, …).
    fn name(&self) -> &str;
    /// Whether this method runs the given task.
    fn supports(&self, task: TaskKind) -> bool;
    /// Predicts the full window from the observation.
    fn predict(&self, task: TaskKind, observation: &Observation) -> Result<Prediction>;
}
