//! Training and validation windows from clips: each clip on the canonical
//! skeleton at 30 fps (mirrored copies too), windows cut at random starts
//! with a random playback speed (time warp), an observation drawn per window
//! ([`crate::masks`]), and the arrays the network reads and is scored on.

use phasemp_motion::dataset::Clip;
use phasemp_motion::mirror::mirrored;
use phasemp_motion::resample::resample;
use phasemp_motion::{retarget, Motion};
use phasemp_pae::PhaseModel;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::augment::Augmentation;
use crate::error::{CompletionError, Result};
use crate::features::{window_arrays, WindowArrays, OUTPUT};
use crate::masks::{observe, Family};
use crate::observed::{Observed, JOINTS};

/// Clips shorter than this are left out, frames (a window is drawn only from
/// a clip long enough for it).
pub const MIN_CLIP_FRAMES: usize = 67;

/// Clips of one split on the canonical skeleton at `fps`.
#[derive(Clone, Debug, Default)]
pub struct ClipSet {
    pub names: Vec<String>,
    pub motions: Vec<Motion>,
    /// Windows drawn from a second set beside these clips ([`ClipSet::with_replay`]).
    pub replay: Option<Box<Replay>>,
}

/// A second set of clips a share of the training windows comes from: the
/// data a network was first trained on, kept in the batches of a fine-tune
/// on a library so that what it knew is not forgotten.
#[derive(Clone, Debug)]
pub struct Replay {
    pub clips: ClipSet,
    /// Share of the windows drawn from `clips`, in `[0, 1)`.
    pub share: f32,
}

impl ClipSet {
    /// Every clip of at least [`MIN_CLIP_FRAMES`] frames (after retargeting
    /// and resampling), and with `mirror` its mirror image.
    pub fn from_clips(clips: &[Clip], fps: f32, mirror: bool) -> Result<ClipSet> {
        let prepared: Vec<Result<Option<(String, Motion, Option<Motion>)>>> = clips
            .par_iter()
            .map(|c| {
                let mut m = retarget::to_canonical(&c.motion)?;
                if (m.fps - fps).abs() > 1e-4 * fps {
                    m = resample(&m, fps)?;
                }
                if m.frames() < MIN_CLIP_FRAMES {
                    return Ok(None);
                }
                let mirrored = if mirror { Some(mirrored(&m)?) } else { None };
                Ok(Some((c.name.clone(), m, mirrored)))
            })
            .collect();
        let mut set = ClipSet::default();
        for p in prepared {
            if let Some((name, m, mirrored)) = p? {
                if let Some(mm) = mirrored {
                    set.names.push(format!("{name} (mirrored)"));
                    set.motions.push(mm);
                }
                set.names.push(name);
                set.motions.push(m);
            }
        }
        Ok(set)
    }

    /// These clips with a `share` of every batch's windows drawn from `replay`.
    pub fn with_replay(mut self, replay: ClipSet, share: f32) -> Result<ClipSet> {
        if !(0.0..1.0).contains(&share) {
            return Err(CompletionError::Invalid(format!(
                "the replay share must lie in [0, 1), got {share}"
            )));
        }
        if replay.is_empty() {
            return Err(CompletionError::Data(
                "the replay data has no clip long enough to train on".into(),
            ));
        }
        self.replay = Some(Box::new(Replay {
            clips: replay,
            share,
        }));
        Ok(self)
    }

    /// Frames of these clips (not counting the replay's).
    pub fn total_frames(&self) -> usize {
        self.motions.iter().map(|m| m.frames()).sum()
    }

    pub fn is_empty(&self) -> bool {
        self.motions.is_empty()
    }

    /// A random window of `frames` frames at a random speed in `[1/s, s]`
    /// (the clip is resampled), on the canonical skeleton at the clip's rate;
    /// from the replay's clips with its share of the draws.
    pub fn random_window(&self, frames: usize, max_speed: f32, rng: &mut impl Rng) -> Motion {
        if let Some(r) = &self.replay {
            if rng.random_bool(r.share as f64) {
                return r.clips.random_window(frames, max_speed, rng);
            }
        }
        loop {
            // Clips weighted by length.
            let total = self.total_frames();
            let mut pick = rng.random_range(0..total);
            let mut clip = 0;
            while pick >= self.motions[clip].frames() {
                pick -= self.motions[clip].frames();
                clip += 1;
            }
            let m = &self.motions[clip];
            let speed = if max_speed > 1.0 {
                (rng.random_range(-1.0..=1.0f32) * max_speed.ln()).exp()
            } else {
                1.0
            };
            let span = ((frames - 1) as f32 * speed).ceil() as usize + 2;
            if span > m.frames() {
                continue;
            }
            let start = rng.random_range(0..=m.frames() - span);
            let Ok(mut w) = m.slice(start, start + span) else {
                continue;
            };
            if speed != 1.0 {
                let fps = w.fps;
                w.fps = fps * speed;
                match resample(&w, fps) {
                    Ok(r) => w = r,
                    Err(_) => continue,
                }
            }
            if w.frames() < frames {
                continue;
            }
            if let Ok(w) = w.slice(0, frames) {
                return w;
            }
        }
    }
}

/// Is this val clip of dataset-1 (the part with the unseen style)?
pub fn is_dataset1(name: &str) -> bool {
    name.rsplit('/')
        .next()
        .unwrap_or(name)
        .starts_with("dataset-1")
}

/// One window for the network: its arrays, the clean motion in the same
/// heading frame (training target), and the observation.
#[derive(Clone, Debug)]
pub struct Sample {
    pub arrays: WindowArrays,
    /// The clean window in the heading frame of `arrays`.
    pub clean: Motion,
    pub observed: Observed,
}

impl Sample {
    /// `positions`: the network reads observed positions ([`crate::CompletionConfig::observed_positions`]).
    pub fn new(
        clean: &Motion,
        observed: Observed,
        pae: Option<&PhaseModel>,
        positions: bool,
    ) -> Result<Sample> {
        let arrays = window_arrays(&observed, pae, positions)?;
        let clean = arrays.heading.apply(clean);
        Ok(Sample {
            arrays,
            clean,
            observed,
        })
    }

    /// Loss weight per frame: 1 between the first and last frame whose root
    /// is observed, 0.25 outside (extrapolation) and at exact whole-pose keys
    /// (they come back as given).
    pub fn frame_weights(&self) -> Vec<f32> {
        let n = self.observed.frames();
        let first = self.observed.root_seen.iter().position(|&s| s).unwrap_or(0);
        let last = self
            .observed
            .root_seen
            .iter()
            .rposition(|&s| s)
            .unwrap_or(n - 1);
        let exact = self.observed.exact_frames();
        (0..n)
            .map(|f| {
                if f < first || f > last || exact.binary_search(&f).is_ok() {
                    0.25
                } else {
                    1.0
                }
            })
            .collect()
    }
}

/// Host arrays of a batch of same-length windows.
#[derive(Clone, Debug)]
pub struct HostBatch {
    pub batch: usize,
    pub frames: usize,
    /// `[batch * frames * input]`, normalised.
    pub input: Vec<f32>,
    /// `[batch * frames * OUTPUT]`.
    pub base: Vec<f32>,
    /// `[batch * frames * JOINTS * 3]` clean global positions, heading frame, metres.
    pub positions: Vec<f32>,
    /// `[batch * frames * OUTPUT]` clean pose values (Hips position, 6D).
    pub pose: Vec<f32>,
    /// `[batch * frames]`.
    pub weights: Vec<f32>,
}

/// Stacks samples (all of one length) into a batch; `normalise` is applied to each input row.
pub fn host_batch(samples: &[Sample], normalise: &dyn Fn(&mut [f32])) -> HostBatch {
    let frames = samples[0].arrays.frames;
    let width = samples[0].arrays.input.len() / frames;
    let mut b = HostBatch {
        batch: samples.len(),
        frames,
        input: Vec::with_capacity(samples.len() * frames * width),
        base: Vec::with_capacity(samples.len() * frames * OUTPUT),
        positions: Vec::with_capacity(samples.len() * frames * JOINTS * 3),
        pose: Vec::with_capacity(samples.len() * frames * OUTPUT),
        weights: Vec::with_capacity(samples.len() * frames),
    };
    for s in samples {
        let mut input = s.arrays.input.clone();
        for row in input.chunks_mut(width) {
            normalise(row);
        }
        b.input.extend(input);
        b.base.extend_from_slice(&s.arrays.base);
        b.positions
            .extend(s.clean.global_positions().iter().flat_map(|p| p.to_array()));
        b.pose.extend(crate::features::pose_values(&s.clean));
        b.weights.extend(s.frame_weights());
    }
    b
}

/// `count` training samples of `frames` frames, drawn in parallel from
/// `seed` (the same seed gives the same samples), each clean window changed
/// by `augmentation` first.
#[allow(clippy::too_many_arguments)]
pub fn random_samples(
    set: &ClipSet,
    count: usize,
    frames: usize,
    max_speed: f32,
    augmentation: &Augmentation,
    pae: Option<&PhaseModel>,
    positions: bool,
    seed: u64,
) -> Result<Vec<Sample>> {
    if set.is_empty() {
        return Err(CompletionError::Data(
            "no clip is long enough to train on".into(),
        ));
    }
    (0..count)
        .into_par_iter()
        .map(|i| {
            let mut rng =
                ChaCha8Rng::seed_from_u64(seed.wrapping_mul(0x9E37_79B9).wrapping_add(i as u64));
            let mut clean = set.random_window(frames, max_speed, &mut rng);
            augmentation.apply(&mut clean, &mut rng);
            let family = Family::draw(&mut rng, positions);
            let obs = observe(&clean, family, &mut rng);
            Sample::new(&clean, obs, pae, positions)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use phasemp_motion::retarget::canonical;

    #[test]
    fn a_replay_gives_its_share_of_the_windows() {
        let set = |x: f32| ClipSet {
            names: vec!["clip".into()],
            motions: vec![{
                let mut m = Motion::rest(canonical::skeleton(), 30.0, 80);
                let n = m.joints();
                for t in m.translations.iter_mut().step_by(n) {
                    t.x = x;
                }
                m
            }],
            replay: None,
        };
        let mixed = set(0.0).with_replay(set(5.0), 0.25).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let from_replay = (0..400)
            .filter(|_| mixed.random_window(70, 1.0, &mut rng).translations[0].x > 1.0)
            .count();
        assert!((70..=130).contains(&from_replay), "{from_replay} of 400");
        assert_eq!(mixed.total_frames(), 80);
        assert!(set(0.0).with_replay(set(5.0), 1.0).is_err());
        assert!(set(0.0).with_replay(ClipSet::default(), 0.2).is_err());
    }
}
