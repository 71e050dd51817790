//! `interp`: root translation LERP and local rotation SLERP between consecutive
//! known frames.

use phasemp_motion::{keyed, Motion};

use super::{known_frames, poses};
use crate::error::Result;
use crate::task::{Method, Observation, Prediction, TaskKind};

/// Between consecutive known frames `a < f < b`, with `t = (f − a) / (b − a)`:
/// root translation `lerp(a, b, t)`, every local rotation
/// [`rotation::slerp`]`(a, b, t)` (shorter arc). Non-root translations (offsets)
/// are those of frame `a`. Frames before the first or after the last known frame
/// hold that frame's pose. Known frames come back bit-for-bit.
///
/// `known`: `[frames]`. Fails when its length is wrong or no frame is known.
pub fn interp_motion(m: &Motion, known: &[bool]) -> Result<Motion> {
    let keys = known_frames(m, known)?;
    Ok(keyed::interpolate(m, &keys))
}

/// The `interp` baseline (transition, keys).
#[derive(Clone, Copy, Debug, Default)]
pub struct Interp;

impl Method for Interp {
    fn name(&self) -> &str {
        "interp"
    }

    fn supports(&self, task: TaskKind) -> bool {
        matches!(task, TaskKind::Transition | TaskKind::Keys)
    }

    fn predict(&self, task: TaskKind, observation: &Observation) -> Result<Prediction> {
        let (motion, known) = poses(self, task, observation)?;
        Ok(Prediction::from_motion(interp_motion(motion, known)?))
    }
}
