//! `zerovel`: hold the last known pose over every unknown span.
//!
//! For `transition` the predicted frames 10 … 9+T all take the pose of frame 9
//! (the last context frame). Frames before the first known frame take the first
//! known pose.

use phasemp_motion::Motion;

use super::{hold_known, known_frames, poses};
use crate::error::Result;
use crate::task::{Method, Observation, Prediction, TaskKind};

/// Every unknown frame gets the full pose (translations and rotations) of the
/// last known frame before it, or of the first known frame when none comes
/// before. Known frames are unchanged.
///
/// `known`: `[frames]`. Fails when its length is wrong or no frame is known.
pub fn zerovel_motion(m: &Motion, known: &[bool]) -> Result<Motion> {
    let keys = known_frames(m, known)?;
    Ok(hold_known(m, &keys))
}

/// The `zerovel` baseline (transition, keys).
#[derive(Clone, Copy, Debug, Default)]
pub struct ZeroVel;

impl Method for ZeroVel {
    fn name(&self) -> &str {
        "zerovel"
    }

    fn supports(&self, task: TaskKind) -> bool {
        matches!(task, TaskKind::Transition | TaskKind::Keys)
    }

    fn predict(&self, task: TaskKind, observation: &Observation) -> Result<Prediction> {
        let (motion, known) = poses(self, task, observation)?;
        Ok(Prediction::from_motion(zerovel_motion(motion, known)?))
    }
}
