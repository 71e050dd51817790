//! The fit as methods of the benchmark harness (`phasemp eval … --method
//! phasemp|nophase|quality|stage1`; `quality` is the learned fit's quality
//! mode, PhaseMP from the completion network's start): windows on the Bandai skeleton are retargeted
//! onto the canonical skeleton (poses) or matched to its joints by name
//! (positions, keypoints), fitted, and retargeted back.

use std::sync::Arc;

use phasemp_eval::task::{Method, Observation, Prediction, TaskKind};
use phasemp_eval::EvalError;
use phasemp_motion::retarget::{canonical, from_canonical, to_canonical};
use phasemp_motion::{Motion, Skeleton};
use phasemp_prior::state::JOINTS;

use crate::completion_method::with_known_frames;
use crate::control::Control;
use crate::energy::{Keypoints, Observations};
use crate::learned::{self, Mode, Network};
use crate::models::Models;
use crate::stage1::Stage1Config;
use crate::tasks::{
    denoise, fit_observed, inbetween, stage1_only, DenoiseConfig, InbetweenConfig, ObservedConfig,
    ObservedTask,
};

/// PhaseMP with a given prior: `phasemp` (phase) or `nophase` (the ablation)
/// from the classical start; with a network, from its start too (quality).
pub struct FitMethod {
    name: String,
    models: Models,
    /// Quality mode's network; `None`: the seed's fit from the classical start.
    pub network: Option<Network>,
    pub inbetween: InbetweenConfig,
    pub denoise: DenoiseConfig,
    pub positions: ObservedConfig,
    pub keypoints: ObservedConfig,
}

impl FitMethod {
    pub fn new(name: &str, models: Models) -> FitMethod {
        FitMethod {
            name: name.to_string(),
            models,
            network: None,
            inbetween: InbetweenConfig::default(),
            denoise: DenoiseConfig::default(),
            positions: ObservedConfig::for_task(ObservedTask::Fill),
            keypoints: ObservedConfig::for_task(ObservedTask::Lift2d),
        }
    }
}

pub(crate) fn failed(e: impl std::fmt::Display) -> EvalError {
    EvalError::Invalid(format!("fit: {e}"))
}

/// Back onto the window's own skeleton.
pub(crate) fn back(fitted: &Motion, like: &Motion) -> Result<Motion, EvalError> {
    onto(fitted, like.skeleton.clone(), like.fps)
}

pub(crate) fn onto(
    fitted: &Motion,
    skeleton: Arc<Skeleton>,
    fps: f32,
) -> Result<Motion, EvalError> {
    let mut m = from_canonical(fitted, skeleton).map_err(failed)?;
    m.fps = fps;
    Ok(m)
}

/// For each canonical joint, the index of the window skeleton's joint of the same name.
fn joint_map(skeleton: &Skeleton) -> Result<Vec<Option<usize>>, EvalError> {
    let map: Vec<Option<usize>> = canonical::JOINT_NAMES
        .iter()
        .map(|n| skeleton.index_of(n))
        .collect();
    if map[0].is_none() {
        return Err(EvalError::Invalid(
            "fit: the window's skeleton has no joint named Hips".into(),
        ));
    }
    Ok(map)
}

/// The harness's position or keypoint observation as canonical [`Observations`].
pub fn canonical_observations(
    observation: &Observation,
) -> Result<Option<(Observations, Arc<Skeleton>, f32)>, EvalError> {
    let (skeleton, fps) = match observation {
        Observation::Positions { skeleton, fps, .. }
        | Observation::Keypoints { skeleton, fps, .. } => (skeleton.clone(), *fps),
        _ => return Ok(None),
    };
    let map = joint_map(&skeleton)?;
    let n = skeleton.len();
    let frames = observation.frames();
    let mut obs = Observations::empty(frames);
    match observation {
        Observation::Positions {
            positions, visible, ..
        } => {
            for t in 0..frames {
                for (c, j) in map.iter().enumerate() {
                    if let Some(j) = *j {
                        if visible[t * n + j] {
                            obs.positions[t * JOINTS + c] = positions[t * n + j];
                            obs.weights[t * JOINTS + c] = 1.0;
                        }
                    }
                }
            }
        }
        Observation::Keypoints {
            points,
            confidence,
            camera,
            ..
        } => {
            let mut kp = Keypoints {
                points: vec![glam::Vec2::ZERO; frames * JOINTS],
                confidence: vec![0.0; frames * JOINTS],
                camera: *camera,
            };
            for t in 0..frames {
                for (c, j) in map.iter().enumerate() {
                    if let Some(j) = *j {
                        kp.points[t * JOINTS + c] = points[t * n + j];
                        kp.confidence[t * JOINTS + c] = confidence[t * n + j];
                    }
                }
            }
            obs.keypoints = Some(kp);
        }
        _ => unreachable!("matched above"),
    }
    Ok(Some((obs, skeleton, fps)))
}

impl Method for FitMethod {
    fn name(&self) -> &str {
        &self.name
    }

    fn supports(&self, task: TaskKind) -> bool {
        matches!(
            task,
            TaskKind::Transition
                | TaskKind::Keys
                | TaskKind::Denoise
                | TaskKind::Occlusion
                | TaskKind::Sparse
                | TaskKind::Video
        )
    }

    fn predict(&self, task: TaskKind, observation: &Observation) -> Result<Prediction, EvalError> {
        let m = &self.models;
        let control = &mut Control::none();
        match observation {
            Observation::Poses { motion, known } => {
                let keys: Vec<usize> = known
                    .iter()
                    .enumerate()
                    .filter(|(_, k)| **k)
                    .map(|(i, _)| i)
                    .collect();
                let source = to_canonical(motion).map_err(failed)?;
                let c = &self.inbetween;
                let out = match &self.network {
                    Some(n) => learned::inbetween(m, n, &source, &keys, Mode::Quality, c, control),
                    None => inbetween(m, &source, &keys, c, control),
                }
                .map_err(failed)?;
                // Known frames come back bit for bit on the window's own skeleton too.
                let fitted = back(&out.motion, motion)?;
                Ok(Prediction::from_motion(with_known_frames(
                    fitted, motion, known,
                )))
            }
            Observation::Noisy { motion } => {
                let source = to_canonical(motion).map_err(failed)?;
                let c = &self.denoise;
                let out = match &self.network {
                    Some(n) => learned::denoise(m, n, &source, Mode::Quality, c, control),
                    None => denoise(m, &source, c, control),
                }
                .map_err(failed)?;
                Ok(Prediction::from_motion(back(&out.motion, motion)?))
            }
            Observation::Positions { .. } | Observation::Keypoints { .. } => {
                let (obs, skeleton, fps) =
                    canonical_observations(observation)?.expect("positions or keypoints");
                let c = if obs.keypoints.is_some() {
                    &self.keypoints
                } else {
                    &self.positions
                };
                // Occlusion's markers carry noise, sparse trackers do not (BENCHMARKS.md).
                let noisy = task != TaskKind::Sparse;
                let out = match &self.network {
                    Some(n) => {
                        learned::fit_observed(m, n, &obs, fps, noisy, Mode::Quality, c, control)
                    }
                    None => fit_observed(m, &obs, fps, c, control),
                }
                .map_err(failed)?;
                Ok(Prediction::from_motion(onto(&out.motion, skeleton, fps)?))
            }
        }
    }
}

/// Stage 1 alone (`stage1`): alignment to the positions or keypoints plus
/// smoothness, no prior.
#[derive(Clone, Debug, Default)]
pub struct Stage1Method {
    pub positions: Stage1Config,
    pub keypoints: Stage1Config,
}

impl Stage1Method {
    pub fn new() -> Stage1Method {
        Stage1Method {
            positions: ObservedConfig::for_task(ObservedTask::Fill).stage1,
            keypoints: ObservedConfig::for_task(ObservedTask::Lift2d).stage1,
        }
    }
}

impl Method for Stage1Method {
    fn name(&self) -> &str {
        "stage1"
    }

    fn supports(&self, task: TaskKind) -> bool {
        matches!(
            task,
            TaskKind::Occlusion | TaskKind::Sparse | TaskKind::Video
        )
    }

    fn predict(&self, task: TaskKind, observation: &Observation) -> Result<Prediction, EvalError> {
        let Some((obs, skeleton, fps)) = canonical_observations(observation)? else {
            return Err(EvalError::Unsupported {
                method: "stage1".into(),
                task: task.name().to_string(),
            });
        };
        let config = if obs.keypoints.is_some() {
            &self.keypoints
        } else {
            &self.positions
        };
        let motion = stage1_only(&obs, fps, config, &mut Control::none()).map_err(failed)?;
        Ok(Prediction::from_motion(onto(&motion, skeleton, fps)?))
    }
}
