//! The completion network as methods of the benchmark harness (`phasemp
//! eval … --method completion|completion-nophase`, and `match`): windows on
//! the Bandai skeleton are retargeted onto the canonical skeleton and
//! completed by [`crate::learned::Network`] (the learned fit's fast mode),
//! then retargeted back. Keys come back bit for bit on the window's skeleton.

use std::sync::Arc;

use phasemp_completion::matching::MotionDatabase;
use phasemp_completion::Observed;
use phasemp_eval::task::{Method, Observation, Prediction, TaskKind};
use phasemp_eval::EvalError;
use phasemp_motion::retarget::to_canonical;
use phasemp_motion::Motion;

use crate::learned::Network;
use crate::method::{back, canonical_observations, failed, onto};

/// The completion network alone (the learned fit's fast mode).
pub struct CompletionMethod {
    name: String,
    pub network: Network,
}

impl CompletionMethod {
    pub fn new(name: &str, network: Network) -> CompletionMethod {
        CompletionMethod {
            name: name.to_string(),
            network,
        }
    }
}

/// `out` (on the window's skeleton) with the frames where `known` is set
/// copied bit for bit from `motion`.
pub(crate) fn with_known_frames(mut out: Motion, motion: &Motion, known: &[bool]) -> Motion {
    let n = out.joints();
    for (k, _) in known.iter().enumerate().filter(|(_, k)| **k) {
        out.translations[k * n..(k + 1) * n]
            .copy_from_slice(&motion.translations[k * n..(k + 1) * n]);
        out.rotations[k * n..(k + 1) * n].copy_from_slice(&motion.rotations[k * n..(k + 1) * n]);
    }
    out
}

impl Method for CompletionMethod {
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
        match observation {
            Observation::Poses { motion, known } => {
                let source = to_canonical(motion).map_err(failed)?;
                let out = self.network.inbetween(&source, known).map_err(failed)?;
                let m = back(&out, motion)?;
                // Known frames come back bit for bit on the window's own skeleton too.
                Ok(Prediction::from_motion(with_known_frames(m, motion, known)))
            }
            Observation::Noisy { motion } => {
                let source = to_canonical(motion).map_err(failed)?;
                let out = self.network.denoise(&source).map_err(failed)?;
                if out.fell_back() {
                    // Butterworth's answer on the window's own skeleton, not a round trip.
                    return Ok(Prediction::from_motion(
                        phasemp_eval::baselines::butterworth_motion(motion, 3.0, 4)
                            .map_err(failed)?,
                    ));
                }
                Ok(Prediction::from_motion(back(&out.motion, motion)?))
            }
            Observation::Positions { .. } | Observation::Keypoints { .. } => {
                let Some((obs, skeleton, fps)) = canonical_observations(observation)? else {
                    return Err(EvalError::Unsupported {
                        method: self.name.clone(),
                        task: task.name().to_string(),
                    });
                };
                // Occlusion's markers carry noise, sparse trackers do not (BENCHMARKS.md).
                let noisy = task != TaskKind::Sparse;
                let out = self.network.observed(&obs, fps, noisy).map_err(failed)?;
                Ok(Prediction::from_motion(onto(&out, skeleton, fps)?))
            }
        }
    }
}

/// Database matching (`match`): the nearest window of a motion library by
/// the key poses, aligned and warped to them; keys and transitions only.
pub struct MatchMethod {
    database: Arc<MotionDatabase>,
}

impl MatchMethod {
    pub fn new(database: Arc<MotionDatabase>) -> MatchMethod {
        MatchMethod { database }
    }
}

impl Method for MatchMethod {
    fn name(&self) -> &str {
        "match"
    }

    fn supports(&self, task: TaskKind) -> bool {
        matches!(task, TaskKind::Transition | TaskKind::Keys)
    }

    fn predict(&self, task: TaskKind, observation: &Observation) -> Result<Prediction, EvalError> {
        let Observation::Poses { motion, known } = observation else {
            return Err(EvalError::Unsupported {
                method: "match".into(),
                task: task.name().to_string(),
            });
        };
        let source = to_canonical(motion).map_err(failed)?;
        let out = self
            .database
            .complete(&Observed::keys(source, known))
            .map_err(failed)?;
        let m = back(&out, motion)?;
        Ok(Prediction::from_motion(with_known_frames(m, motion, known)))
    }
}
