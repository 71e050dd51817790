//! The six tasks of BENCHMARKS.md, their variants, and the runner that feeds
//! every window to a [`Method`] and scores its predictions.
//!
//! For each window: cut it from its clip, normalise it at the reference frame
//! (the last context frame for `transition`, the first frame otherwise), build
//! the observation with the window's own seeded generator, ask the method, and
//! score the prediction against the normalised ground truth. Windows run in
//! parallel; results do not depend on the thread count.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use glam::{Quat, Vec3};
use phasemp_motion::dataset::{cut_windows, Clip, WindowRef};
use phasemp_motion::Motion;
use rayon::prelude::*;

use crate::camera::Camera;
use crate::corruption::{self, DenoiseNoise, LEG_JOINTS, SPARSE_TRACKERS};
use crate::error::{EvalError, Result};
use crate::metrics::{self, frame_joint_mask, joint_set, Mean, Npss, PositionStats, MM};
use crate::report::{Dump, TaskResult};
use crate::task::{Method, Observation, Prediction, TaskKind};
use crate::window::Normalisation;

/// Context frames of the `transition` task.
pub const TRANSITION_CONTEXT: usize = 10;
/// Windows of the L2P statistics: 50 frames every 20, normalised at frame 9.
pub const L2P_STATS_WINDOW: (usize, usize, usize) = (50, 20, 9);

/// Key spacings above this (60, 120: keys 2 and 4 s apart) use 121-frame
/// windows, step 120, so that keys land at 0, 60, 120 or at 0, 120.
pub const LONG_KEY_GAP: usize = 30;

/// One task variant of BENCHMARKS.md.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variant {
    /// In-betweening with `length` missing frames after 10 context frames.
    Transition { length: usize },
    /// Full-pose keys every `every` frames over 91 frames (10, 15, 30), or
    /// over 121 frames for the long gaps (60, 120).
    Keys { every: usize },
    /// Noisy mocap.
    Denoise(DenoiseNoise),
    /// The legs are never observed.
    Lowerbody,
    /// Every joint unobserved for `frames` frames in the middle of the window.
    Gap { frames: usize },
    /// Six 3D trackers.
    Sparse,
    /// 2D keypoints from the benchmark camera.
    Video,
}

impl Variant {
    pub fn task(self) -> TaskKind {
        match self {
            Variant::Transition { .. } => TaskKind::Transition,
            Variant::Keys { .. } => TaskKind::Keys,
            Variant::Denoise(_) => TaskKind::Denoise,
            Variant::Lowerbody | Variant::Gap { .. } => TaskKind::Occlusion,
            Variant::Sparse => TaskKind::Sparse,
            Variant::Video => TaskKind::Video,
        }
    }

    /// Every variant of a task, in BENCHMARKS.md order.
    pub fn all(task: TaskKind) -> Vec<Variant> {
        match task {
            TaskKind::Transition => [5, 15, 30, 45]
                .map(|length| Variant::Transition { length })
                .to_vec(),
            TaskKind::Keys => [10, 15, 30, 60, 120]
                .map(|every| Variant::Keys { every })
                .to_vec(),
            TaskKind::Denoise => DenoiseNoise::ALL.map(Variant::Denoise).to_vec(),
            TaskKind::Occlusion => vec![
                Variant::Lowerbody,
                Variant::Gap { frames: 15 },
                Variant::Gap { frames: 30 },
                Variant::Gap { frames: 60 },
            ],
            TaskKind::Sparse => vec![Variant::Sparse],
            TaskKind::Video => vec![Variant::Video],
        }
    }

    /// The variant's name on the command line and in reports: `5`…`45` for
    /// transition lengths, `10`/`15`/`30`/`60`/`120` for key spacing, `jitter`/`spikes`,
    /// `lowerbody`/`gap15`/`gap30`/`gap60`, `trackers`, `camera`.
    pub fn name(self) -> String {
        match self {
            Variant::Transition { length } => length.to_string(),
            Variant::Keys { every } => every.to_string(),
            Variant::Denoise(n) => n.name().to_string(),
            Variant::Lowerbody => "lowerbody".into(),
            Variant::Gap { frames } => format!("gap{frames}"),
            Variant::Sparse => "trackers".into(),
            Variant::Video => "camera".into(),
        }
    }

    pub fn parse(task: TaskKind, name: &str) -> Result<Variant> {
        let all = Variant::all(task);
        all.iter()
            .copied()
            .find(|v| v.name() == name)
            .ok_or_else(|| {
                let names: Vec<String> = all.iter().map(|v| v.name()).collect();
                EvalError::Invalid(format!(
                    "task '{}' has no variant '{name}' (variants: {})",
                    task.name(),
                    names.join(", ")
                ))
            })
    }

    /// Window length and step, frames.
    pub fn window(self) -> (usize, usize) {
        if let Variant::Keys { every } = self {
            if every > LONG_KEY_GAP {
                return (121, 120);
            }
        }
        match self.task() {
            TaskKind::Transition => (65, 40),
            TaskKind::Keys => (91, 90),
            TaskKind::Denoise | TaskKind::Occlusion => (120, 120),
            TaskKind::Sparse | TaskKind::Video => (90, 90),
        }
    }

    /// The frame at which the window is normalised.
    pub fn reference_frame(self) -> usize {
        match self {
            Variant::Transition { .. } => TRANSITION_CONTEXT - 1,
            _ => 0,
        }
    }

    /// Frames whose full pose is observed (pose tasks only), `[frames]`.
    fn known_frames(self, frames: usize) -> Option<Vec<bool>> {
        match self {
            Variant::Transition { length } => Some(
                (0..frames)
                    .map(|f| f < TRANSITION_CONTEXT || f == TRANSITION_CONTEXT + length)
                    .collect(),
            ),
            Variant::Keys { every } => Some((0..frames).map(|f| f % every == 0).collect()),
            _ => None,
        }
    }

    /// The frames a transition or keys method predicts and is scored on, `[frames]`.
    fn predicted_frames(self, frames: usize) -> Option<Vec<bool>> {
        match self {
            Variant::Transition { length } => Some(
                (0..frames)
                    .map(|f| (TRANSITION_CONTEXT..TRANSITION_CONTEXT + length).contains(&f))
                    .collect(),
            ),
            Variant::Keys { .. } => self
                .known_frames(frames)
                .map(|k| k.into_iter().map(|b| !b).collect()),
            _ => None,
        }
    }

    /// The metric names this variant reports, in order. `foot_skating_gt` is
    /// the ground truth's own foot skating, beside the method's `foot_skating`.
    pub fn metric_names(self) -> &'static [&'static str] {
        match self.task() {
            TaskKind::Transition => &[
                "l2q",
                "l2p",
                "npss",
                "mpjpe",
                "foot_skating",
                "foot_skating_gt",
            ],
            TaskKind::Keys => &[
                "mpjpe",
                "l2q",
                "npss",
                "foot_skating",
                "foot_skating_gt",
                "key_change",
            ],
            TaskKind::Denoise => &[
                "mpjpe",
                "accel",
                "jitter",
                "foot_skating",
                "foot_skating_gt",
                "l2q",
            ],
            TaskKind::Occlusion => match self {
                Variant::Lowerbody => &["mpjpe_occluded", "mpjpe_all"],
                _ => &["mpjpe_gap", "accel"],
            },
            TaskKind::Sparse => &[
                "mpjpe_all",
                "mpjpe_unobserved",
                "accel",
                "foot_skating",
                "foot_skating_gt",
            ],
            TaskKind::Video => &["mpjpe_root_rel", "pa_mpjpe", "root_traj", "accel"],
        }
    }
}

/// What the runner needs besides the method.
pub struct Protocol<'a> {
    /// The clips of the evaluated split, on the 21-joint evaluation skeleton.
    pub clips: &'a [Clip],
    /// The split's name for reports (the list file's name).
    pub split: String,
    pub seed: u64,
    /// Keep only the first N windows.
    pub limit: Option<usize>,
    /// L2P statistics from the training split; L2P is NaN without them.
    pub l2p_stats: Option<&'a PositionStats>,
    /// Keep every window's ground truth and prediction for `--dump`.
    pub keep_dump: bool,
    /// Called with (windows done, windows in all).
    pub progress: Option<&'a (dyn Fn(usize, usize) + Sync)>,
}

/// The scores of one window.
struct WindowScore {
    means: Vec<Mean>,
    npss: Npss,
    key_change: f64,
    dump: Option<(Vec<Vec3>, Vec<Quat>, Vec<Vec3>, Vec<Quat>)>,
}

/// The windows of a variant on these clips (BENCHMARKS.md: from frame 0 of each
/// clip, every `step` frames, kept if they fit, in list order).
pub fn windows(clips: &[Clip], variant: Variant, limit: Option<usize>) -> Vec<WindowRef> {
    let (frames, step) = variant.window();
    cut_windows(clips, frames, step, limit)
}

/// The normalised ground truth of a window.
pub fn ground_truth(clips: &[Clip], w: WindowRef, variant: Variant) -> Result<Motion> {
    let m = clips[w.clip].motion.slice(w.start, w.start + w.frames)?;
    Ok(Normalisation::at(&m, variant.reference_frame())?.apply(&m))
}

/// The observation a method gets for a window. `window_index` selects the
/// window's random stream.
pub fn observe(
    variant: Variant,
    gt: &Motion,
    seed: u64,
    window_index: usize,
) -> Result<Observation> {
    let mut rng = corruption::window_rng(seed, window_index);
    let skeleton = gt.skeleton.clone();
    let joints = gt.joints();
    let frames = gt.frames();
    let positions = || gt.global_positions();
    Ok(match variant {
        Variant::Transition { .. } | Variant::Keys { .. } => {
            let known = variant.known_frames(frames).expect("pose task");
            let mut motion = gt.clone();
            let rest = skeleton.rest_translations();
            for f in (0..frames).filter(|&f| !known[f]) {
                for j in 0..joints {
                    motion.rotations[f * joints + j] = Quat::IDENTITY;
                    motion.translations[f * joints + j] = if j == 0 { Vec3::ZERO } else { rest[j] };
                }
            }
            Observation::Poses { motion, known }
        }
        Variant::Denoise(noise) => Observation::Noisy {
            motion: noise.apply(gt, &mut rng),
        },
        Variant::Lowerbody | Variant::Gap { .. } => {
            let visible = match variant {
                Variant::Lowerbody => corruption::lowerbody_visible(&skeleton, frames)?,
                Variant::Gap { frames: g } => corruption::gap_visible(joints, frames, g)?,
                _ => unreachable!(),
            };
            let noisy = corruption::position_noise(
                &positions(),
                corruption::OCCLUSION_POSITION_STD,
                &mut rng,
            );
            Observation::Positions {
                skeleton,
                fps: gt.fps,
                positions: hide(noisy, &visible),
                visible,
            }
        }
        Variant::Sparse => {
            let visible = corruption::sparse_visible(&skeleton, frames)?;
            Observation::Positions {
                skeleton,
                fps: gt.fps,
                positions: hide(positions(), &visible),
                visible,
            }
        }
        Variant::Video => {
            let camera = Camera::benchmark();
            let k = corruption::keypoints(&positions(), joints, &camera, &mut rng)?;
            Observation::Keypoints {
                skeleton,
                fps: gt.fps,
                points: k.points,
                confidence: k.confidence,
                camera,
            }
        }
    })
}

/// Unobserved entries are zeroed so that no method can read them.
fn hide(mut positions: Vec<Vec3>, visible: &[bool]) -> Vec<Vec3> {
    for (p, v) in positions.iter_mut().zip(visible) {
        if !v {
            *p = Vec3::ZERO;
        }
    }
    positions
}

/// Scores one prediction against the window's ground truth.
///
/// `lowest`: the lowest height each toe reaches in the window's clip (foot
/// contact is judged from it).
fn score(
    variant: Variant,
    gt: &Motion,
    pred: &Prediction,
    stats: Option<&PositionStats>,
    keep_dump: bool,
    lowest: &[f32],
) -> Result<WindowScore> {
    let s = &gt.skeleton;
    let joints = gt.joints();
    let frames = gt.frames();
    let gt_p = gt.global_positions();
    let gt_q = gt.global_rotations();
    let pred_q = pred.global_rotations();
    let pp = &pred.positions;
    let mut npss = Npss::new();
    let mut key_change = 0.0;
    let skating = |frames: Option<&[bool]>| -> Result<[Mean; 2]> {
        Ok([
            metrics::foot_skating_above(pp, &gt_p, s, frames, lowest)?,
            metrics::foot_skating_above(&gt_p, &gt_p, s, frames, lowest)?,
        ])
    };
    let rot = |f: &dyn Fn(&[Quat]) -> Result<Mean>| -> Result<Mean> {
        match &pred_q {
            Some(q) => f(q),
            None => Ok(Mean::EMPTY),
        }
    };
    let means: Vec<Mean> = match variant.task() {
        TaskKind::Transition | TaskKind::Keys => {
            let mask = variant.predicted_frames(frames).expect("pose task");
            let jmask = frame_joint_mask(&mask, &vec![true; joints]);
            // NPSS is a spectrum over time: over the predicted span for a
            // transition, over the whole window (keys included) for keys, whose
            // predicted frames are not contiguous.
            if let Some(q) = &pred_q {
                let span = (variant.task() == TaskKind::Transition).then_some(&mask[..]);
                npss.add(q, &gt_q, joints, span)?;
            }
            let l2q = rot(&|q| metrics::l2q(q, &gt_q, joints, Some(&mask)))?;
            let mpjpe = metrics::mpjpe(pp, &gt_p, joints, Some(&jmask))?;
            let [skate, skate_gt] = skating(Some(&mask))?;
            if variant.task() == TaskKind::Transition {
                let l2p = match stats {
                    Some(st) => metrics::l2p(pp, &gt_p, st, Some(&mask))?,
                    None => Mean::EMPTY,
                };
                vec![l2q, l2p, Mean::EMPTY, mpjpe, skate, skate_gt]
            } else {
                for f in (0..frames).filter(|&f| !mask[f]) {
                    for j in 0..joints {
                        let i = f * joints + j;
                        key_change = f64::max(key_change, (pp[i] - gt_p[i]).length() as f64 * MM);
                    }
                }
                vec![mpjpe, l2q, Mean::EMPTY, skate, skate_gt, Mean::EMPTY]
            }
        }
        TaskKind::Denoise => {
            let [skate, skate_gt] = skating(None)?;
            vec![
                metrics::mpjpe(pp, &gt_p, joints, None)?,
                metrics::accel_error(pp, &gt_p, joints)?,
                metrics::jitter(pp, joints)?,
                skate,
                skate_gt,
                rot(&|q| metrics::l2q(q, &gt_q, joints, None))?,
            ]
        }
        TaskKind::Occlusion => match variant {
            Variant::Lowerbody => {
                let legs = joint_set(s, &LEG_JOINTS)?;
                let mask = frame_joint_mask(&vec![true; frames], &legs);
                vec![
                    metrics::mpjpe(pp, &gt_p, joints, Some(&mask))?,
                    metrics::mpjpe(pp, &gt_p, joints, None)?,
                ]
            }
            Variant::Gap { frames: g } => {
                let gap = corruption::gap_frames(frames, g)?;
                let mask = frame_joint_mask(&gap, &vec![true; joints]);
                vec![
                    metrics::mpjpe(pp, &gt_p, joints, Some(&mask))?,
                    metrics::accel_error(pp, &gt_p, joints)?,
                ]
            }
            _ => unreachable!(),
        },
        TaskKind::Sparse => {
            let trackers = joint_set(s, &SPARSE_TRACKERS)?;
            let hidden: Vec<bool> = trackers.iter().map(|t| !t).collect();
            let mask = frame_joint_mask(&vec![true; frames], &hidden);
            let [skate, skate_gt] = skating(None)?;
            vec![
                metrics::mpjpe(pp, &gt_p, joints, None)?,
                metrics::mpjpe(pp, &gt_p, joints, Some(&mask))?,
                metrics::accel_error(pp, &gt_p, joints)?,
                skate,
                skate_gt,
            ]
        }
        TaskKind::Video => vec![
            metrics::mpjpe_root_relative(pp, &gt_p, s, None)?,
            metrics::pa_mpjpe(pp, &gt_p, joints, None)?,
            metrics::root_error(pp, &gt_p, s, None)?,
            metrics::accel_error(pp, &gt_p, joints)?,
        ],
    };
    let dump = keep_dump.then(|| {
        let pq = pred_q.clone().unwrap_or_else(|| {
            vec![Quat::from_xyzw(f32::NAN, f32::NAN, f32::NAN, f32::NAN); gt_q.len()]
        });
        (gt_p.clone(), gt_q.clone(), pp.clone(), pq)
    });
    Ok(WindowScore {
        means,
        npss,
        key_change,
        dump,
    })
}

/// Checks that a prediction has the window's shape and finite values.
fn check_prediction(method: &str, gt: &Motion, pred: &Prediction) -> Result<()> {
    let expected = gt.frames() * gt.joints();
    if pred.positions.len() != expected {
        return Err(EvalError::Invalid(format!(
            "method '{method}' returned {} positions, expected {expected}",
            pred.positions.len()
        )));
    }
    if pred.positions.iter().any(|p| !p.is_finite()) {
        return Err(EvalError::Invalid(format!(
            "method '{method}' returned non-finite positions"
        )));
    }
    Ok(())
}

/// Whether every joint of every frame of `gt` is at least 10 cm in front of
/// the `video` task's camera (windows where the subject walks past it are
/// left out and counted in [`TaskResult::skipped`]).
pub fn in_front_of_camera(gt: &Motion) -> bool {
    let camera = Camera::benchmark();
    gt.global_positions().iter().all(|p| camera.depth(*p) > 0.1)
}

/// Runs one method on one variant over the protocol's windows.
pub fn run(protocol: &Protocol, variant: Variant, method: &dyn Method) -> Result<TaskResult> {
    let task = variant.task();
    if !method.supports(task) {
        return Err(EvalError::Unsupported {
            method: method.name().to_string(),
            task: task.name().to_string(),
        });
    }
    let wins = windows(protocol.clips, variant, protocol.limit);
    if wins.is_empty() {
        return Err(EvalError::Invalid(format!(
            "no {}-frame window fits in any clip of {}",
            variant.window().0,
            protocol.split
        )));
    }
    // Each clip's lowest toe heights, the floor its contacts are judged from
    // (only for the clips that have windows and tasks that score skating).
    let skates = variant.metric_names().contains(&"foot_skating");
    let mut lowest: Vec<Vec<f32>> = vec![Vec::new(); protocol.clips.len()];
    if skates {
        let mut used: Vec<usize> = wins.iter().map(|w| w.clip).collect();
        used.dedup();
        let found: Vec<(usize, Vec<f32>)> = used
            .par_iter()
            .map(|&c| {
                let m = &protocol.clips[c].motion;
                Ok((
                    c,
                    metrics::lowest_toe_heights(&m.global_positions(), &m.skeleton)?,
                ))
            })
            .collect::<Result<_>>()?;
        for (c, h) in found {
            lowest[c] = h;
        }
    }
    let started = Instant::now();
    let done = AtomicUsize::new(0);
    let scored: Vec<Option<WindowScore>> = wins
        .par_iter()
        .enumerate()
        .map(|(i, &w)| {
            let gt = ground_truth(protocol.clips, w, variant)?;
            if variant == Variant::Video && !in_front_of_camera(&gt) {
                // The subject walks past the fixed camera: no 2D view of it exists.
                done.fetch_add(1, Ordering::Relaxed);
                return Ok(None);
            }
            let obs = observe(variant, &gt, protocol.seed, i)?;
            let pred = method.predict(task, &obs)?;
            check_prediction(method.name(), &gt, &pred)?;
            let s = score(
                variant,
                &gt,
                &pred,
                protocol.l2p_stats,
                protocol.keep_dump,
                &lowest[w.clip],
            )?;
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            if let Some(p) = protocol.progress {
                p(n, wins.len());
            }
            Ok(Some(s))
        })
        .collect::<Result<_>>()?;
    let skipped = scored.iter().filter(|s| s.is_none()).count();
    let scores: Vec<WindowScore> = scored.into_iter().flatten().collect();
    if scores.is_empty() {
        return Err(EvalError::Invalid(format!(
            "every one of the {skipped} windows has a joint behind the camera"
        )));
    }
    let seconds = started.elapsed().as_secs_f64();

    let names = variant.metric_names();
    let mut totals = vec![Mean::EMPTY; names.len()];
    let mut npss = Npss::new();
    let mut key_change = 0.0f64;
    for s in &scores {
        for (t, m) in totals.iter_mut().zip(&s.means) {
            *t += *m;
        }
        npss.merge(&s.npss);
        key_change = key_change.max(s.key_change);
    }
    let metrics = names
        .iter()
        .zip(&totals)
        .map(|(name, total)| {
            let v = match *name {
                "npss" => npss.value().unwrap_or(f64::NAN),
                "key_change" => key_change,
                _ => total.value_or_nan(),
            };
            (name.to_string(), v)
        })
        .collect();
    let dump = protocol.keep_dump.then(|| {
        let (frames, joints) = (wins[0].frames, protocol.clips[0].motion.joints());
        let mut d = Dump {
            windows: scores.len(),
            frames,
            joints,
            ..Dump::default()
        };
        for s in &scores {
            if let Some((gp, gq, pp, pq)) = &s.dump {
                d.gt_positions.extend_from_slice(gp);
                d.gt_rotations.extend_from_slice(gq);
                d.pred_positions.extend_from_slice(pp);
                d.pred_rotations.extend_from_slice(pq);
            }
        }
        d
    });
    Ok(TaskResult {
        task: task.name().to_string(),
        variant: variant.name(),
        split: protocol.split.clone(),
        method: method.name().to_string(),
        n_windows: scores.len(),
        skipped,
        metrics,
        seconds,
        dump,
    })
}

/// L2P statistics of a (training) split: windows of 50 frames every 20,
/// normalised at frame 9, global positions.
pub fn l2p_stats(clips: &[Clip]) -> Result<PositionStats> {
    let (frames, step, reference) = L2P_STATS_WINDOW;
    let wins = cut_windows(clips, frames, step, None);
    if wins.is_empty() {
        return Err(EvalError::Invalid(
            "no 50-frame window for the L2P statistics".into(),
        ));
    }
    let joints = clips[0].motion.joints();
    let parts: Vec<metrics::PositionStatsBuilder> = wins
        .par_chunks(256)
        .map(|chunk| {
            let mut b = metrics::PositionStatsBuilder::new(joints);
            for &w in chunk {
                let m = clips[w.clip].motion.slice(w.start, w.start + frames)?;
                let m = Normalisation::at(&m, reference)?.apply(&m);
                b.add(&m.global_positions())?;
            }
            Ok(b)
        })
        .collect::<Result<_>>()?;
    let mut all = metrics::PositionStatsBuilder::new(joints);
    for p in &parts {
        all.merge(p)?;
    }
    all.finish()
}
