//! Phase extraction for whole motions of any length (seed D.2).
//!
//! The joint velocities of the motion are normalised and padded at both ends
//! by reflection ([`crate::features::reflect_pad`]) by [`PaeConfig::context`]
//! frames (2 s at 30 fps: the seed pads 0.5 s for its "same"-padded network;
//! this one's unpadded encoder plus the FFT window need 2 s of input on each
//! side of a frame). The encoder runs once over the padded sequence (in chunks
//! that overlap by its receptive field, which changes nothing: it is
//! translation-equivariant), and each frame's `(s, f, A, b)` comes from the
//! `window` latent frames centred on it — the same numbers as one network pass
//! per frame over that frame's window ([`PhaseModel::phase_of_windows`]), at a
//! fraction of the cost.
//!
//! A motion at another frame rate is resampled to the model's, and the track
//! is sampled back at the motion's frames (phase the short way round).

use std::path::Path;

use burn::module::Module;
use burn::prelude::*;
use phasemp_motion::resample::resample;
use phasemp_motion::Motion;

use crate::config::{NormStats, PaeConfig};
use crate::error::{PaeError, Result};
use crate::features::{check_finite, joint_velocities, reflect_pad, to_channel_major};
use crate::model::{Pae, PeriodicParams};
use crate::smoothing::wrap_half;
use crate::store::{self, ModelMeta};
use crate::track::PhaseTrack;

/// Output frames per encoder chunk.
const CHUNK_FRAMES: usize = 2048;

/// The device inference runs on: flex (CPU) when that feature is on, else
/// burn's default device.
pub fn default_device() -> Device {
    #[cfg(feature = "flex")]
    {
        Device::flex()
    }
    #[cfg(not(feature = "flex"))]
    {
        Device::default()
    }
}

/// A trained PAE ready for phase extraction (inference mode, no autodiff).
#[derive(Clone, Debug)]
pub struct PhaseModel {
    model: Pae,
    meta: ModelMeta,
    device: Device,
}

impl PhaseModel {
    /// Wraps a (trained) module; it is put in inference mode on `device`.
    pub fn new(model: Pae, meta: ModelMeta, device: &Device) -> Result<PhaseModel> {
        meta.config.validate()?;
        meta.stats.validate(&meta.config)?;
        model.check_signature(&meta.config)?;
        let model = model.valid().to_device(&device.clone().without_autodiff());
        Ok(PhaseModel {
            model,
            meta,
            device: device.clone().without_autodiff(),
        })
    }

    /// Loads `dir/pae.json` and `dir/pae.bpk` onto [`default_device`].
    pub fn load(dir: &Path) -> Result<PhaseModel> {
        let device = default_device();
        let (model, meta) = store::load_model(dir, &device)?;
        PhaseModel::new(model, meta, &device)
    }

    /// From the metadata JSON and burnpack weights in memory.
    pub fn from_bytes(meta_json: &str, weights: Vec<u8>, origin: &Path) -> Result<PhaseModel> {
        let device = default_device();
        let meta = ModelMeta::from_json(meta_json, origin)?;
        let model = store::load_weights_bytes(&meta.config, weights, origin, &device)?;
        PhaseModel::new(model, meta, &device)
    }

    pub fn config(&self) -> &PaeConfig {
        &self.meta.config
    }

    pub fn stats(&self) -> &NormStats {
        &self.meta.stats
    }

    pub fn meta(&self) -> &ModelMeta {
        &self.meta
    }

    pub fn module(&self) -> &Pae {
        &self.model
    }

    pub fn device(&self) -> &Device {
        &self.device
    }

    /// Saves the model to `dir` (see [`store::save_model`]).
    pub fn save(&self, dir: &Path) -> Result<()> {
        store::save_model(dir, &self.model, &self.meta)
    }

    /// Shortest motion accepted at `fps`, frames.
    pub fn min_frames_at(&self, fps: f32) -> usize {
        let c = self.config();
        if (fps - c.fps).abs() <= 1e-4 * c.fps {
            c.min_frames()
        } else {
            (((c.min_frames() - 1) as f64 * fps as f64 / c.fps as f64) - 1e-6).ceil() as usize + 1
        }
    }

    /// Per-frame `(s, f, A, b)` of every latent channel of `motion`, at the
    /// motion's frame rate.
    ///
    /// Errors: [`PaeError::MotionTooShort`] below [`PhaseModel::min_frames_at`]
    /// (61 frames at 30 fps with the default config), [`PaeError::NonFinite`]
    /// for NaN or infinite velocities, [`PaeError::MissingJoint`].
    pub fn extract_phase(&self, motion: &Motion) -> Result<PhaseTrack> {
        let c = self.config();
        let min = self.min_frames_at(motion.fps);
        if motion.frames() < min {
            return Err(PaeError::MotionTooShort {
                frames: motion.frames(),
                fps: motion.fps,
                min,
                window: c.window,
            });
        }
        if (motion.fps - c.fps).abs() <= 1e-4 * c.fps {
            let v = joint_velocities(motion)?;
            return self.extract_from_velocities(&v);
        }
        let m = resample(motion, c.fps)?;
        let v = joint_velocities(&m)?;
        let track = self.extract_from_velocities(&v)?;
        Ok(resample_track(&track, motion.frames(), motion.fps))
    }

    /// Per-frame phase from raw (unnormalised) joint velocities at the model's
    /// frame rate, `[frames * input_channels]` (see [`crate::features`]).
    pub fn extract_from_velocities(&self, velocities: &[f32]) -> Result<PhaseTrack> {
        let c = self.config();
        let d = c.input_channels;
        if !velocities.len().is_multiple_of(d) {
            return Err(PaeError::ConfigMismatch(format!(
                "{} values are not a whole number of {d}-feature frames",
                velocities.len()
            )));
        }
        let frames = velocities.len() / d;
        if frames < c.min_frames() {
            return Err(PaeError::MotionTooShort {
                frames,
                fps: c.fps,
                min: c.min_frames(),
                window: c.window,
            });
        }
        check_finite(velocities, d, "joint velocity")?;
        let mut x = velocities.to_vec();
        self.stats().normalise(&mut x);
        let ctx = c.context();
        let padded = to_channel_major(&reflect_pad(&x, d, ctx), d); // [D, frames + 2ctx]
        let padded_frames = frames + 2 * ctx;
        let input =
            Tensor::<2>::from_data(TensorData::new(padded, [d, padded_frames]), &self.device);

        let mut track = PhaseTrack::zeros(frames, c.latent_channels, c.fps);
        let mut start = 0;
        while start < frames {
            let n = CHUNK_FRAMES.min(frames - start);
            // Output frames start..start+n need padded input start..start+n+2ctx.
            let chunk = input
                .clone()
                .slice(s![.., start..start + n + 2 * ctx])
                .unsqueeze_dim::<3>(0); // [1, D, n + 2ctx]
            let latent = self.model.encode(chunk); // [1, C, n + W − 1]
            let windows = latent_windows(latent, c.window); // [n, C, W]
            let p = self.model.periodic(windows);
            write_params(&mut track, start, &p)?;
            start += n;
        }
        Ok(track)
    }

    /// Reference: one network pass per window. `windows` are network inputs
    /// `[batch, input_channels, input_frames]` (normalised); returns each
    /// window's centre phase as a one-frame-per-window track.
    pub fn phase_of_windows(&self, windows: Tensor<3>) -> Result<PhaseTrack> {
        let [b, _, _] = windows.dims();
        let latent = self.model.encode(windows.to_device(&self.device)); // [B, C, W]
        let p = self.model.periodic(latent);
        let mut track = PhaseTrack::zeros(b, self.config().latent_channels, self.config().fps);
        write_params(&mut track, 0, &p)?;
        Ok(track)
    }
}

/// Sliding windows of a latent sequence.
///
/// # Shapes
/// * `latent`: `[1, channels, frames]`
/// * output: `[frames − window + 1, channels, window]`
fn latent_windows(latent: Tensor<3>, window: usize) -> Tensor<3> {
    let [_, c, l] = latent.dims();
    let n = l + 1 - window;
    let u: Tensor<4> = latent.unfold(2, window, 1); // [1, C, n, W]
    u.reshape([c, n, window]).swap_dims(0, 1) // [n, C, W]
}

fn read(t: Tensor<2>) -> Result<Vec<f32>> {
    t.into_data()
        .try_into_vec::<f32>()
        .map_err(|e| PaeError::Invalid(format!("reading a tensor: {e:?}")))
}

/// Copies `[n, C]` parameters into frames `start..start+n` of the track.
fn write_params(track: &mut PhaseTrack, start: usize, p: &PeriodicParams) -> Result<()> {
    let c = track.channels;
    let s = read(p.shift.clone())?;
    let n = s.len() / c;
    let r = start * c..(start + n) * c;
    for (dst, v) in track.shift[r.clone()].iter_mut().zip(&s) {
        *dst = v.rem_euclid(1.0);
    }
    track.frequency[r.clone()].copy_from_slice(&read(p.frequency.clone())?);
    track.amplitude[r.clone()].copy_from_slice(&read(p.amplitude.clone())?);
    track.offset[r].copy_from_slice(&read(p.offset.clone())?);
    Ok(())
}

/// Samples a track at `frames` frames of `fps` (linear interpolation; the
/// phase is interpolated the short way round the circle).
pub fn resample_track(track: &PhaseTrack, frames: usize, fps: f32) -> PhaseTrack {
    let c = track.channels;
    let n = track.frames();
    let mut out = PhaseTrack::zeros(frames, c, fps);
    if n == 0 {
        return out;
    }
    for i in 0..frames {
        let u = (i as f64 * track.fps as f64 / fps as f64).min((n - 1) as f64);
        let f0 = u.floor() as usize;
        let f1 = (f0 + 1).min(n - 1);
        let w = (u - f0 as f64) as f32;
        for ch in 0..c {
            let (a, b) = (track.get(f0, ch), track.get(f1, ch));
            let mut p = a;
            p.shift = (a.shift + w * wrap_half(b.shift - a.shift)).rem_euclid(1.0);
            p.frequency = a.frequency + w * (b.frequency - a.frequency);
            p.amplitude = a.amplitude + w * (b.amplitude - a.amplitude);
            p.offset = a.offset + w * (b.offset - a.offset);
            out.set(i, ch, p);
        }
    }
    out
}

/// [`PhaseModel::extract_phase`] as a free function.
pub fn extract_phase(model: &PhaseModel, motion: &Motion) -> Result<PhaseTrack> {
    model.extract_phase(motion)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::INPUT_FEATURES;
    use crate::synthetic::{sine_velocities, walking_motion};

    fn small_model(seed: u64) -> PhaseModel {
        let device = Device::flex();
        let config = PaeConfig::new();
        let mut stats = NormStats::identity(config.input_channels);
        stats.std.iter_mut().for_each(|s| *s = 0.7);
        PhaseModel::new(
            config.init_seeded(&device, seed),
            ModelMeta::new(config, stats),
            &device,
        )
        .unwrap()
    }

    #[test]
    fn whole_sequence_extraction_equals_one_pass_per_window() {
        let model = small_model(11);
        let c = model.config().clone();
        let frames = 150;
        let v = sine_velocities(frames, c.input_channels, 4);
        let track = model.extract_from_velocities(&v).unwrap();
        assert_eq!(track.frames(), frames);

        // Reference: normalise, pad, cut every frame's window, one pass each.
        let mut x = v.clone();
        model.stats().normalise(&mut x);
        let padded = reflect_pad(&x, c.input_channels, c.context());
        let len = c.input_frames();
        let mut data = Vec::with_capacity(frames * c.input_channels * len);
        for t in 0..frames {
            let rows = &padded[t * c.input_channels..(t + len) * c.input_channels];
            data.extend(to_channel_major(rows, c.input_channels));
        }
        let windows = Tensor::from_data(
            TensorData::new(data, [frames, c.input_channels, len]),
            model.device(),
        );
        let reference = model.phase_of_windows(windows).unwrap();
        for i in 0..frames * c.latent_channels {
            let tol = |r: f32| 1e-4 * r.abs().max(1.0);
            assert!(
                wrap_half(track.shift[i] - reference.shift[i]).abs() < 1e-4,
                "shift {i}"
            );
            assert!(
                (track.frequency[i] - reference.frequency[i]).abs() < tol(reference.frequency[i]),
                "frequency {i}"
            );
            assert!(
                (track.amplitude[i] - reference.amplitude[i]).abs() < tol(reference.amplitude[i]),
                "amplitude {i}"
            );
            assert!(
                (track.offset[i] - reference.offset[i]).abs() < tol(reference.offset[i]),
                "offset {i}"
            );
        }
        assert!(track.shift.iter().all(|s| (0.0..1.0).contains(s)));
        assert!(
            track.frequency.iter().all(|f| *f >= 0.0) && track.amplitude.iter().all(|a| *a >= 0.0)
        );
    }

    #[test]
    fn chunks_change_nothing() {
        // Longer than one encoder chunk: the chunk seams must not show.
        let model = small_model(2);
        let c = model.config().clone();
        let frames = CHUNK_FRAMES + 300;
        let v = sine_velocities(frames, c.input_channels, 9);
        let whole = model.extract_from_velocities(&v).unwrap();
        let tail = model
            .extract_from_velocities(&v[(CHUNK_FRAMES - 200) * c.input_channels..])
            .unwrap();
        // Frames far from both ends of `tail` see identical inputs in both runs.
        for t in 100..400 {
            for ch in 0..c.latent_channels {
                let a = whole.get(CHUNK_FRAMES - 200 + t, ch);
                let b = tail.get(t, ch);
                assert!((a.amplitude - b.amplitude).abs() < 1e-4 * a.amplitude.max(1.0));
                assert!(wrap_half(a.shift - b.shift).abs() < 1e-4);
            }
        }
    }

    #[test]
    fn motions_give_one_phase_per_frame_at_any_frame_rate() {
        let model = small_model(3);
        let m30 = walking_motion(90, 30.0, 1.0, 0.3);
        let t30 = model.extract_phase(&m30).unwrap();
        assert_eq!((t30.frames(), t30.channels, t30.fps), (90, 8, 30.0));
        let m60 = walking_motion(180, 60.0, 1.0, 0.3);
        let t60 = model.extract_phase(&m60).unwrap();
        assert_eq!((t60.frames(), t60.fps), (180, 60.0));
        // The same walk at twice the rate: every other frame matches.
        for t in 10..80 {
            let (a, b) = (t30.get(t, 0), t60.get(2 * t, 0));
            assert!(
                (a.amplitude - b.amplitude).abs() < 0.05 * a.amplitude.max(0.1),
                "frame {t}"
            );
        }
    }

    #[test]
    fn bad_input_gives_typed_errors() {
        let model = small_model(4);
        let c = model.config().clone();
        assert_eq!(c.min_frames(), 61);
        // Too short: 60 frames at 30 fps; the minimum is one window, 61 frames.
        match model.extract_phase(&walking_motion(60, 30.0, 1.0, 0.0)) {
            Err(PaeError::MotionTooShort {
                frames: 60,
                min: 61,
                ..
            }) => {}
            other => panic!("expected MotionTooShort, got {other:?}"),
        }
        assert!(model
            .extract_phase(&walking_motion(61, 30.0, 1.0, 0.0))
            .is_ok());
        // At 120 fps the minimum is the same two seconds.
        match model.extract_phase(&walking_motion(200, 120.0, 1.0, 0.0)) {
            Err(PaeError::MotionTooShort { min: 241, .. }) => {}
            other => panic!("expected MotionTooShort at 120 fps, got {other:?}"),
        }
        // NaN velocities.
        let mut v = sine_velocities(100, INPUT_FEATURES, 1);
        v[37 * INPUT_FEATURES + 5] = f32::NAN;
        match model.extract_from_velocities(&v) {
            Err(PaeError::NonFinite {
                frame: 37,
                feature: 5,
                ..
            }) => {}
            other => panic!("expected NonFinite, got {other:?}"),
        }
        // A motion with a NaN position (built without Motion::new's check).
        let mut m = walking_motion(100, 30.0, 1.0, 0.0);
        let j = m.joints();
        m.translations[40 * j] = glam::Vec3::NAN;
        assert!(matches!(
            model.extract_phase(&m),
            Err(PaeError::NonFinite { frame: 40, .. })
        ));
        // Wrong feature count.
        assert!(matches!(
            model.extract_from_velocities(&v[..v.len() - 1]),
            Err(PaeError::ConfigMismatch(_))
        ));
        // A skeleton without the PAE's joints.
        let mut m = walking_motion(100, 30.0, 1.0, 0.0);
        let mut s = (*m.skeleton).clone();
        s.joints[4].name = "Kopf".into();
        m.skeleton = std::sync::Arc::new(s);
        assert!(matches!(model.extract_phase(&m), Err(PaeError::MissingJoint(j)) if j == "Head"));
    }
}
