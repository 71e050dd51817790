//! A motion clip: a skeleton and per-frame local transforms.

use std::sync::Arc;

use glam::{Quat, Vec3};

use crate::error::{MotionError, Result};
use crate::fk::{self, GlobalPose};
use crate::skeleton::Skeleton;

/// A clip on one skeleton.
///
/// # Shapes
/// * `translations`: `[frames * joints]`, local translation of each joint in its
///   parent's frame, metres (equal to the rest offset for joints without position
///   channels; the root's is its global position).
/// * `rotations`: `[frames * joints]`, local unit quaternions.
#[derive(Clone, Debug, PartialEq)]
pub struct Motion {
    pub skeleton: Arc<Skeleton>,
    /// Frames per second.
    pub fps: f32,
    pub translations: Vec<Vec3>,
    pub rotations: Vec<Quat>,
}

impl Motion {
    /// Builds a motion and checks shapes, finiteness and the frame rate.
    pub fn new(
        skeleton: Arc<Skeleton>,
        fps: f32,
        translations: Vec<Vec3>,
        rotations: Vec<Quat>,
    ) -> Result<Motion> {
        let m = Motion {
            skeleton,
            fps,
            translations,
            rotations,
        };
        m.validate()?;
        Ok(m)
    }

    /// A motion that holds the rest pose for `frames` frames.
    pub fn rest(skeleton: Arc<Skeleton>, fps: f32, frames: usize) -> Motion {
        let n = skeleton.len();
        let t = skeleton.rest_translations();
        let translations = (0..frames).flat_map(|_| t.iter().copied()).collect();
        Motion {
            skeleton,
            fps,
            translations,
            rotations: vec![Quat::IDENTITY; frames * n],
        }
    }

    /// Checks array lengths, finite values and a positive frame rate.
    pub fn validate(&self) -> Result<()> {
        let n = self.skeleton.len();
        if !(self.fps.is_finite() && self.fps > 0.0) {
            return Err(MotionError::Invalid(format!(
                "frame rate must be positive, got {}",
                self.fps
            )));
        }
        if self.rotations.len() != self.translations.len() || self.rotations.len() % n != 0 {
            return Err(MotionError::Invalid(format!(
                "expected frames × {n} rotations and translations, got {} and {}",
                self.rotations.len(),
                self.translations.len()
            )));
        }
        if self.rotations.is_empty() {
            return Err(MotionError::Invalid("the motion has zero frames".into()));
        }
        if let Some(i) = self
            .rotations
            .iter()
            .position(|q| !q.is_finite())
            .or_else(|| self.translations.iter().position(|t| !t.is_finite()))
        {
            return Err(MotionError::Invalid(format!(
                "non-finite value at frame {}, joint '{}'",
                i / n,
                self.skeleton.joints[i % n].name
            )));
        }
        Ok(())
    }

    pub fn frames(&self) -> usize {
        self.rotations.len() / self.skeleton.len()
    }

    pub fn joints(&self) -> usize {
        self.skeleton.len()
    }

    /// Local rotations of one frame, `[joints]`.
    pub fn frame_rotations(&self, frame: usize) -> &[Quat] {
        let n = self.joints();
        &self.rotations[frame * n..(frame + 1) * n]
    }

    /// Local translations of one frame, `[joints]`.
    pub fn frame_translations(&self, frame: usize) -> &[Vec3] {
        let n = self.joints();
        &self.translations[frame * n..(frame + 1) * n]
    }

    pub fn rotation(&self, frame: usize, joint: usize) -> Quat {
        self.rotations[frame * self.joints() + joint]
    }

    pub fn translation(&self, frame: usize, joint: usize) -> Vec3 {
        self.translations[frame * self.joints() + joint]
    }

    /// Global position of the root joint at each frame, `[frames]`, metres.
    pub fn root_positions(&self) -> Vec<Vec3> {
        (0..self.frames()).map(|f| self.translation(f, 0)).collect()
    }

    /// Forward kinematics of one frame.
    pub fn global_pose(&self, frame: usize) -> GlobalPose {
        fk::forward(
            &self.skeleton,
            self.frame_translations(frame),
            self.frame_rotations(frame),
        )
    }

    /// Global joint positions of every frame, `[frames * joints]`, metres.
    pub fn global_positions(&self) -> Vec<Vec3> {
        let mut out = Vec::with_capacity(self.rotations.len());
        for f in 0..self.frames() {
            out.extend(self.global_pose(f).positions);
        }
        out
    }

    /// Global joint rotations of every frame, `[frames * joints]`.
    pub fn global_rotations(&self) -> Vec<Quat> {
        let mut out = Vec::with_capacity(self.rotations.len());
        for f in 0..self.frames() {
            out.extend(self.global_pose(f).rotations);
        }
        out
    }

    /// The frames `start..end` as a new motion.
    pub fn slice(&self, start: usize, end: usize) -> Result<Motion> {
        if start >= end || end > self.frames() {
            return Err(MotionError::Invalid(format!(
                "frame range {start}..{end} is outside 0..{}",
                self.frames()
            )));
        }
        let n = self.joints();
        Ok(Motion {
            skeleton: self.skeleton.clone(),
            fps: self.fps,
            translations: self.translations[start * n..end * n].to_vec(),
            rotations: self.rotations[start * n..end * n].to_vec(),
        })
    }

    /// The same motion with every length multiplied by `factor` (a change of
    /// unit): translations, rest offsets and End Sites.
    pub fn scaled(&self, factor: f32) -> Motion {
        let mut skeleton = (*self.skeleton).clone();
        for j in &mut skeleton.joints {
            j.offset *= factor;
            j.end_site = j.end_site.map(|e| e * factor);
        }
        Motion {
            skeleton: Arc::new(skeleton),
            fps: self.fps,
            translations: self.translations.iter().map(|t| *t * factor).collect(),
            rotations: self.rotations.clone(),
        }
    }

    /// Duration in seconds (frames / fps).
    pub fn duration(&self) -> f32 {
        self.frames() as f32 / self.fps
    }
}
