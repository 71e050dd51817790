//! What the network is told about a window: a motion on the canonical
//! skeleton and, per frame and joint, whether its local rotation is observed,
//! per frame whether the root position is observed and whether what is
//! observed there carries noise; and, per frame and joint, global joint
//! positions where those are what was observed (markers, trackers, a lifted
//! video), with the rotations read off them by [`crate::ik`].
//!
//! Unobserved entries of `motion` and `positions` are never read.

use glam::Vec3;
use phasemp_motion::retarget::canonical;
use phasemp_motion::Motion;

use crate::error::{CompletionError, Result};

/// Joints of the canonical skeleton.
pub const JOINTS: usize = 21;

/// One window to complete.
///
/// # Shapes
/// * `motion`: `frames` frames on [`canonical::skeleton`], metres, any frame rate
///   (the network was trained at 30 fps).
/// * `rotation_seen`: `[frames * JOINTS]`, the local rotation of joint `j` at
///   frame `f` is observed (the Hips' is its global rotation).
/// * `root_seen`: `[frames]`, the Hips position is observed.
/// * `noisy`: `[frames]`, what is observed at this frame is noisy (denoising,
///   a pose fitted to noisy markers); otherwise it is exact (keys, context).
/// * `positions`: `[frames * JOINTS]` global joint positions, metres (the
///   motion's world), read where `position_seen` (`[frames * JOINTS]`) is set.
#[derive(Clone, Debug)]
pub struct Observed {
    pub motion: Motion,
    pub rotation_seen: Vec<bool>,
    pub root_seen: Vec<bool>,
    pub noisy: Vec<bool>,
    pub positions: Vec<Vec3>,
    pub position_seen: Vec<bool>,
}

impl Observed {
    /// Full poses at `known` frames, exact (keys, transition context and target).
    pub fn keys(motion: Motion, known: &[bool]) -> Observed {
        let rotation_seen = known
            .iter()
            .flat_map(|&k| std::iter::repeat_n(k, JOINTS))
            .collect();
        let frames = known.len();
        Observed {
            motion,
            rotation_seen,
            root_seen: known.to_vec(),
            noisy: vec![false; frames],
            positions: vec![Vec3::ZERO; frames * JOINTS],
            position_seen: vec![false; frames * JOINTS],
        }
    }

    /// Global joint positions (`[frames * JOINTS]`, metres, canonical joint
    /// order) seen where `seen` is set, `noisy` or exact; the rotations come
    /// from [`crate::ik::pose_from_positions`].
    pub fn positions(positions: Vec<Vec3>, seen: Vec<bool>, fps: f32, noisy: bool) -> Observed {
        let frames = seen.len() / JOINTS;
        let pose = crate::ik::pose_from_positions(&positions, &seen, fps);
        Observed {
            motion: pose.motion,
            rotation_seen: pose.rotation_seen,
            root_seen: pose.root_seen,
            noisy: vec![noisy; frames],
            positions,
            position_seen: seen,
        }
    }

    /// Every frame observed with noise (denoising).
    pub fn noisy(motion: Motion) -> Observed {
        let frames = motion.frames();
        Observed {
            motion,
            rotation_seen: vec![true; frames * JOINTS],
            root_seen: vec![true; frames],
            noisy: vec![true; frames],
            positions: vec![Vec3::ZERO; frames * JOINTS],
            position_seen: vec![false; frames * JOINTS],
        }
    }

    pub fn frames(&self) -> usize {
        self.root_seen.len()
    }

    /// Frames whose whole pose is observed exactly: the keys kept bit for bit.
    pub fn exact_frames(&self) -> Vec<usize> {
        (0..self.frames())
            .filter(|&f| {
                !self.noisy[f]
                    && self.root_seen[f]
                    && self.rotation_seen[f * JOINTS..(f + 1) * JOINTS]
                        .iter()
                        .all(|&s| s)
            })
            .collect()
    }

    /// Puts this observation's whole exact poses ([`Self::exact_frames`]) back
    /// into `out` (one skeleton and length) bit for bit, e.g. after averaging
    /// answers whose means are not exact.
    pub fn restore_exact(&self, out: &mut Motion) {
        let n = JOINTS;
        for f in self.exact_frames() {
            out.translations[f * n..(f + 1) * n]
                .copy_from_slice(&self.motion.translations[f * n..(f + 1) * n]);
            out.rotations[f * n..(f + 1) * n]
                .copy_from_slice(&self.motion.rotations[f * n..(f + 1) * n]);
        }
    }

    /// Checks shapes, the skeleton, finiteness of what is observed, and that
    /// something is observed; `max_frames` is the longest window accepted.
    pub fn validate(&self, max_frames: usize) -> Result<()> {
        let frames = self.motion.frames();
        if frames == 0 {
            return Err(CompletionError::Observation(
                "the window has no frames".into(),
            ));
        }
        if frames > max_frames {
            return Err(CompletionError::Observation(format!(
                "the window has {frames} frames; the network completes at most {max_frames} at once (split the motion, or use the sliding completion of longer motions)"
            )));
        }
        if self.motion.joints() != JOINTS
            || self
                .motion
                .skeleton
                .names()
                .zip(canonical::JOINT_NAMES)
                .any(|(a, b)| a != b)
        {
            return Err(CompletionError::Observation(
                "the motion is not on the canonical skeleton (retarget it first, e.g. phasemp_motion::retarget::to_canonical)".into(),
            ));
        }
        if self.root_seen.len() != frames
            || self.noisy.len() != frames
            || self.rotation_seen.len() != frames * JOINTS
            || self.position_seen.len() != frames * JOINTS
            || self.positions.len() != frames * JOINTS
        {
            return Err(CompletionError::Observation(format!(
                "masks of {} / {} / {} / {} entries and {} positions for {frames} frames of {JOINTS} joints",
                self.rotation_seen.len(),
                self.root_seen.len(),
                self.noisy.len(),
                self.position_seen.len(),
                self.positions.len()
            )));
        }
        if !self.root_seen.iter().any(|&s| s) {
            return Err(CompletionError::Observation(
                "the mask observes the root position at no frame: nothing places the body".into(),
            ));
        }
        if !self.rotation_seen.iter().any(|&s| s) && !self.position_seen.iter().any(|&s| s) {
            return Err(CompletionError::Observation(
                "the mask observes no rotation and no joint position at any frame".into(),
            ));
        }
        for (i, p) in self.positions.iter().enumerate() {
            if self.position_seen[i] && !p.is_finite() {
                return Err(CompletionError::Observation(format!(
                    "frame {}, joint {}: the observed position is not finite",
                    i / JOINTS,
                    canonical::JOINT_NAMES[i % JOINTS]
                )));
            }
        }
        for f in 0..frames {
            if self.root_seen[f] && !self.motion.translation(f, 0).is_finite() {
                return Err(CompletionError::Observation(format!(
                    "frame {f}: the observed root position is not finite"
                )));
            }
            for j in 0..JOINTS {
                if self.rotation_seen[f * JOINTS + j] {
                    let q = self.motion.rotation(f, j);
                    if !q.is_finite() || q.length_squared() < 1e-12 {
                        return Err(CompletionError::Observation(format!(
                            "frame {f}, joint {}: the observed rotation is not a finite non-zero quaternion",
                            canonical::JOINT_NAMES[j]
                        )));
                    }
                }
            }
        }
        Ok(())
    }
}
