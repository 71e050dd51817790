//! Training data for the prior (seed C.2, "Data Processing"), from loaded clips:
//!
//! 1. map each clip onto the canonical skeleton and resample it to the model's
//!    frame rate;
//! 2. drop clips of 2 s or less;
//! 3. extract the phase of the whole clip with the PAE (whose own padding is
//!    2 s of reflected velocities — see `phasemp_pae::extract` for why not the
//!    seed's 0.5 s);
//! 4. compute the states ([`crate::state::encode`]) and contact labels;
//! 5. drop the first and last 10 % of the frames (low-dynamic starts and ends);
//! 6. normalise by the training split's statistics.
//!
//! Training reads subsequences of `sequence_frames + 1` consecutive frames.

use phasemp_motion::dataset::{Clip, FeatureStats};
use phasemp_motion::resample::resample;
use phasemp_motion::retarget;
use phasemp_motion::Motion;
use phasemp_pae::PhaseModel;
use rand::Rng;

use crate::config::{PriorConfig, TrainingConfig};
use crate::error::{PriorError, Result};
use crate::state::{contact_labels, encode, CONTACTS, STATE_DIM};
use crate::stats::{mean_std, NormStats, MIN_DELTA_STD, MIN_PHASE_STD, MIN_STATE_STD};

/// Clips this long or shorter are dropped, seconds.
pub const MIN_CLIP_SECONDS: f32 = 2.0;
/// Fraction of frames dropped at each end of a clip.
pub const TRIM_FRACTION: f32 = 0.1;

/// One clip's per-frame arrays (raw, then normalised in place).
#[derive(Clone, Debug)]
pub struct ClipArrays {
    pub name: String,
    pub frames: usize,
    /// `[frames * STATE_DIM]`
    pub states: Vec<f32>,
    /// `[frames * phase_features]` (empty without phase).
    pub phase: Vec<f32>,
    /// `[frames * CONTACTS]`, 0/1.
    pub contacts: Vec<f32>,
}

/// The arrays of one motion (canonical skeleton at `config.fps`): states,
/// phase features from `pae` (when the config reads phase), contacts. No
/// trimming.
pub fn motion_arrays(
    name: &str,
    motion: &Motion,
    config: &PriorConfig,
    pae: Option<&PhaseModel>,
) -> Result<ClipArrays> {
    let (states, _) = encode(motion)?;
    let contacts = contact_labels(motion)?;
    let frames = states.frames();
    let phase = if config.uses_phase() {
        let pae = pae.ok_or_else(|| {
            PriorError::Invalid("a phase-conditioned prior needs a PAE model".into())
        })?;
        let track = pae.extract_phase(motion)?;
        let features: Vec<f32> = (0..frames)
            .flat_map(|t| track.network_features(t))
            .collect();
        if features.len() != frames * config.phase_features {
            return Err(PriorError::ConfigMismatch(format!(
                "the PAE gives {} phase features per frame, the prior reads {}",
                features.len() / frames.max(1),
                config.phase_features
            )));
        }
        features
    } else {
        Vec::new()
    };
    Ok(ClipArrays {
        name: name.to_string(),
        frames,
        states: states.values,
        phase,
        contacts,
    })
}

impl ClipArrays {
    /// Frames `start..end`.
    pub fn slice(&self, start: usize, end: usize) -> ClipArrays {
        let p = self.phase.len() / self.frames.max(1);
        ClipArrays {
            name: self.name.clone(),
            frames: end - start,
            states: self.states[start * STATE_DIM..end * STATE_DIM].to_vec(),
            phase: self.phase[start * p..end * p].to_vec(),
            contacts: self.contacts[start * CONTACTS..end * CONTACTS].to_vec(),
        }
    }

    pub fn phase_features(&self) -> usize {
        self.phase.len() / self.frames.max(1)
    }
}

/// Steps 1–5 for one clip; `Ok(None)` when it is too short.
pub fn prepare_clip(
    clip: &Clip,
    config: &PriorConfig,
    pae: Option<&PhaseModel>,
) -> Result<Option<ClipArrays>> {
    match canonical_motion(clip, config)? {
        Some(motion) => trimmed_arrays(&clip.name, &motion, config, pae).map(Some),
        None => Ok(None),
    }
}

/// Step 1–2: the clip on the canonical skeleton at the model's frame rate;
/// `Ok(None)` when it is too short.
pub fn canonical_motion(clip: &Clip, config: &PriorConfig) -> Result<Option<Motion>> {
    let mut motion = retarget::to_canonical(&clip.motion)?;
    if (motion.fps - config.fps).abs() > 1e-4 * config.fps {
        motion = resample(&motion, config.fps)?;
    }
    if motion.duration() <= MIN_CLIP_SECONDS
        || motion.frames() as f32 <= MIN_CLIP_SECONDS * config.fps
    {
        return Ok(None);
    }
    Ok(Some(motion))
}

/// Steps 3–5 for a canonical motion.
fn trimmed_arrays(
    name: &str,
    motion: &Motion,
    config: &PriorConfig,
    pae: Option<&PhaseModel>,
) -> Result<ClipArrays> {
    let arrays = motion_arrays(name, motion, config, pae)?;
    let trim = (arrays.frames as f32 * TRIM_FRACTION).floor() as usize;
    Ok(arrays.slice(trim, arrays.frames - trim))
}

/// One split, normalised.
#[derive(Clone, Debug, Default)]
pub struct Split {
    pub clips: Vec<ClipArrays>,
    /// Clips dropped as too short.
    pub skipped: Vec<String>,
}

impl Split {
    pub fn total_frames(&self) -> usize {
        self.clips.iter().map(|c| c.frames).sum()
    }

    /// Every `(clip, start)` whose `frames` frames fit in the clip, every `stride`-th.
    pub fn starts(&self, frames: usize, stride: usize) -> Vec<(u32, u32)> {
        let mut out = Vec::new();
        for (i, c) in self.clips.iter().enumerate() {
            if c.frames >= frames {
                out.extend(
                    (0..=c.frames - frames)
                        .step_by(stride.max(1))
                        .map(|s| (i as u32, s as u32)),
                );
            }
        }
        out
    }

    /// Host arrays of a batch of subsequences of `frames` frames: per frame
    /// (outer `Vec`) the batch's states `[B * STATE_DIM]`, phase `[B * P]` and
    /// contacts `[B * CONTACTS]`.
    pub fn batch(&self, starts: &[(u32, u32)], frames: usize) -> HostBatch {
        let p = self.clips.first().map_or(0, |c| c.phase_features());
        let mut b = HostBatch {
            batch: starts.len(),
            phase_features: p,
            states: vec![Vec::with_capacity(starts.len() * STATE_DIM); frames],
            phase: vec![Vec::with_capacity(starts.len() * p); frames],
            contacts: vec![Vec::with_capacity(starts.len() * CONTACTS); frames],
        };
        for &(clip, start) in starts {
            let c = &self.clips[clip as usize];
            for t in 0..frames {
                let f = start as usize + t;
                b.states[t].extend_from_slice(&c.states[f * STATE_DIM..(f + 1) * STATE_DIM]);
                b.phase[t].extend_from_slice(&c.phase[f * p..(f + 1) * p]);
                b.contacts[t].extend_from_slice(&c.contacts[f * CONTACTS..(f + 1) * CONTACTS]);
            }
        }
        b
    }
}

/// A batch on the host, frame-major (see [`Split::batch`]).
#[derive(Clone, Debug)]
pub struct HostBatch {
    pub batch: usize,
    pub phase_features: usize,
    pub states: Vec<Vec<f32>>,
    pub phase: Vec<Vec<f32>>,
    pub contacts: Vec<Vec<f32>>,
}

/// Statistics of the training split (raw arrays).
pub fn compute_stats(clips: &[ClipArrays], config: &PriorConfig) -> NormStats {
    let mut state = FeatureStats::new(STATE_DIM);
    let mut delta = FeatureStats::new(STATE_DIM);
    let mut phase = FeatureStats::new(config.phase_features);
    let mut d = vec![0.0f32; STATE_DIM];
    for c in clips {
        for t in 0..c.frames {
            let x = &c.states[t * STATE_DIM..(t + 1) * STATE_DIM];
            state.push(x);
            if t > 0 {
                let prev = &c.states[(t - 1) * STATE_DIM..t * STATE_DIM];
                for i in 0..STATE_DIM {
                    d[i] = x[i] - prev[i];
                }
                delta.push(&d);
            }
            if config.uses_phase() {
                let p = config.phase_features;
                phase.push(&c.phase[t * p..(t + 1) * p]);
            }
        }
    }
    let (state_mean, state_std) = mean_std(&state, MIN_STATE_STD);
    let (delta_mean, delta_std) = mean_std(&delta, MIN_DELTA_STD);
    let (phase_mean, phase_std) = mean_std(&phase, MIN_PHASE_STD);
    NormStats {
        state_mean,
        state_std,
        delta_mean,
        delta_std,
        phase_mean,
        phase_std,
    }
}

/// Normalises a clip's states and phase in place.
pub fn normalise(c: &mut ClipArrays, stats: &NormStats) {
    for x in c.states.chunks_mut(STATE_DIM) {
        stats.normalise_state(x);
    }
    let p = stats.phase_mean.len();
    if p > 0 {
        for v in c.phase.chunks_mut(p) {
            stats.normalise_phase(v);
        }
    }
}

/// Both splits, normalised by the training split's statistics.
#[derive(Clone, Debug)]
pub struct TrainingData {
    pub train: Split,
    pub val: Split,
    pub stats: NormStats,
}

impl TrainingData {
    /// Steps 1–6 for both splits. `progress(done, total)` after each clip.
    pub fn from_clips(
        train: &[Clip],
        val: &[Clip],
        config: &TrainingConfig,
        pae: Option<&PhaseModel>,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<TrainingData> {
        let total = train.len() + val.len();
        let mut done = 0;
        let mut prepare = |clips: &[Clip]| -> Result<Split> {
            let mut split = Split::default();
            for clip in clips {
                match canonical_motion(clip, &config.model)? {
                    Some(motion) => {
                        let arrays = trimmed_arrays(&clip.name, &motion, &config.model, pae)?;
                        split.clips.push(arrays);
                    }
                    None => split.skipped.push(clip.name.clone()),
                }
                done += 1;
                progress(done, total);
            }
            Ok(split)
        };
        let mut train = prepare(train)?;
        let mut val = prepare(val)?;
        if train.total_frames() == 0 {
            return Err(PriorError::Data(
                "no training clip is longer than 2 s".into(),
            ));
        }
        let stats = compute_stats(&train.clips, &config.model);
        for c in train.clips.iter_mut().chain(val.clips.iter_mut()) {
            normalise(c, &stats);
        }
        Ok(TrainingData { train, val, stats })
    }

    /// From already prepared, raw clip arrays (tests, synthetic data).
    pub fn from_arrays(
        train: Vec<ClipArrays>,
        val: Vec<ClipArrays>,
        config: &PriorConfig,
    ) -> TrainingData {
        let stats = compute_stats(&train, config);
        let mut train = Split {
            clips: train,
            skipped: vec![],
        };
        let mut val = Split {
            clips: val,
            skipped: vec![],
        };
        for c in train.clips.iter_mut().chain(val.clips.iter_mut()) {
            normalise(c, &stats);
        }
        TrainingData { train, val, stats }
    }
}

/// `n` starts drawn uniformly from `starts`.
pub fn sample_starts(starts: &[(u32, u32)], n: usize, rng: &mut impl Rng) -> Vec<(u32, u32)> {
    (0..n)
        .map(|_| starts[rng.random_range(0..starts.len())])
        .collect()
}
