//! `noisy`: the noisy input itself, the floor every denoiser must beat.

use phasemp_motion::Motion;

use super::noisy;
use crate::error::Result;
use crate::task::{Method, Observation, Prediction, TaskKind};

/// Returns the input unchanged.
pub fn noisy_motion(m: &Motion) -> Motion {
    m.clone()
}

/// The `noisy` baseline (denoise).
#[derive(Clone, Copy, Debug, Default)]
pub struct Noisy;

impl Method for Noisy {
    fn name(&self) -> &str {
        "noisy"
    }

    fn supports(&self, task: TaskKind) -> bool {
        task == TaskKind::Denoise
    }

    fn predict(&self, task: TaskKind, observation: &Observation) -> Result<Prediction> {
        let motion = noisy(self, task, observation)?;
        Ok(Prediction::from_motion(noisy_motion(motion)))
    }
}
