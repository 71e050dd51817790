//! What the network is told about a window: a motion on the canonical
//! skeleton and, per frame and joint, whether its local rotation is observed,
//! per frame whether the root position is observed and whether what is
//! observed there carries noise.
//!
//! Unobserved entries of `motion` are never read.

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
#[derive(Clone, Debug)]
pub struct Observed {
    pub motion: Motion,
    pub rotation_seen: Vec<bool>,
    pub root_seen: Vec<bool>,
    pub noisy: Vec<bool>,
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
        {
            return Err(CompletionError::Observation(format!(
                "masks of {} / {} / {} entries for {frames} frames of {JOINTS} joints",
                self.rotation_seen.len(),
                self.root_seen.len(),
                self.noisy.len()
            )));
        }
        if !self.root_seen.iter().any(|&s| s) {
            return Err(CompletionError::Observation(
                "the mask observes the root position at no frame: nothing places the body".into(),
            ));
        }
        if !self.rotation_seen.iter().any(|&s| s) {
            return Err(CompletionError::Observation(
                "the mask observes no rotation at any frame".into(),
            ));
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
