//! [`Completer`]: a trained network ready to complete windows and whole
//! motions. Windows longer than the network's longest are completed in
//! overlapping windows, blended across the overlaps.

use std::path::Path;

use burn::prelude::*;
use glam::Vec3;
use phasemp_motion::keyed::warp_to_keys;
use phasemp_motion::rotation::{lerp, slerp};
use phasemp_motion::Motion;
use phasemp_pae::PhaseModel;

use crate::data::{host_batch, Sample};
use crate::error::{CompletionError, Result};
use crate::features::OUTPUT;
use crate::model::CompletionNet;
use crate::observed::{Observed, JOINTS};
use crate::predict::{batch_tensors, motion_from_pose, predicted_pose};
use crate::store::{self, ModelMeta};

/// Frames shared by consecutive windows of a long motion.
pub const OVERLAP: usize = 30;

pub struct Completer {
    net: CompletionNet,
    meta: ModelMeta,
    pae: Option<PhaseModel>,
    device: Device,
}

impl Completer {
    /// A network with its metadata; a phase network reads the embedded PAE.
    pub fn new(net: CompletionNet, meta: ModelMeta) -> Result<Completer> {
        let device = phasemp_pae::default_device();
        let pae = if meta.config.uses_phase() {
            Some(phasemp_pae::embedded::default_model()?)
        } else {
            None
        };
        Ok(Completer {
            net: net.to_device(&device),
            meta,
            pae,
            device,
        })
    }

    /// A model folder written by `phasemp train completion` (its `best/`).
    pub fn load(dir: &Path) -> Result<Completer> {
        let device = phasemp_pae::default_device();
        let dir = if dir.join("best").join(store::META_FILE).is_file() {
            dir.join("best")
        } else {
            dir.to_path_buf()
        };
        let (net, meta) = store::load_model(&dir, &device)?;
        Completer::new(net, meta)
    }

    pub fn from_bytes(meta_json: &str, weights: Vec<u8>, origin: &Path) -> Result<Completer> {
        let device = phasemp_pae::default_device();
        let meta = ModelMeta::from_json(meta_json, origin)?;
        let net = store::load_weights_bytes(&meta.config, weights, origin, &device)?;
        Completer::new(net, meta)
    }

    pub fn meta(&self) -> &ModelMeta {
        &self.meta
    }

    pub fn uses_phase(&self) -> bool {
        self.meta.config.uses_phase()
    }

    /// Longest window completed in one pass.
    pub fn max_frames(&self) -> usize {
        self.meta.config.max_frames
    }

    fn check(&self, obs: &Observed, max_frames: usize) -> Result<()> {
        obs.validate(max_frames)?;
        let fps = self.meta.config.fps;
        if (obs.motion.fps - fps).abs() > 1e-3 * fps {
            return Err(CompletionError::Observation(format!(
                "the motion runs at {} fps; the network completes {fps} fps motion (resample it first)",
                obs.motion.fps
            )));
        }
        if obs.frames() < MIN_PHASE_FRAMES && self.uses_phase() {
            return Err(CompletionError::Observation(format!(
                "the window has {} frames; the phase network needs at least {MIN_PHASE_FRAMES}",
                obs.frames()
            )));
        }
        Ok(())
    }

    /// Completes windows of at most [`Completer::max_frames`] frames (in one
    /// batch per length). Frames observed as whole exact poses come back bit
    /// for bit.
    pub fn complete_windows(&self, windows: &[Observed]) -> Result<Vec<Motion>> {
        for w in windows {
            self.check(w, self.max_frames())?;
        }
        let samples: Vec<Sample> = windows
            .iter()
            .map(|w| {
                Sample::new(
                    &w.motion,
                    w.clone(),
                    self.pae.as_ref(),
                    self.meta.config.observed_positions,
                )
            })
            .collect::<Result<_>>()?;
        let mut out: Vec<Option<Motion>> = vec![None; windows.len()];
        let mut lengths: Vec<usize> = windows.iter().map(|w| w.frames()).collect();
        lengths.sort_unstable();
        lengths.dedup();
        let normalise = |r: &mut [f32]| self.meta.stats.normalise(r);
        for len in lengths {
            let idx: Vec<usize> = (0..windows.len())
                .filter(|&i| windows[i].frames() == len)
                .collect();
            for chunk in idx.chunks(32) {
                let group: Vec<Sample> = chunk.iter().map(|&i| samples[i].clone()).collect();
                let b = host_batch(&group, &normalise);
                let (input, base) = batch_tensors(&b, &self.device);
                let pose: Vec<f32> = predicted_pose(&self.net, input, base)
                    .into_data()
                    .try_into_vec::<f32>()
                    .map_err(|e| CompletionError::Data(format!("network output: {e:?}")))?;
                for (k, &i) in chunk.iter().enumerate() {
                    let s = &samples[i];
                    let values = &pose[k * len * OUTPUT..(k + 1) * len * OUTPUT];
                    let heading_frame = motion_from_pose(values, &s.arrays.fill);
                    let mut m = s.arrays.heading.undo(&heading_frame);
                    m.fps = windows[i].motion.fps;
                    let exact = windows[i].exact_frames();
                    if !exact.is_empty() {
                        m = warp_to_keys(&m, &windows[i].motion, &exact);
                    }
                    out[i] = Some(m);
                }
            }
        }
        Ok(out
            .into_iter()
            .map(|m| m.expect("every window completed"))
            .collect())
    }

    /// Completes a motion of any length: one window when it fits, else
    /// overlapping windows of [`Completer::max_frames`] frames blended over
    /// [`OVERLAP`] frames.
    /// A motion shorter than the phase network's [`MIN_PHASE_FRAMES`] is
    /// completed with frames that observe nothing after its end, cut off again.
    pub fn complete(&self, obs: &Observed) -> Result<Motion> {
        if self.uses_phase() && obs.frames() > 0 && obs.frames() < MIN_PHASE_FRAMES {
            let frames = obs.frames();
            let out = self.complete(&padded(obs, MIN_PHASE_FRAMES - frames))?;
            return Ok(out.slice(0, frames)?);
        }
        self.check(obs, usize::MAX)?;
        let frames = obs.frames();
        let max = self.max_frames();
        if frames <= max {
            return Ok(self.complete_windows(std::slice::from_ref(obs))?.remove(0));
        }
        let hop = max - OVERLAP;
        let mut starts: Vec<usize> = (0..)
            .map(|i| i * hop)
            .take_while(|&s| s + max < frames)
            .collect();
        starts.push(frames - max);
        starts.dedup();
        let windows: Vec<Observed> = starts
            .iter()
            .map(|&s| sub_window(obs, s, s + max))
            .collect::<Result<_>>()?;
        // A window that observes nothing keeps the fill of the neighbours' completion: complete
        // only those with something observed, others fall back to the whole motion's fill.
        let usable: Vec<usize> = (0..windows.len())
            .filter(|&i| {
                windows[i].root_seen.iter().any(|&s| s)
                    && (windows[i].rotation_seen.iter().any(|&s| s)
                        || windows[i].position_seen.iter().any(|&s| s))
            })
            .collect();
        let done = self.complete_windows(
            &usable
                .iter()
                .map(|&i| windows[i].clone())
                .collect::<Vec<_>>(),
        )?;
        let fill = crate::fill::classical_fill(obs);
        let mut parts: Vec<Motion> = windows
            .iter()
            .enumerate()
            .map(|(i, _)| {
                fill.slice(starts[i], starts[i] + max)
                    .expect("inside the motion")
            })
            .collect();
        for (k, &i) in usable.iter().enumerate() {
            parts[i] = done[k].clone();
        }
        let mut out = fill.clone();
        let n = JOINTS;
        for f in 0..frames {
            // Windows covering f, with weights rising from each window's edges.
            let mut acc: Option<(glam::Vec3, Vec<glam::Quat>, f32)> = None;
            for (i, &s) in starts.iter().enumerate() {
                if f < s || f >= s + max {
                    continue;
                }
                let local = f - s;
                let edge = (local.min(max - 1 - local) + 1) as f32;
                let w = if (s == 0 && local < OVERLAP)
                    || (s + max == frames && max - 1 - local < OVERLAP)
                {
                    OVERLAP as f32
                } else {
                    edge.min(OVERLAP as f32)
                };
                let p = &parts[i];
                let t = p.translation(local, 0);
                let r: Vec<glam::Quat> = (0..n).map(|j| p.rotation(local, j)).collect();
                acc = Some(match acc {
                    None => (t, r, w),
                    Some((t0, r0, w0)) => {
                        let a = w / (w0 + w);
                        (
                            lerp(t0, t, a),
                            r0.iter().zip(&r).map(|(x, y)| slerp(*x, *y, a)).collect(),
                            w0 + w,
                        )
                    }
                });
            }
            if let Some((t, r, _)) = acc {
                out.translations[f * n] = t;
                out.rotations[f * n..(f + 1) * n].copy_from_slice(&r);
            }
        }
        let exact = obs.exact_frames();
        if !exact.is_empty() {
            out = warp_to_keys(&out, &obs.motion, &exact);
        }
        Ok(out)
    }
}

/// The fewest frames the phase network completes in one window (its PAE's).
pub const MIN_PHASE_FRAMES: usize = 64;

/// `obs` followed by `extra` frames that observe nothing (their poses, unread,
/// repeat the last frame's).
fn padded(obs: &Observed, extra: usize) -> Observed {
    let mut out = obs.clone();
    let last = obs.frames() - 1;
    let n = JOINTS;
    for _ in 0..extra {
        out.motion
            .translations
            .extend_from_within(last * n..(last + 1) * n);
        out.motion
            .rotations
            .extend_from_within(last * n..(last + 1) * n);
        out.rotation_seen.extend(std::iter::repeat_n(false, n));
        out.root_seen.push(false);
        out.noisy.push(false);
        out.positions.extend(std::iter::repeat_n(Vec3::ZERO, n));
        out.position_seen.extend(std::iter::repeat_n(false, n));
    }
    out
}

/// Frames `start..end` of an observation.
pub fn sub_window(obs: &Observed, start: usize, end: usize) -> Result<Observed> {
    Ok(Observed {
        motion: obs.motion.slice(start, end)?,
        rotation_seen: obs.rotation_seen[start * JOINTS..end * JOINTS].to_vec(),
        root_seen: obs.root_seen[start..end].to_vec(),
        noisy: obs.noisy[start..end].to_vec(),
        positions: obs.positions[start * JOINTS..end * JOINTS].to_vec(),
        position_seen: obs.position_seen[start * JOINTS..end * JOINTS].to_vec(),
    })
}

impl Completer {
    /// The network itself (fine-tuning starts from it).
    pub fn into_net(self) -> CompletionNet {
        self.net
    }
}
