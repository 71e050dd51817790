//! Inference with a trained prior: sampling motion from `x_0` and a phase
//! track, reconstructing a clip through the encoder, and the posterior
//! latents of consecutive frame pairs (the stage-2 initialisation of the fit).
//!
//! Everything here takes and returns raw (unnormalised) states and phase
//! features; [`PriorModel`] normalises with the statistics saved beside the
//! weights. Rollouts run batched: many sequences of the same length at once.

use std::path::Path;

use burn::module::Module;
use burn::prelude::*;
use burn::tensor::activation::sigmoid;
use phasemp_pae::{advance_phase, ChannelPhase, PhaseTrack};
use rand::Rng;
use rand_distr::StandardNormal;

use crate::config::PriorConfig;
use crate::error::{PriorError, Result};
use crate::model::{gaussian_kl, Prior};
use crate::state::{States, CONTACTS, STATE_DIM};
use crate::stats::NormStats;
use crate::store::{self, ModelMeta};

/// A trained prior ready for inference (no autodiff).
#[derive(Clone, Debug)]
pub struct PriorModel {
    model: Prior,
    meta: ModelMeta,
    device: Device,
}

/// The frames of a rollout: states and contact probabilities.
#[derive(Clone, Debug)]
pub struct Rollout {
    pub states: States,
    /// `[frames * CONTACTS]`, probabilities (frame 0: NaN, it is given).
    pub contacts: Vec<f32>,
    /// `[frames]`: `KL(q ‖ p)` of each frame's latent, nats (reconstructions
    /// only; NaN for frame 0 and for samples).
    pub kl: Vec<f32>,
}

struct RunOutput {
    states: Vec<Vec<f32>>,
    contacts: Vec<Vec<f32>>,
    kl: Vec<Vec<f32>>,
}

enum Latents<'a> {
    /// `z_t = μ_p + temperature·σ_p·ε_t`, `noise[t − 1]` `[B * latent]`.
    Prior {
        noise: &'a [Vec<f32>],
        temperature: f32,
    },
    /// `z_t = μ_q(x̂_{t−1}, x_t, P_t)`, targets `[B * STATE_DIM]` per frame (normalised).
    Posterior { targets: &'a [Vec<f32>] },
}

impl PriorModel {
    pub fn new(model: Prior, meta: ModelMeta, device: &Device) -> Result<PriorModel> {
        meta.config.validate()?;
        meta.stats.validate(&meta.config)?;
        model.check_signature(&meta.config)?;
        let device = device.clone().without_autodiff();
        Ok(PriorModel {
            model: model.valid().to_device(&device),
            meta,
            device,
        })
    }

    /// Loads `dir/prior.json` and `dir/prior.bpk`.
    pub fn load(dir: &Path) -> Result<PriorModel> {
        let device = phasemp_pae::default_device();
        let (model, meta) = store::load_model(dir, &device)?;
        PriorModel::new(model, meta, &device)
    }

    /// From the metadata JSON and burnpack weights in memory.
    pub fn from_bytes(meta_json: &str, weights: Vec<u8>, origin: &Path) -> Result<PriorModel> {
        let device = phasemp_pae::default_device();
        let meta = ModelMeta::from_json(meta_json, origin)?;
        let model = store::load_weights_bytes(&meta.config, weights, origin, &device)?;
        PriorModel::new(model, meta, &device)
    }

    pub fn save(&self, dir: &Path) -> Result<()> {
        store::save_model(dir, &self.model, &self.meta)
    }

    pub fn config(&self) -> &PriorConfig {
        &self.meta.config
    }

    pub fn stats(&self) -> &NormStats {
        &self.meta.stats
    }

    pub fn meta(&self) -> &ModelMeta {
        &self.meta
    }

    pub fn module(&self) -> &Prior {
        &self.model
    }

    pub fn device(&self) -> &Device {
        &self.device
    }

    fn check_inputs(&self, states: &[f32], frames: usize, phase: &[f32]) -> Result<()> {
        let p = self.config().phase_features;
        if !states.len().is_multiple_of(STATE_DIM) {
            return Err(PriorError::Data(format!(
                "{} state values is not a whole number of {STATE_DIM}-value frames",
                states.len()
            )));
        }
        if phase.len() != frames * p {
            return Err(PriorError::ConfigMismatch(format!(
                "{} phase values for {frames} frames; this prior reads {p} per frame{}",
                phase.len(),
                if p == 0 {
                    " (the no-phase ablation: pass none)"
                } else {
                    ""
                }
            )));
        }
        if let Some(i) = states.iter().chain(phase).position(|v| !v.is_finite()) {
            return Err(PriorError::Data(format!(
                "non-finite input value at index {i}"
            )));
        }
        Ok(())
    }

    fn normalised_states(&self, raw: &[f32]) -> Vec<f32> {
        let mut v = raw.to_vec();
        for x in v.chunks_mut(STATE_DIM) {
            self.stats().normalise_state(x);
        }
        v
    }

    /// Per frame the batch's normalised phase, `[B * P]`, from per-sequence raw
    /// features `[frames * P]`.
    fn phase_by_frame(&self, phase: &[&[f32]], frames: usize) -> Vec<Vec<f32>> {
        let p = self.config().phase_features;
        (0..frames)
            .map(|t| {
                let mut v = Vec::with_capacity(phase.len() * p);
                for seq in phase {
                    let mut f = seq[t * p..(t + 1) * p].to_vec();
                    self.stats().normalise_phase(&mut f);
                    v.extend(f);
                }
                v
            })
            .collect()
    }

    fn tensor(&self, v: &[f32], rows: usize) -> Tensor<2> {
        let cols = v.len() / rows.max(1);
        Tensor::from_data(TensorData::new(v.to_vec(), [rows, cols]), &self.device)
    }

    fn read(t: Tensor<2>) -> Vec<f32> {
        t.into_data().try_into_vec().expect("f32 tensor")
    }

    /// The core loop: `x0` `[B * STATE_DIM]` normalised; returns per frame
    /// (0..frames) normalised states `[B * D]` and contact probabilities.
    fn run(
        &self,
        x0: Vec<f32>,
        b: usize,
        frames: usize,
        phase: &[Vec<f32>],
        latents: Latents,
    ) -> RunOutput {
        let (a, bb) = self.stats().delta_affine_tensors(&self.device);
        let uses_phase = self.config().uses_phase();
        let mut prev = self.tensor(&x0, b);
        let mut states = vec![x0];
        let mut contacts = vec![vec![f32::NAN; b * CONTACTS]];
        let mut kl = vec![vec![f32::NAN; b]];
        for t in 1..frames {
            let p = uses_phase.then(|| self.tensor(&phase[t], b));
            let z = match &latents {
                Latents::Prior { noise, temperature } => {
                    let (mp, lp) = self.model.prior_dist(prev.clone(), &p);
                    mp + lp.mul_scalar(0.5).exp()
                        * self.tensor(&noise[t - 1], b).mul_scalar(*temperature)
                }
                Latents::Posterior { targets } => {
                    let (mq, lq) = self.model.posterior(
                        prev.clone(),
                        self.tensor(&targets[t], b),
                        &p,
                        (&a, &bb),
                    );
                    let (mp, lp) = self.model.prior_dist(prev.clone(), &p);
                    kl.push(
                        gaussian_kl(mq.clone(), lq, mp, lp)
                            .into_data()
                            .try_into_vec()
                            .expect("f32 tensor"),
                    );
                    mq
                }
            };
            let step = self.model.decode(prev, z, &p, &a, &bb);
            contacts.push(Self::read(sigmoid(step.contact_logits)));
            states.push(Self::read(step.next.clone()));
            prev = step.next;
        }
        RunOutput {
            states,
            contacts,
            kl,
        }
    }

    fn finish(&self, out: RunOutput, b: usize) -> Vec<Rollout> {
        let RunOutput {
            states: per_frame,
            contacts,
            kl,
        } = out;
        let frames = per_frame.len();
        (0..b)
            .map(|i| {
                let mut values = Vec::with_capacity(frames * STATE_DIM);
                let mut c = Vec::with_capacity(frames * CONTACTS);
                for t in 0..frames {
                    let mut x = per_frame[t][i * STATE_DIM..(i + 1) * STATE_DIM].to_vec();
                    self.stats().denormalise_state(&mut x);
                    values.extend(x);
                    c.extend_from_slice(&contacts[t][i * CONTACTS..(i + 1) * CONTACTS]);
                }
                Rollout {
                    states: States {
                        fps: self.config().fps,
                        values,
                    },
                    contacts: c,
                    kl: (0..frames)
                        .map(|t| kl.get(t).map_or(f32::NAN, |k| k[i]))
                        .collect(),
                }
            })
            .collect()
    }

    /// Samples `frames` frames (the first is `x0`, a raw state) with latents
    /// drawn from the prior, `temperature` scaling their spread (1 = the
    /// prior itself, 0 = its means). `phase`: raw phase features of every
    /// frame, `[frames * P]` (empty for the no-phase ablation).
    pub fn sample(
        &self,
        x0: &[f32],
        phase: &[f32],
        frames: usize,
        temperature: f32,
        rng: &mut impl Rng,
    ) -> Result<Rollout> {
        if x0.len() != STATE_DIM || frames == 0 {
            return Err(PriorError::Data(format!(
                "x0 must be one {STATE_DIM}-value state and frames ≥ 1"
            )));
        }
        self.check_inputs(x0, frames, phase)?;
        let latent = self.config().latent;
        let noise: Vec<Vec<f32>> = (1..frames)
            .map(|_| (0..latent).map(|_| rng.sample(StandardNormal)).collect())
            .collect();
        let by_frame = self.phase_by_frame(&[phase], frames);
        let out = self.run(
            self.normalised_states(x0),
            1,
            frames,
            &by_frame,
            Latents::Prior {
                noise: &noise,
                temperature,
            },
        );
        Ok(self.finish(out, 1).remove(0))
    }

    /// Reconstructs clips through the encoder: from each clip's first frame,
    /// frame `t` is decoded from the model's own `x̂_{t−1}` with
    /// `z_t = μ_q(x̂_{t−1}, x_t, P_t)`. All clips must have the same length.
    pub fn reconstruct(&self, clips: &[&States], phase: &[&[f32]]) -> Result<Vec<Rollout>> {
        let b = clips.len();
        if b == 0 || phase.len() != b {
            return Err(PriorError::Data(
                "reconstruct needs one phase array per clip, and at least one clip".into(),
            ));
        }
        let frames = clips[0].frames();
        for (c, p) in clips.iter().zip(phase) {
            if c.frames() != frames {
                return Err(PriorError::Data(
                    "reconstruct needs clips of one length".into(),
                ));
            }
            self.check_inputs(&c.values, frames, p)?;
        }
        let normalised: Vec<Vec<f32>> = clips
            .iter()
            .map(|c| self.normalised_states(&c.values))
            .collect();
        let targets: Vec<Vec<f32>> = (0..frames)
            .map(|t| {
                normalised
                    .iter()
                    .flat_map(|n| n[t * STATE_DIM..(t + 1) * STATE_DIM].iter().copied())
                    .collect()
            })
            .collect();
        let by_frame = self.phase_by_frame(phase, frames);
        let out = self.run(
            targets[0].clone(),
            b,
            frames,
            &by_frame,
            Latents::Posterior { targets: &targets },
        );
        Ok(self.finish(out, b))
    }

    /// Posterior means `μ_q(x_{t−1}, x_t, P_t)` of consecutive ground-truth
    /// frame pairs: `[(frames − 1) * latent]` (stage 2 of the fit).
    pub fn posterior_latents(&self, states: &States, phase: &[f32]) -> Result<Vec<f32>> {
        let frames = states.frames();
        self.check_inputs(&states.values, frames, phase)?;
        if frames < 2 {
            return Err(PriorError::Data(
                "posterior latents need at least 2 frames".into(),
            ));
        }
        let x = self.normalised_states(&states.values);
        let n = frames - 1;
        let prev = self.tensor(&x[..n * STATE_DIM], n);
        let next = self.tensor(&x[STATE_DIM..], n);
        let p = self.config().uses_phase().then(|| {
            let by_frame = self.phase_by_frame(&[phase], frames);
            let flat: Vec<f32> = by_frame[1..].concat();
            self.tensor(&flat, n)
        });
        let (a, b) = self.stats().delta_affine_tensors(&self.device);
        Ok(Self::read(self.model.posterior(prev, next, &p, (&a, &b)).0))
    }
}

/// A phase track that starts at `start` (one [`ChannelPhase`] per channel)
/// and runs `frames` frames at `fps` by Eq. 10: the shift advances by
/// `f·Δt`, frequency, amplitude and offset stay.
pub fn advancing_track(start: &[ChannelPhase], frames: usize, fps: f32) -> PhaseTrack {
    let mut track = PhaseTrack::zeros(frames, start.len(), fps);
    let mut now: Vec<ChannelPhase> = start.to_vec();
    for t in 0..frames {
        for (c, p) in now.iter_mut().enumerate() {
            track.set(t, c, *p);
            p.shift = advance_phase(p.shift, p.frequency, 1.0 / fps);
        }
    }
    track
}

/// The raw phase features the prior reads, `[frames * 3·channels]`.
pub fn track_features(track: &PhaseTrack) -> Vec<f32> {
    (0..track.frames())
        .flat_map(|t| track.network_features(t))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::encode;
    use crate::synthetic::synthetic_motion;
    use rand::SeedableRng;

    /// Bitwise equality (NaN marks frames without a value).
    fn same(a: &Rollout, b: &Rollout) -> bool {
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        a.states == b.states && bits(&a.contacts) == bits(&b.contacts) && bits(&a.kl) == bits(&b.kl)
    }

    fn model(phase: bool) -> PriorModel {
        let c = PriorConfig::new()
            .with_hidden(32)
            .with_groups(4)
            .with_latent(8)
            .with_phase_features(if phase { 24 } else { 0 });
        let device = phasemp_pae::default_device();
        let stats = NormStats::identity(&c);
        PriorModel::new(c.init_seeded(&device, 5), ModelMeta::new(c, stats), &device).unwrap()
    }

    #[test]
    fn save_then_load_gives_identical_rollouts() {
        let m = model(true);
        let dir =
            std::env::temp_dir().join(format!("phasemp-prior-saveload-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        m.save(&dir).unwrap();
        let loaded = PriorModel::load(&dir).unwrap();
        assert_eq!(loaded.meta(), m.meta());
        let (states, _) = encode(&synthetic_motion(12, 1)).unwrap();
        let phase: Vec<f32> = (0..12 * 24).map(|i| (i as f32 * 0.1).sin()).collect();
        let x0 = states.frame(0).to_vec();
        let mut r1 = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let mut r2 = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        assert!(same(
            &m.sample(&x0, &phase, 12, 1.0, &mut r1).unwrap(),
            &loaded.sample(&x0, &phase, 12, 1.0, &mut r2).unwrap()
        ));
        assert!(same(
            &m.reconstruct(&[&states], &[&phase]).unwrap()[0],
            &loaded.reconstruct(&[&states], &[&phase]).unwrap()[0]
        ));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn rollouts_have_the_right_shapes_and_check_their_inputs() {
        for phase in [true, false] {
            let m = model(phase);
            let p = m.config().phase_features;
            let (states, _) = encode(&synthetic_motion(10, 2)).unwrap();
            let feats = vec![0.5f32; 10 * p];
            let r = m
                .reconstruct(&[&states, &states], &[&feats, &feats])
                .unwrap();
            assert_eq!(r.len(), 2);
            assert_eq!(r[0].states.frames(), 10);
            assert_eq!(r[0].states.frame(0), states.frame(0));
            assert!(same(&r[0], &r[1]));
            assert!(r[0].kl[1..].iter().all(|k| k.is_finite() && *k >= -1e-5));
            assert_eq!(r[0].contacts.len(), 10 * CONTACTS);
            let z = m.posterior_latents(&states, &feats).unwrap();
            assert_eq!(z.len(), 9 * 8);
            // Wrong phase length, NaN input.
            assert!(matches!(
                m.posterior_latents(&states, &vec![0.0; 10 * p + 1]),
                Err(PriorError::ConfigMismatch(_))
            ));
            let mut bad = states.clone();
            bad.values[7] = f32::NAN;
            assert!(matches!(
                m.reconstruct(&[&bad], &[&feats]),
                Err(PriorError::Data(_))
            ));
        }
    }

    #[test]
    fn an_advancing_track_turns_one_way_at_its_frequency() {
        let start = vec![
            ChannelPhase {
                shift: 0.9,
                frequency: 1.5,
                amplitude: 2.0,
                offset: 0.1,
            };
            3
        ];
        let track = advancing_track(&start, 31, 30.0);
        assert_eq!(track.frames(), 31);
        // One second at 1.5 Hz: 1.5 cycles → shift 0.9 + 0.5 = 0.4 (mod 1).
        assert!((track.get(30, 1).shift - 0.4).abs() < 1e-4);
        assert_eq!(track.get(30, 2).amplitude, 2.0);
        assert_eq!(track_features(&track).len(), 31 * 9);
    }
}
