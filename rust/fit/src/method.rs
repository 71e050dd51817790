//! The fit as methods of the benchmark harness (`phasemp eval … --method
//! phasemp|nophase`): windows on the Bandai skeleton are retargeted onto the
//! canonical skeleton, fitted, and retargeted back.

use phasemp_eval::task::{Method, Observation, Prediction, TaskKind};
use phasemp_eval::EvalError;
use phasemp_motion::retarget::{from_canonical, to_canonical};
use phasemp_motion::Motion;

use crate::control::Control;
use crate::models::Models;
use crate::tasks::{denoise, inbetween, DenoiseConfig, InbetweenConfig};

/// PhaseMP with a given prior: `phasemp` (phase) or `nophase` (the ablation).
pub struct FitMethod {
    name: String,
    models: Models,
    pub inbetween: InbetweenConfig,
    pub denoise: DenoiseConfig,
}

impl FitMethod {
    pub fn new(name: &str, models: Models) -> FitMethod {
        FitMethod {
            name: name.to_string(),
            models,
            inbetween: InbetweenConfig::default(),
            denoise: DenoiseConfig::default(),
        }
    }
}

fn failed(e: impl std::fmt::Display) -> EvalError {
    EvalError::Invalid(format!("fit: {e}"))
}

/// Back onto the window's own skeleton.
fn back(fitted: &Motion, like: &Motion) -> Result<Motion, EvalError> {
    let mut m = from_canonical(fitted, like.skeleton.clone()).map_err(failed)?;
    m.fps = like.fps;
    Ok(m)
}

impl Method for FitMethod {
    fn name(&self) -> &str {
        &self.name
    }

    fn supports(&self, task: TaskKind) -> bool {
        matches!(task, TaskKind::Transition | TaskKind::Keys | TaskKind::Denoise)
    }

    fn predict(&self, task: TaskKind, observation: &Observation) -> Result<Prediction, EvalError> {
        match observation {
            Observation::Poses { motion, known } => {
                let keys: Vec<usize> = known.iter().enumerate().filter(|(_, k)| **k).map(|(i, _)| i).collect();
                let source = to_canonical(motion).map_err(failed)?;
                let out = inbetween(&self.models, &source, &keys, &self.inbetween, &mut Control::none()).map_err(failed)?;
                let mut m = back(&out.motion, motion)?;
                // Known frames come back bit for bit on the window's own skeleton too.
                let n = m.joints();
                for &k in &keys {
                    m.translations[k * n..(k + 1) * n].copy_from_slice(&motion.translations[k * n..(k + 1) * n]);
                    m.rotations[k * n..(k + 1) * n].copy_from_slice(&motion.rotations[k * n..(k + 1) * n]);
                }
                Ok(Prediction::from_motion(m))
            }
            Observation::Noisy { motion } => {
                let source = to_canonical(motion).map_err(failed)?;
                let out = denoise(&self.models, &source, &self.denoise, &mut Control::none()).map_err(failed)?;
                Ok(Prediction::from_motion(back(&out.motion, motion)?))
            }
            _ => Err(EvalError::Unsupported {
                method: self.name.clone(),
                task: task.name().to_string(),
            }),
        }
    }
}
