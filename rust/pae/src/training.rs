//! Training: AdamW on the mean squared reconstruction error, a seeded sample
//! of windows per epoch, validation every epoch, resumable checkpoints and the
//! best-on-validation weights kept.
//!
//! # Checkpoint folder
//! * `checkpoint/model.bpk`, `checkpoint/optim.bpk`, `checkpoint/state.json`:
//!   the model, the optimiser state and the epoch, written after every epoch
//!   (each through a temporary file); `resume` continues from them.
//! * `best/pae.bpk`, `best/pae.json`: the weights with the lowest validation
//!   loss so far, loadable with [`crate::PhaseModel::load`].
//!
//! Windows of epoch `e` come from a generator seeded by `(seed, e)`, and the
//! learning rate is a function of the step, so a resumed run draws the same
//! windows as an uninterrupted one.

use std::path::{Path, PathBuf};
use std::time::Instant;

use burn::module::Module;
use burn::optim::{AdamWConfig, GradientsParams};
use burn::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::config::{NormStats, TrainingConfig};
use crate::data::{FeatureSet, TrainingData, WindowIndex};
use crate::error::{PaeError, Result};
use crate::extract::default_device;
use crate::model::Pae;
use crate::store::{self, write_atomic, ModelMeta};

/// What training reports as it goes.
#[derive(Clone, Debug)]
pub enum Progress {
    /// Training starts (or resumes) at `epoch` (0-based) of `epochs`.
    Start {
        epoch: usize,
        epochs: usize,
        steps_per_epoch: usize,
        resumed: bool,
    },
    /// One optimiser step.
    Step {
        epoch: usize,
        step: usize,
        steps: usize,
        loss: f64,
        learning_rate: f64,
    },
    /// One epoch done (after validation and checkpointing).
    Epoch(EpochReport),
}

/// Figures of one epoch.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpochReport {
    /// 0-based.
    pub epoch: usize,
    /// Mean training loss over the epoch's steps.
    pub train_loss: f64,
    /// Validation reconstruction error (see [`evaluate`]).
    pub val: EvalStats,
    /// Whether these weights became the best so far.
    pub best: bool,
    /// Wall-clock seconds of the epoch (training and validation).
    pub seconds: f64,
}

/// Reconstruction error over windows, in normalised input units: per window
/// the mean squared error over channels and frames; then the mean and the
/// maximum over windows.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalStats {
    pub mean: f64,
    pub max: f64,
    pub windows: usize,
}

/// What [`train`] returns.
#[derive(Clone, Debug)]
pub struct TrainingReport {
    pub history: Vec<EpochReport>,
    /// 0-based epoch of the best validation loss.
    pub best_epoch: usize,
    pub best_val: EvalStats,
    /// Folder with the best weights (`pae.bpk`, `pae.json`).
    pub best_dir: PathBuf,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
struct CheckpointState {
    config: TrainingConfig,
    stats: NormStats,
    /// Epochs finished.
    epochs_done: usize,
    history: Vec<EpochReport>,
}

/// The device training runs on: [`default_device`] with autodiff.
pub fn training_device() -> Device {
    default_device().autodiff()
}

/// Learning rate at optimiser step `step` (0-based) of `total`: linear warm-up,
/// then a cosine from the peak to `peak · final_lr_fraction`.
pub fn learning_rate(config: &TrainingConfig, step: usize, total: usize) -> f64 {
    let peak = config.learning_rate;
    let warm = config.warmup_steps.min(total / 2);
    if step < warm {
        return peak * (step + 1) as f64 / warm as f64;
    }
    let span = (total - warm).max(1) as f64;
    let progress = ((step - warm) as f64 / span).min(1.0);
    let floor = peak * config.final_lr_fraction;
    floor + (peak - floor) * 0.5 * (1.0 + (std::f64::consts::PI * progress).cos())
}

/// Reconstruction error of `model` over `windows` of `set`, in batches, on
/// `device` without autodiff (the module is used in inference mode).
pub fn evaluate(
    model: &Pae,
    set: &FeatureSet,
    windows: &[WindowIndex],
    batch_size: usize,
    device: &Device,
) -> Result<EvalStats> {
    let device = device.clone().without_autodiff();
    let model = model.valid().to_device(&device);
    let (mut sum, mut max, mut n) = (0.0f64, 0.0f64, 0usize);
    for chunk in windows.chunks(batch_size.max(1)) {
        let x = set.batch(chunk, &device);
        let errors: Vec<f32> = model
            .window_errors(x)
            .into_data()
            .try_into_vec()
            .map_err(|e| PaeError::Invalid(format!("reading errors: {e:?}")))?;
        for e in errors {
            sum += e as f64;
            max = max.max(e as f64);
            n += 1;
        }
    }
    Ok(EvalStats {
        mean: if n > 0 { sum / n as f64 } else { f64::NAN },
        max,
        windows: n,
    })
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

fn epoch_rng(seed: u64, epoch: usize) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed ^ ((epoch as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15)))
}

/// Trains a PAE on `data.train`, validating on `data.val` after every epoch.
///
/// * `progress` is called after every step and epoch.
/// * `checkpoint_dir` receives the checkpoint and the best weights (see the
///   module documentation).
/// * `resume`: continue from `checkpoint_dir/checkpoint` when it exists (its
///   config must equal `config` except for `epochs`, which may grow, and its
///   normalisation statistics must equal `data.stats`); otherwise start afresh.
///   A grown `epochs` stretches the rest of the learning-rate schedule.
pub fn train(
    config: &TrainingConfig,
    data: &TrainingData,
    progress: &mut dyn FnMut(&Progress),
    checkpoint_dir: &Path,
    resume: bool,
) -> Result<TrainingReport> {
    train_for(config, data, progress, checkpoint_dir, resume, usize::MAX)
}

/// [`train`], stopping after at most `max_epochs` epochs in this call (the
/// checkpoint then lets a later call with `resume` go on, as if never stopped).
pub fn train_for(
    config: &TrainingConfig,
    data: &TrainingData,
    progress: &mut dyn FnMut(&Progress),
    checkpoint_dir: &Path,
    resume: bool,
    max_epochs: usize,
) -> Result<TrainingReport> {
    config.validate()?;
    data.stats.validate(&config.model)?;
    if data.train.total_frames() == 0 {
        return Err(PaeError::Data("no training windows".into()));
    }
    let device = training_device();
    let paths = Paths::new(checkpoint_dir);
    std::fs::create_dir_all(&paths.checkpoint).map_err(|e| PaeError::io(&paths.checkpoint, e))?;
    let optim_config = AdamWConfig::new().with_weight_decay(config.weight_decay);

    let resumed = resume && paths.state.exists();
    let (mut model, mut optim, mut state) = if resumed {
        let text =
            std::fs::read_to_string(&paths.state).map_err(|e| PaeError::io(&paths.state, e))?;
        let state: CheckpointState =
            serde_json::from_str(&text).map_err(|e| PaeError::json(&paths.state, e))?;
        let mut stored = state.config.clone();
        stored.epochs = config.epochs;
        if &stored != config {
            return Err(PaeError::ConfigMismatch(format!(
                "{}: the checkpoint was made with another training config",
                paths.state.display()
            )));
        }
        if state.stats != data.stats {
            return Err(PaeError::ConfigMismatch(format!(
                "{}: the checkpoint was made with other normalisation statistics (other data)",
                paths.state.display()
            )));
        }
        let model = store::load_weights(&config.model, &paths.model, &device)?;
        let optim = optim_config
            .init()
            .load(&paths.optim)
            .map_err(|e| PaeError::record(&paths.optim, e))?;
        (model, optim, state)
    } else {
        let model = config.model.init_seeded(&device, config.seed);
        let state = CheckpointState {
            config: config.clone(),
            stats: data.stats.clone(),
            epochs_done: 0,
            history: Vec::new(),
        };
        (model, optim_config.init(), state)
    };
    state.config = config.clone();

    let steps = config.steps_per_epoch();
    let total_steps = steps * config.epochs;
    let val_windows = data.val.strided(config.val_stride);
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
        let windows = data
            .train
            .sample(config.windows_per_epoch, &mut epoch_rng(config.seed, epoch));
        let mut loss_sum = 0.0f64;
        for (step, batch) in windows.chunks(config.batch_size).enumerate() {
            let x = data.train.batch(batch, &device); // [B, D, input_frames]
            let loss = model.loss(x);
            let value = loss.clone().into_scalar::<f32>() as f64;
            if !value.is_finite() {
                return Err(PaeError::Data(format!(
                    "the training loss became {value} at epoch {epoch}, step {step}"
                )));
            }
            let grads = GradientsParams::from_grads(loss.backward(), &model);
            let lr = learning_rate(config, epoch * steps + step, total_steps);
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
        let val = if val_windows.is_empty() {
            // No validation clips: fall back on the training loss so that "best" still means something.
            EvalStats {
                mean: loss_sum / steps as f64,
                max: f64::NAN,
                windows: 0,
            }
        } else {
            evaluate(&model, &data.val, &val_windows, 256, &device)?
        };
        let best_before = state
            .history
            .iter()
            .filter(|h| h.best)
            .map(|h| h.val.mean)
            .next_back();
        let best = best_before.is_none_or(|b| val.mean < b);
        if best {
            let meta = ModelMeta::new(config.model.clone(), data.stats.clone());
            store::save_model(&paths.best, &model, &meta)?;
        }
        store::save_weights(&paths.model, &model)?;
        let optim_tmp = paths.optim.with_extension("tmp");
        optim
            .save(&optim_tmp)
            .map_err(|e| PaeError::record(&optim_tmp, e))?;
        std::fs::rename(&optim_tmp, &paths.optim).map_err(|e| PaeError::io(&paths.optim, e))?;
        let report = EpochReport {
            epoch,
            train_loss: loss_sum / steps as f64,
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
        .ok_or_else(|| PaeError::Data("no epoch was trained".into()))?;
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
    use crate::config::PaeConfig;
    use crate::data::RawClip;
    use crate::synthetic::sine_velocities;

    fn tiny_config(seed: u64) -> TrainingConfig {
        let model = PaeConfig::new()
            .with_input_channels(6)
            .with_hidden_channels(4)
            .with_latent_channels(2)
            .with_kernel_size(5)
            .with_window(9);
        TrainingConfig::new(model)
            .with_epochs(2)
            .with_windows_per_epoch(24)
            .with_batch_size(8)
            .with_warmup_steps(2)
            .with_val_stride(7)
            .with_seed(seed)
    }

    fn tiny_data(config: &TrainingConfig) -> TrainingData {
        let clip = |i: u32, frames| RawClip {
            name: format!("clip{i}"),
            labels: None,
            velocities: sine_velocities(frames, 6, i),
        };
        TrainingData::from_raw(
            vec![clip(1, 60), clip(2, 45), clip(3, 3)],
            vec![clip(4, 50)],
            config,
        )
        .unwrap()
    }

    fn temp_dir(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("phasemp-pae-train-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    fn run(
        config: &TrainingConfig,
        data: &TrainingData,
        dir: &Path,
        resume: bool,
    ) -> (Vec<f64>, TrainingReport) {
        let mut losses = Vec::new();
        let report = train(
            config,
            data,
            &mut |p| {
                if let Progress::Step { loss, .. } = p {
                    losses.push(*loss)
                }
            },
            dir,
            resume,
        )
        .unwrap();
        (losses, report)
    }

    #[test]
    fn the_same_seed_gives_the_same_losses() {
        let config = tiny_config(42);
        let data = tiny_data(&config);
        assert_eq!(data.train.skipped, vec!["clip3".to_string()]);
        let (d1, d2, d3) = (temp_dir("seed-a"), temp_dir("seed-b"), temp_dir("seed-c"));
        let (a, report) = run(&config, &data, &d1, false);
        let (b, _) = run(&config, &data, &d2, false);
        let (c, _) = run(&tiny_config(43), &data, &d3, false);
        assert_eq!(a.len(), 2 * 3);
        assert_eq!(a, b, "same seed, different losses");
        assert_ne!(a, c, "different seeds, same losses");
        assert!(a.iter().all(|l| l.is_finite()));
        assert_eq!(report.history.len(), 2);
        assert!(report.best_val.windows > 0 && report.best_val.max >= report.best_val.mean);
        // The best weights load and reproduce the recorded validation figure.
        let best = crate::PhaseModel::load(&report.best_dir).unwrap();
        let again = evaluate(
            best.module(),
            &data.val,
            &data.val.strided(config.val_stride),
            64,
            &Device::flex(),
        )
        .unwrap();
        assert!((again.mean - report.best_val.mean).abs() < 1e-6 * report.best_val.mean.max(1.0));
        for d in [d1, d2, d3] {
            let _ = std::fs::remove_dir_all(d);
        }
    }

    #[test]
    fn a_resumed_run_continues_where_it_stopped() {
        let config = tiny_config(7);
        let data = tiny_data(&config);
        let (d1, d2) = (temp_dir("resume-a"), temp_dir("resume-b"));
        let (straight, _) = run(&config, &data, &d1, false);
        let mut first = Vec::new();
        let stopped = train_for(
            &config,
            &data,
            &mut |p| {
                if let Progress::Step { loss, .. } = p {
                    first.push(*loss)
                }
            },
            &d2,
            false,
            1,
        )
        .unwrap();
        assert_eq!(stopped.history.len(), 1);
        let (second, report) = run(&config, &data, &d2, true);
        assert_eq!(report.history.len(), 2);
        let joined: Vec<f64> = first.into_iter().chain(second).collect();
        assert_eq!(joined, straight);
        // Another training config cannot resume this checkpoint.
        let other = config.clone().with_learning_rate(1e-2);
        assert!(matches!(
            train(&other, &data, &mut |_| {}, &d2, true),
            Err(PaeError::ConfigMismatch(_))
        ));
        for d in [d1, d2] {
            let _ = std::fs::remove_dir_all(d);
        }
    }

    #[test]
    fn the_learning_rate_warms_up_then_decays() {
        let c = tiny_config(0)
            .with_learning_rate(1.0)
            .with_warmup_steps(10)
            .with_final_lr_fraction(0.1);
        assert!((learning_rate(&c, 0, 100) - 0.1).abs() < 1e-12);
        assert!((learning_rate(&c, 9, 100) - 1.0).abs() < 1e-12);
        assert!((learning_rate(&c, 99, 100) - 0.1).abs() < 1e-3);
        assert!(learning_rate(&c, 50, 100) < 1.0 && learning_rate(&c, 50, 100) > 0.1);
    }
}
