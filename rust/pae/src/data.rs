//! Training and validation data: per clip the normalised, reflection-padded
//! joint velocities, and the windows drawn from them.
//!
//! Every frame of every clip is a window centre: each clip is padded by
//! [`PaeConfig::context`] frames at both ends exactly as phase extraction pads a
//! motion ([`crate::features::reflect_pad`]), so that training sees the same
//! inputs extraction will.

use burn::prelude::*;
use phasemp_motion::dataset::{Clip, FeatureStats, Labels};
use phasemp_motion::resample::resample;
use rand::Rng;
use rayon::prelude::*;

use crate::config::{NormStats, PaeConfig, TrainingConfig};
use crate::error::{PaeError, Result};
use crate::features::{check_finite, joint_velocities, reflect_pad, to_channel_major};

/// One clip's network input.
#[derive(Clone, Debug)]
pub struct ClipFeatures {
    pub name: String,
    pub labels: Option<Labels>,
    /// Frames of the clip (window centres).
    pub frames: usize,
    /// `[features * (frames + 2·context)]`, channel-major, normalised.
    padded: Vec<f32>,
}

impl ClipFeatures {
    fn padded_frames(&self, features: usize) -> usize {
        self.padded.len() / features
    }
}

/// A window: clip index and centre frame.
pub type WindowIndex = (usize, usize);

/// The clips of one split, ready to cut into windows.
#[derive(Clone, Debug)]
pub struct FeatureSet {
    pub clips: Vec<ClipFeatures>,
    /// Features per frame.
    pub features: usize,
    /// Padding frames on each side ([`PaeConfig::context`]).
    pub context: usize,
    /// Clips left out because they are shorter than [`PaeConfig::min_frames`].
    pub skipped: Vec<String>,
    /// `[clips + 1]`: first global frame of each clip.
    offsets: Vec<usize>,
}

/// Raw (unnormalised) velocities of one clip, `[frames * features]`.
pub struct RawClip {
    pub name: String,
    pub labels: Option<Labels>,
    pub velocities: Vec<f32>,
}

/// Joint velocities of clips, resampled to the config's frame rate first where
/// needed, in parallel.
pub fn clip_velocities(clips: &[Clip], config: &PaeConfig) -> Result<Vec<RawClip>> {
    clips
        .par_iter()
        .map(|c| {
            let velocities = if (c.motion.fps - config.fps).abs() > 1e-4 * config.fps {
                joint_velocities(&resample(&c.motion, config.fps)?)?
            } else {
                joint_velocities(&c.motion)?
            };
            Ok(RawClip {
                name: c.name.clone(),
                labels: c.labels.clone(),
                velocities,
            })
        })
        .collect()
}

/// Mean and standard deviation per feature over every frame of `clips`, with
/// the standard deviation floored at `min_std`.
pub fn compute_stats(clips: &[RawClip], features: usize, min_std: f64) -> Result<NormStats> {
    let mut acc = FeatureStats::new(features);
    for c in clips {
        for row in c.velocities.chunks_exact(features) {
            acc.push(row);
        }
    }
    if acc.count == 0 {
        return Err(PaeError::Data(
            "no frames to compute normalisation statistics from".into(),
        ));
    }
    Ok(NormStats {
        mean: acc.mean.iter().map(|m| *m as f32).collect(),
        std: acc.std(min_std).iter().map(|s| *s as f32).collect(),
    })
}

impl FeatureSet {
    /// Normalises and pads raw clips. Clips shorter than the config's minimum
    /// are left out (named in `skipped`).
    pub fn new(raw: Vec<RawClip>, stats: &NormStats, config: &PaeConfig) -> Result<FeatureSet> {
        stats.validate(config)?;
        let features = config.input_channels;
        let context = config.context();
        let mut clips = Vec::with_capacity(raw.len());
        let mut skipped = Vec::new();
        for mut r in raw {
            if r.velocities.len() % features != 0 {
                return Err(PaeError::ConfigMismatch(format!(
                    "clip {}: {} values are not a whole number of {features}-feature frames",
                    r.name,
                    r.velocities.len()
                )));
            }
            let frames = r.velocities.len() / features;
            if frames < config.min_frames() {
                skipped.push(r.name);
                continue;
            }
            check_finite(
                &r.velocities,
                features,
                &format!("velocity of clip {}", r.name),
            )?;
            stats.normalise(&mut r.velocities);
            let padded = to_channel_major(&reflect_pad(&r.velocities, features, context), features);
            clips.push(ClipFeatures {
                name: r.name,
                labels: r.labels,
                frames,
                padded,
            });
        }
        let mut offsets = Vec::with_capacity(clips.len() + 1);
        let mut total = 0;
        offsets.push(0);
        for c in &clips {
            total += c.frames;
            offsets.push(total);
        }
        Ok(FeatureSet {
            clips,
            features,
            context,
            skipped,
            offsets,
        })
    }

    /// Window centres over all clips.
    pub fn total_frames(&self) -> usize {
        *self.offsets.last().unwrap_or(&0)
    }

    /// `n` window centres drawn uniformly over all frames (with replacement).
    pub fn sample(&self, n: usize, rng: &mut impl Rng) -> Vec<WindowIndex> {
        let total = self.total_frames();
        if total == 0 {
            return Vec::new();
        }
        (0..n)
            .map(|_| {
                let g = rng.random_range(0..total);
                let clip = self.offsets.partition_point(|&o| o <= g) - 1;
                (clip, g - self.offsets[clip])
            })
            .collect()
    }

    /// Every `stride`-th frame of every clip, from frame 0, in clip order.
    pub fn strided(&self, stride: usize) -> Vec<WindowIndex> {
        let stride = stride.max(1);
        self.clips
            .iter()
            .enumerate()
            .flat_map(|(ci, c)| (0..c.frames).step_by(stride).map(move |t| (ci, t)))
            .collect()
    }

    /// The network input of windows.
    ///
    /// # Shapes
    /// output: `[windows.len(), features, 2·context + 1]`
    pub fn batch(&self, windows: &[WindowIndex], device: &Device) -> Tensor<3> {
        let len = 2 * self.context + 1;
        let mut data = Vec::with_capacity(windows.len() * self.features * len);
        for &(ci, centre) in windows {
            let clip = &self.clips[ci];
            let pf = clip.padded_frames(self.features);
            // Padded frame `centre + context` is the centre; the window starts `context` before.
            for ch in 0..self.features {
                let row = &clip.padded[ch * pf..(ch + 1) * pf];
                data.extend_from_slice(&row[centre..centre + len]);
            }
        }
        Tensor::from_data(
            TensorData::new(data, [windows.len(), self.features, len]),
            device,
        )
    }
}

/// Both splits and the training split's normalisation statistics.
#[derive(Clone, Debug)]
pub struct TrainingData {
    pub train: FeatureSet,
    pub val: FeatureSet,
    pub stats: NormStats,
}

impl TrainingData {
    /// Velocities of both splits, statistics from the training split.
    pub fn from_clips(
        train: &[Clip],
        val: &[Clip],
        config: &TrainingConfig,
    ) -> Result<TrainingData> {
        let train_raw = clip_velocities(train, &config.model)?;
        let val_raw = clip_velocities(val, &config.model)?;
        TrainingData::from_raw(train_raw, val_raw, config)
    }

    /// From raw velocities (`[frames * input_channels]` per clip; a clip of
    /// another width is a [`PaeError::ConfigMismatch`]).
    pub fn from_raw(
        train: Vec<RawClip>,
        val: Vec<RawClip>,
        config: &TrainingConfig,
    ) -> Result<TrainingData> {
        let stats = compute_stats(&train, config.model.input_channels, config.min_std)?;
        let train = FeatureSet::new(train, &stats, &config.model)?;
        let val = FeatureSet::new(val, &stats, &config.model)?;
        if train.total_frames() == 0 {
            return Err(PaeError::Data(
                "the training split has no clip long enough for a window".into(),
            ));
        }
        Ok(TrainingData { train, val, stats })
    }
}
