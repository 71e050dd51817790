//! The completion network as methods of the benchmark harness (`phasemp
//! eval … --method completion|completion-nophase`): windows on the Bandai
//! skeleton are retargeted onto the canonical skeleton and completed in one
//! network pass. Poses (keys, transitions) and noisy poses go in as they are.
//! A network that reads observed positions gets 3D positions (occlusion,
//! sparse trackers) as they are and 2D keypoints (video) as the joint
//! positions of stage 1's lifted pose, marked noisy; an older network reads
//! stage 1's pose as noisy rotations where the joints were seen and as
//! unobserved where they were not.

use std::sync::Arc;

use phasemp_completion::confidence::observed_displacement;
use phasemp_completion::contact::{plant_feet, PlantConfig};
use phasemp_completion::matching::MotionDatabase;
use phasemp_completion::{Completer, Observed, JOINTS};
use phasemp_eval::baselines::butterworth_motion;
use phasemp_eval::task::{Method, Observation, Prediction, TaskKind};
use phasemp_eval::EvalError;
use phasemp_motion::retarget::{canonical, to_canonical};
use phasemp_motion::Motion;

use crate::control::Control;
use crate::energy::Observations;
use crate::method::{back, canonical_observations, failed, onto};
use crate::stage1::{self, Stage1Config};
use crate::tasks::{stage1_only, ObservedConfig, ObservedTask};

/// The completion network alone.
pub struct CompletionMethod {
    name: String,
    completer: Arc<Completer>,
    pub positions: Stage1Config,
    pub keypoints: Stage1Config,
    /// Denoising falls back to the classical filter (Butterworth, 3 Hz, order
    /// 4) where the network moves the noisy input by more than this, metres
    /// ([`observed_displacement`]): the window is unlike anything it learned.
    pub fallback_displacement: Option<f32>,
    /// The network's denoised output goes through the Butterworth filter
    /// (order 4) at this cutoff, Hz: it removes the high-frequency residue the
    /// network leaves (on val's first 60 jitter windows the acceleration error
    /// falls from 20.7 to 2.5 and MPJPE from 15.6 to 14.0 mm at 3 Hz).
    pub smooth_noisy_hz: Option<f32>,
    /// The network's answer to 3D positions and 2D keypoints is refined
    /// towards them by stage 1's energy ([`stage1::refine`]) for this many
    /// iterations, so what is observed is met on any skeleton (0: none).
    pub refine_iterations: usize,
    /// The position weight of that refinement where the positions carry
    /// noise (occlusion's markers, a lifted video), relative to clean ones.
    pub refine_noisy_weight: f32,
    /// Adam's step of that refinement's rotations, radians (the root's
    /// position moves by a tenth of it in metres).
    pub refine_rate: f32,
    /// In-betweens (keys, transitions): planted feet held still
    /// ([`plant_feet`]); `None`: the network's feet as they are.
    pub plant: Option<PlantConfig>,
}

/// The default of [`CompletionMethod::smooth_noisy_hz`], Hz.
pub const SMOOTH_NOISY_HZ: f32 = 3.0;

/// The default of [`CompletionMethod::fallback_displacement`], metres.
pub const FALLBACK_DISPLACEMENT: f32 = 0.065;

/// The default of [`CompletionMethod::refine_iterations`].
pub const REFINE_ITERATIONS: usize = 80;

/// The default of [`CompletionMethod::refine_noisy_weight`].
pub const REFINE_NOISY_WEIGHT: f32 = 0.1;

/// The default of [`CompletionMethod::refine_rate`], radians.
pub const REFINE_RATE: f32 = 0.01;

impl CompletionMethod {
    pub fn new(name: &str, completer: Arc<Completer>) -> CompletionMethod {
        CompletionMethod {
            name: name.to_string(),
            completer,
            positions: ObservedConfig::for_task(ObservedTask::Fill).stage1,
            keypoints: ObservedConfig::for_task(ObservedTask::Lift2d).stage1,
            fallback_displacement: Some(FALLBACK_DISPLACEMENT),
            smooth_noisy_hz: Some(SMOOTH_NOISY_HZ),
            refine_iterations: REFINE_ITERATIONS,
            refine_noisy_weight: REFINE_NOISY_WEIGHT,
            refine_rate: REFINE_RATE,
            plant: Some(PlantConfig::default()),
        }
    }

    /// `out` (canonical) refined towards `obs` ([`CompletionMethod::refine_iterations`]).
    fn refined(&self, out: Motion, obs: &Observations, noisy: bool) -> Result<Motion, EvalError> {
        if self.refine_iterations == 0 {
            return Ok(out);
        }
        let weight = if noisy { self.refine_noisy_weight } else { 1.0 };
        let config = Stage1Config {
            body_iterations: self.refine_iterations,
            position_weight: self.positions.position_weight * weight,
            keypoint_weight: self.keypoints.keypoint_weight * weight,
            rotation_rate: self.refine_rate,
            translation_rate: self.refine_rate * 0.1,
            ..self.positions
        };
        let (m, _) = stage1::refine(&out, obs, &config, &mut Control::none()).map_err(failed)?;
        Ok(m)
    }
}

/// Which local rotations stage 1 could read off visible positions: a joint's
/// rotation when it and at least one child are seen (a leaf's when it is seen).
/// `visible`: `[frames * JOINTS]` canonical → `[frames * JOINTS]`.
pub fn rotations_seen(visible: &[bool]) -> Vec<bool> {
    let frames = visible.len() / JOINTS;
    let mut out = vec![false; visible.len()];
    for f in 0..frames {
        let v = &visible[f * JOINTS..(f + 1) * JOINTS];
        for j in 0..JOINTS {
            let mut children = (0..JOINTS)
                .filter(|&c| canonical::PARENTS[c] == Some(j))
                .peekable();
            let leaf = children.peek().is_none();
            out[f * JOINTS + j] = v[j] && (leaf || children.any(|c| v[c]));
        }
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
                let mut out = self
                    .completer
                    .complete(&Observed::keys(source, known))
                    .map_err(failed)?;
                if let Some(plant) = &self.plant {
                    plant_feet(&mut out, known, plant);
                }
                let mut m = back(&out, motion)?;
                // Known frames come back bit for bit on the window's own skeleton too.
                let n = m.joints();
                for (k, _) in known.iter().enumerate().filter(|(_, k)| **k) {
                    m.translations[k * n..(k + 1) * n]
                        .copy_from_slice(&motion.translations[k * n..(k + 1) * n]);
                    m.rotations[k * n..(k + 1) * n]
                        .copy_from_slice(&motion.rotations[k * n..(k + 1) * n]);
                }
                Ok(Prediction::from_motion(m))
            }
            Observation::Noisy { motion } => {
                let source = to_canonical(motion).map_err(failed)?;
                let observed = Observed::noisy(source);
                let out = self.completer.complete(&observed).map_err(failed)?;
                let moved = observed_displacement(&observed, &out);
                if let (Some(d), Some(limit)) = (moved, self.fallback_displacement) {
                    if d > limit {
                        return Ok(Prediction::from_motion(
                            butterworth_motion(motion, 3.0, 4).map_err(failed)?,
                        ));
                    }
                }
                let mut out = back(&out, motion)?;
                if let Some(hz) = self.smooth_noisy_hz {
                    out = butterworth_motion(&out, hz, 4).map_err(failed)?;
                }
                Ok(Prediction::from_motion(out))
            }
            Observation::Positions { .. } | Observation::Keypoints { .. } => {
                let Some((obs, skeleton, fps)) = canonical_observations(observation)? else {
                    return Err(EvalError::Unsupported {
                        method: self.name.clone(),
                        task: task.name().to_string(),
                    });
                };
                let config = if obs.keypoints.is_some() {
                    &self.keypoints
                } else {
                    &self.positions
                };
                let complete_positions = |observed: Observed| -> Result<Prediction, EvalError> {
                    let noisy = observed.noisy.iter().any(|&n| n);
                    let out = self.completer.complete(&observed).map_err(failed)?;
                    let out = self.refined(out, &obs, noisy)?;
                    Ok(Prediction::from_motion(onto(&out, skeleton.clone(), fps)?))
                };
                let reads_positions = self.completer.meta().config.observed_positions;
                if reads_positions && obs.keypoints.is_none() {
                    let seen: Vec<bool> = obs.weights.iter().map(|&w| w > 0.0).collect();
                    // Occlusion's markers carry noise, sparse trackers do not (BENCHMARKS.md).
                    let noisy = task != TaskKind::Sparse;
                    return complete_positions(Observed::positions(
                        obs.positions.clone(),
                        seen,
                        fps,
                        noisy,
                    ));
                }
                let pose = stage1_only(&obs, fps, config, &mut Control::none()).map_err(failed)?;
                let frames = pose.frames();
                if reads_positions {
                    // Video: the lifted pose's joints as noisy positions, every joint seen.
                    let p = pose.global_positions();
                    return complete_positions(Observed::positions(
                        p,
                        vec![true; frames * JOINTS],
                        fps,
                        true,
                    ));
                }
                let mut observed = Observed::noisy(pose);
                if obs.keypoints.is_none() {
                    let visible: Vec<bool> = obs.weights.iter().map(|&w| w > 0.0).collect();
                    observed.rotation_seen = rotations_seen(&visible);
                    observed.root_seen = (0..frames).map(|f| visible[f * JOINTS]).collect();
                    if !observed.root_seen.iter().any(|&s| s) {
                        // Hips never seen: stage 1 still placed them.
                        observed.root_seen = vec![true; frames];
                    }
                }
                let out = self.completer.complete(&observed).map_err(failed)?;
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
        let mut m = back(&out, motion)?;
        let n = m.joints();
        for (k, _) in known.iter().enumerate().filter(|(_, k)| **k) {
            m.translations[k * n..(k + 1) * n]
                .copy_from_slice(&motion.translations[k * n..(k + 1) * n]);
            m.rotations[k * n..(k + 1) * n].copy_from_slice(&motion.rotations[k * n..(k + 1) * n]);
        }
        Ok(Prediction::from_motion(m))
    }
}
