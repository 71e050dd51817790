//! Training (seed C.2, "Training Strategy"): 10-frame subsequences, the loss
//! `reconstruction + β·KL(q ‖ p) + w_c·contact BCE`, averaged over the
//! predicted frames, with
//! * KL annealing (β rises linearly over the first epochs);
//! * scheduled sampling in three stages: the ground-truth previous state,
//!   then a rising chance of the model's own previous prediction, then
//!   predictions only. The fed-back predictions are *detached* (no gradient
//!   through the loop): in a first full run with gradients through the loop,
//!   the ω₀ = 60 sine layers made them explode as soon as predictions were fed
//!   back — within one epoch the one-step validation error doubled (0.032 →
//!   0.066) and the closed-loop one nearly tripled (0.21 → 0.58);
//! * optionally (`input_noise`), Gaussian noise on every previous state the
//!   model reads, the target unchanged (noise injection against the drift of
//!   autoregressive rollouts);
//! * AdamW with warm-up + cosine, gradient-norm clipping;
//! * validation after every epoch on `val` (own predictions, posterior means);
//!   the best epoch by `reconstruction + β·KL` is kept.
//!
//! `checkpoint_dir` holds `checkpoint/{model.bpk, optim.bpk, state.json}`
//! (written after every epoch, so an interrupted run resumes where it
//! stopped) and `best/{prior.bpk, prior.json}`.
//!
//! The parts: `loss` (one batch's loss, [`sequence_loss`]), `validation`
//! (the val figures, [`evaluate`]); here the loop, the checkpoints and the
//! reports.

mod loss;
mod validation;

use std::path::{Path, PathBuf};
use std::time::Instant;

use burn::grad_clipping::GradientClippingConfig;
use burn::optim::{AdamWConfig, GradientsParams};
use burn::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::config::TrainingConfig;
use crate::data::{sample_starts, TrainingData};
use crate::error::{PriorError, Result};
use crate::stats::NormStats;
use crate::store::{self, write_atomic, ModelMeta};
use loss::scalar;

pub use loss::{sequence_loss, SequenceLoss};
pub use validation::{evaluate, EvalStats};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpochReport {
    pub epoch: usize,
    pub train_loss: f64,
    pub train_recon: f64,
    pub train_kl: f64,
    pub sampling_probability: f64,
    pub kl_weight: f64,
    pub val: EvalStats,
    pub best: bool,
    pub seconds: f64,
}

#[derive(Clone, Debug)]
pub enum Progress {
    Start {
        epoch: usize,
        epochs: usize,
        steps_per_epoch: usize,
        resumed: bool,
    },
    Step {
        epoch: usize,
        step: usize,
        steps: usize,
        loss: f64,
        learning_rate: f64,
    },
    Epoch(EpochReport),
}

#[derive(Clone, Debug)]
pub struct TrainingReport {
    pub history: Vec<EpochReport>,
    pub best_epoch: usize,
    pub best_val: EvalStats,
    pub best_dir: PathBuf,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
struct CheckpointState {
    config: TrainingConfig,
    stats: NormStats,
    epochs_done: usize,
    history: Vec<EpochReport>,
}

/// The device training runs on: the PAE's default device with autodiff.
pub fn training_device() -> Device {
    phasemp_pae::default_device().autodiff()
}

fn epoch_rng(seed: u64, epoch: usize) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed ^ ((epoch as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15)))
}

struct Paths {
    checkpoint: PathBuf,
    model: PathBuf,
    optim: PathBuf,
    state: PathBuf,
    best: PathBuf,
}

impl Paths {
    fn new(dir: &Path) -> Paths {
        let checkpoint = dir.join("checkpoint");
        Paths {
            model: checkpoint.join("model.bpk"),
            optim: checkpoint.join("optim.bpk"),
            state: checkpoint.join("state.json"),
            best: dir.join("best"),
            checkpoint,
        }
    }
}

/// Trains on `data.train`, validating on `data.val` after every epoch; at most
/// `max_epochs` epochs in this call (resume goes on from the checkpoint).
///
/// `resume`: continue from `checkpoint_dir/checkpoint` when it exists (its
/// config must equal `config` but for `epochs`, and its statistics `data.stats`).
pub fn train(
    config: &TrainingConfig,
    data: &TrainingData,
    progress: &mut dyn FnMut(&Progress),
    checkpoint_dir: &Path,
    resume: bool,
    max_epochs: usize,
) -> Result<TrainingReport> {
    config.validate()?;
    data.stats.validate(&config.model)?;
    let frames = config.sequence_frames + 1;
    let train_starts = data.train.starts(frames, 1);
    if train_starts.is_empty() {
        return Err(PriorError::Data(format!(
            "no training clip has {frames} frames"
        )));
    }
    let val_starts = data.val.starts(frames, config.val_stride);
    let device = training_device();
    let paths = Paths::new(checkpoint_dir);
    std::fs::create_dir_all(&paths.checkpoint).map_err(|e| PriorError::io(&paths.checkpoint, e))?;
    let optim_config = AdamWConfig::new()
        .with_weight_decay(config.weight_decay)
        .with_grad_clipping(Some(GradientClippingConfig::Norm(config.grad_clip)));

    let resumed = resume && paths.state.exists();
    let (mut model, mut optim, mut state) = if resumed {
        let text =
            std::fs::read_to_string(&paths.state).map_err(|e| PriorError::io(&paths.state, e))?;
        let state: CheckpointState =
            serde_json::from_str(&text).map_err(|e| PriorError::json(&paths.state, e))?;
        let mut stored = state.config.clone();
        stored.epochs = config.epochs;
        if &stored != config {
            return Err(PriorError::ConfigMismatch(format!(
                "{}: the checkpoint was made with another training config",
                paths.state.display()
            )));
        }
        if state.stats != data.stats {
            return Err(PriorError::ConfigMismatch(format!(
                "{}: the checkpoint was made with other normalisation statistics (other data)",
                paths.state.display()
            )));
        }
        let model = store::load_weights(&config.model, &paths.model, &device)?;
        let optim = optim_config
            .init()
            .load(&paths.optim)
            .map_err(|e| PriorError::record(&paths.optim, e))?;
        (model, optim, state)
    } else {
        let state = CheckpointState {
            config: config.clone(),
            stats: data.stats.clone(),
            epochs_done: 0,
            history: Vec::new(),
        };
        (
            config.model.init_seeded(&device, config.seed),
            optim_config.init(),
            state,
        )
    };
    state.config = config.clone();

    let (a, b) = data.stats.delta_affine_tensors(&device);
    let steps = config.steps_per_epoch();
    let total_steps = steps * config.epochs;
    progress(&Progress::Start {
        epoch: state.epochs_done,
        epochs: config.epochs,
        steps_per_epoch: steps,
        resumed,
    });
    let last = config
        .epochs
        .min(state.epochs_done.saturating_add(max_epochs));
    for epoch in state.epochs_done..last {
        let started = Instant::now();
        let mut rng = epoch_rng(config.seed, epoch);
        let starts = sample_starts(&train_starts, config.sequences_per_epoch, &mut rng);
        let p_own = config.sampling_probability(epoch);
        let beta = config.kl_weight_at(epoch);
        let (mut loss_sum, mut recon_sum, mut kl_sum) = (0.0, 0.0, 0.0);
        for (step, chunk) in starts.chunks(config.batch_size).enumerate() {
            let batch = data.train.batch(chunk, frames);
            let own: Vec<bool> = (0..config.sequence_frames)
                .map(|_| rng.random::<f64>() < p_own)
                .collect();
            let noise: Vec<Vec<f32>> = (0..config.sequence_frames)
                .map(|_| {
                    (0..chunk.len() * config.model.latent)
                        .map(|_| rng.sample(StandardNormal))
                        .collect()
                })
                .collect();
            let input_noise: Option<Vec<Vec<f32>>> = (config.input_noise > 0.0).then(|| {
                (0..config.sequence_frames)
                    .map(|_| {
                        (0..chunk.len() * config.model.state_dim)
                            .map(|_| config.input_noise * rng.sample::<f32, _>(StandardNormal))
                            .collect()
                    })
                    .collect()
            });
            let l = sequence_loss(
                &model,
                &batch,
                (&a, &b),
                &own,
                Some(&noise),
                input_noise.as_deref(),
                &device,
            );
            let loss = l.recon.clone()
                + l.kl.clone().mul_scalar(beta)
                + l.contact.mul_scalar(config.contact_weight);
            let value = scalar(loss.clone());
            if !value.is_finite() {
                return Err(PriorError::Data(format!(
                    "the training loss became {value} at epoch {epoch}, step {step}"
                )));
            }
            recon_sum += scalar(l.recon);
            kl_sum += scalar(l.kl);
            let grads = GradientsParams::from_grads(loss.backward(), &model);
            let lr = config.learning_rate_at(epoch * steps + step, total_steps);
            model = optim.step(lr, model, grads);
            loss_sum += value;
            progress(&Progress::Step {
                epoch,
                step,
                steps,
                loss: value,
                learning_rate: lr,
            });
        }
        let val = if val_starts.is_empty() {
            EvalStats {
                recon: recon_sum / steps as f64,
                recon_teacher: f64::NAN,
                kl: kl_sum / steps as f64,
                contact_accuracy: f64::NAN,
                sequences: 0,
            }
        } else {
            evaluate(
                &model,
                &data.val,
                &val_starts,
                config.sequence_frames,
                &data.stats,
                &device,
            )?
        };
        let score = val.score(config.kl_weight);
        let best_before = state
            .history
            .iter()
            .filter(|h| h.best)
            .map(|h| h.val.score(config.kl_weight))
            .next_back();
        let best = score.is_finite() && best_before.is_none_or(|b| score < b);
        if best {
            store::save_model(
                &paths.best,
                &model,
                &ModelMeta::new(config.model.clone(), data.stats.clone()),
            )?;
        }
        store::save_weights(&paths.model, &model)?;
        let optim_tmp = paths.optim.with_extension("tmp");
        optim
            .save(&optim_tmp)
            .map_err(|e| PriorError::record(&optim_tmp, e))?;
        std::fs::rename(&optim_tmp, &paths.optim).map_err(|e| PriorError::io(&paths.optim, e))?;
        let report = EpochReport {
            epoch,
            train_loss: loss_sum / steps as f64,
            train_recon: recon_sum / steps as f64,
            train_kl: kl_sum / steps as f64,
            sampling_probability: p_own,
            kl_weight: beta,
            val,
            best,
            seconds: started.elapsed().as_secs_f64(),
        };
        state.epochs_done = epoch + 1;
        state.history.push(report.clone());
        let json = serde_json::to_string_pretty(&state).expect("checkpoint state serialises");
        write_atomic(&paths.state, json.as_bytes())?;
        progress(&Progress::Epoch(report));
    }
    let (best_epoch, best_val) = state
        .history
        .iter()
        .filter(|h| h.best)
        .map(|h| (h.epoch, h.val))
        .next_back()
        .ok_or_else(|| PriorError::Data("no epoch was trained".into()))?;
    Ok(TrainingReport {
        history: state.history,
        best_epoch,
        best_val,
        best_dir: paths.best,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::PriorConfig;
    use crate::model::Prior;
    use crate::state::STATE_DIM;
    use crate::synthetic::synthetic_arrays;

    fn tiny(phase: bool) -> TrainingConfig {
        let model = PriorConfig::new()
            .with_hidden(32)
            .with_groups(4)
            .with_latent(8)
            .with_phase_features(if phase { 24 } else { 0 });
        let mut c = TrainingConfig::new(model);
        c.epochs = 2;
        c.sequences_per_epoch = 32;
        c.batch_size = 16;
        c.sequence_frames = 4;
        c.warmup_steps = 1;
        c.teacher_epochs = 1;
        c.mixed_epochs = 0;
        c.val_stride = 7;
        c
    }

    fn tiny_data(config: &TrainingConfig) -> TrainingData {
        let p = config.model.phase_features;
        TrainingData::from_arrays(
            vec![synthetic_arrays(60, p, 1), synthetic_arrays(50, p, 2)],
            vec![synthetic_arrays(40, p, 3)],
            &config.model,
        )
    }

    #[test]
    fn training_steps_lower_the_loss_on_a_fixed_batch() {
        let config = tiny(true);
        let data = tiny_data(&config);
        let device = training_device();
        let mut model = config.model.init_seeded(&device, 0);
        let (a, b) = data.stats.delta_affine_tensors(&device);
        let starts = data.train.starts(5, 3);
        let batch = data.train.batch(&starts[..8], 5);
        let own = vec![false; 4];
        let mut optim = AdamWConfig::new().init();
        let loss_of = |m: &Prior| {
            let l = sequence_loss(m, &batch, (&a, &b), &own, None, None, &device);
            l.recon + l.kl.mul_scalar(1e-3) + l.contact.mul_scalar(0.02)
        };
        let first = scalar(loss_of(&model));
        for _ in 0..15 {
            let loss = loss_of(&model);
            let grads = GradientsParams::from_grads(loss.backward(), &model);
            model = optim.step(1e-3, model, grads);
        }
        let after = scalar(loss_of(&model));
        assert!(after < 0.7 * first, "loss {first} → {after}");
    }

    #[test]
    fn input_noise_perturbs_what_the_model_reads_and_training_still_runs() {
        let mut config = tiny(true);
        let data = tiny_data(&config);
        let device = training_device();
        let model = config.model.init_seeded(&device, 0);
        let (a, b) = data.stats.delta_affine_tensors(&device);
        let starts = data.train.starts(5, 3);
        let batch = data.train.batch(&starts[..8], 5);
        let own = vec![false; 4];
        let recon = |noise: Option<&[Vec<f32>]>| {
            scalar(sequence_loss(&model, &batch, (&a, &b), &own, None, noise, &device).recon)
        };
        let zeros = vec![vec![0.0f32; 8 * STATE_DIM]; 4];
        let ones = vec![vec![0.5f32; 8 * STATE_DIM]; 4];
        assert_eq!(recon(None), recon(Some(&zeros)));
        assert!((recon(Some(&ones)) - recon(None)).abs() > 1e-4);

        config.input_noise = 0.1;
        let dir = std::env::temp_dir().join(format!("phasemp-prior-noise-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let run = train(&config, &data, &mut |_| {}, &dir, false, usize::MAX).unwrap();
        assert!(run.history.iter().all(|h| h.train_loss.is_finite()));
        let _ = std::fs::remove_dir_all(&dir);
        config.input_noise = -1.0;
        assert!(matches!(config.validate(), Err(PriorError::Invalid(_))));
    }

    #[test]
    fn a_resumed_run_continues_where_it_stopped() {
        for phase in [true, false] {
            let config = tiny(phase);
            let data = tiny_data(&config);
            let base = std::env::temp_dir().join(format!(
                "phasemp-prior-resume-{phase}-{}",
                std::process::id()
            ));
            let _ = std::fs::remove_dir_all(&base);
            let whole = train(
                &config,
                &data,
                &mut |_| {},
                &base.join("a"),
                false,
                usize::MAX,
            )
            .unwrap();
            train(&config, &data, &mut |_| {}, &base.join("b"), false, 1).unwrap();
            let resumed = train(
                &config,
                &data,
                &mut |_| {},
                &base.join("b"),
                true,
                usize::MAX,
            )
            .unwrap();
            assert_eq!(whole.history.len(), 2);
            assert_eq!(resumed.history.len(), 2);
            for (x, y) in whole.history.iter().zip(&resumed.history) {
                assert!(
                    (x.train_loss - y.train_loss).abs() < 1e-4 * x.train_loss.abs().max(1.0),
                    "{x:?} vs {y:?}"
                );
            }
            assert!(resumed.best_dir.join(crate::store::WEIGHTS_FILE).is_file());
            // Another config cannot resume this checkpoint.
            let mut other = config.clone();
            other.learning_rate *= 2.0;
            assert!(matches!(
                train(&other, &data, &mut |_| {}, &base.join("b"), true, 1),
                Err(PriorError::ConfigMismatch(_))
            ));
            let _ = std::fs::remove_dir_all(&base);
        }
    }
}
