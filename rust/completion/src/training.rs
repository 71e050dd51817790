//! Training the completion network: random windows of the training clips
//! with observations from every task family ([`crate::masks`]), the loss on
//! joint positions by FK, their velocities and the local rotations (each frame
//! weighted by [`Sample::frame_weights`]), AdamW with warm-up and cosine decay,
//! gradient-norm clipping; after every epoch the figures of [`ValSet`] and a
//! checkpoint; the best epoch by the dataset-1 part (the unseen style) is kept.
//!
//! `out` holds `checkpoint/{model.bpk, optim.bpk, state.json}` (written after
//! every epoch, so an interrupted run resumes where it stopped),
//! `best/{completion.bpk, completion.json}` and `val_curves.png` (the val
//! figures against training time, [`crate::curves`]).

use std::path::{Path, PathBuf};
use std::time::Instant;

use burn::grad_clipping::GradientClippingConfig;
use burn::module::Module;
use burn::optim::{AdamWConfig, GradientsParams};
use burn::prelude::*;
use phasemp_pae::PhaseModel;
use serde::{Deserialize, Serialize};

use crate::config::TrainingConfig;
use crate::data::{host_batch, random_samples, ClipSet, HostBatch};
use crate::error::{CompletionError, Result};
use crate::features::OUTPUT;
use crate::fk::{matrices_from_6d, Kinematics};
use crate::model::CompletionNet;
use crate::observed::JOINTS;
use crate::predict::{batch_tensors, predicted_pose};
use crate::stats::InputStats;
use crate::store::{self, write_atomic, ModelMeta};
use crate::validation::{PartFigures, ValSet};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpochReport {
    pub epoch: usize,
    pub train_loss: f64,
    /// Mean joint position error of the training batches, cm.
    pub train_position_cm: f64,
    pub learning_rate: f64,
    pub val: Vec<PartFigures>,
    /// The selection score: dataset-1's mean network-to-fill ratio (else the first part's).
    pub score: f64,
    pub best: bool,
    pub seconds: f64,
    /// Seconds since the run started, over every resumed call.
    pub total_seconds: f64,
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
    },
    Epoch(EpochReport),
}

#[derive(Clone, Debug)]
pub struct TrainingReport {
    pub history: Vec<EpochReport>,
    pub best_epoch: Option<usize>,
    pub best_dir: PathBuf,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
struct CheckpointState {
    config: TrainingConfig,
    stats: InputStats,
    epochs_done: usize,
    history: Vec<EpochReport>,
}

/// A foot joint moving less than this between frames (metres) is planted.
pub const CONTACT_SPEED: f32 = 0.005;
/// Foot and toe joints of the canonical skeleton, left then right.
const FEET: [usize; 4] = [15, 16, 19, 20];

/// The device training runs on: the PAE's default device with autodiff.
pub fn training_device() -> Device {
    phasemp_pae::default_device().autodiff()
}

/// Terms of the loss for one batch.
pub struct Loss {
    pub total: Tensor<1>,
    pub position_cm: Tensor<1>,
}

/// The loss of `net` on a host batch.
pub fn batch_loss(
    net: &CompletionNet,
    b: &HostBatch,
    config: &TrainingConfig,
    fk: &Kinematics,
    device: &Device,
) -> Loss {
    let (input, base) = batch_tensors(b, device);
    let (bs, frames) = (b.batch, b.frames);
    let n = bs * frames;
    let pose = predicted_pose(net, input, base).reshape([n, OUTPUT]);
    let (pos, rot) = fk.positions(pose);
    let gt_pos =
        Tensor::<3>::from_data(TensorData::new(b.positions.clone(), [n, JOINTS, 3]), device);
    let gt_pose = Tensor::<2>::from_data(TensorData::new(b.pose.clone(), [n, OUTPUT]), device);
    let gt_rot = matrices_from_6d(gt_pose.narrow(1, 3, 6 * JOINTS).reshape([n, JOINTS, 6]));
    let w = Tensor::<1>::from_data(TensorData::new(b.weights.clone(), [n]), device);
    let w_sum: f32 = b.weights.iter().sum::<f32>().max(1e-6);
    // Per frame: mean |Δ| over joints and axes, cm.
    let pos_err = (pos.clone() - gt_pos.clone())
        .abs()
        .mean_dim(2)
        .mean_dim(1)
        .reshape([n])
        .mul_scalar(100.0);
    let position_cm = (pos_err * w.clone()).sum().div_scalar(w_sum);
    let rot_err = (rot - gt_rot)
        .abs()
        .reshape([n, JOINTS * 9])
        .mean_dim(1)
        .reshape([n]);
    let rotation = (rot_err * w.clone()).sum().div_scalar(w_sum);
    // Velocities: differences of consecutive frames, cm/frame.
    let p4 = pos.reshape([bs, frames, JOINTS, 3]);
    let g4 = gt_pos.reshape([bs, frames, JOINTS, 3]);
    let v = p4.clone().narrow(1, 1, frames - 1) - p4.narrow(1, 0, frames - 1);
    let vg = g4.clone().narrow(1, 1, frames - 1) - g4.narrow(1, 0, frames - 1);
    let dv = (v - vg.clone()).abs();
    let velocity = dv.clone().mean().mul_scalar(100.0);
    let mut total = position_cm.clone().mul_scalar(config.position_weight)
        + velocity.mul_scalar(config.velocity_weight)
        + rotation.mul_scalar(config.rotation_weight);
    if config.contact_weight > 0.0 {
        // Planted feet of the capture: their velocity error, cm/frame, over the planted entries.
        let feet = |t: Tensor<4>| {
            Tensor::cat(
                vec![t.clone().narrow(2, FEET[0], 2), t.narrow(2, FEET[2], 2)],
                2,
            )
        };
        let planted = feet(vg)
            .powf_scalar(2.0)
            .sum_dim(3)
            .lower_elem(CONTACT_SPEED * CONTACT_SPEED)
            .float();
        let count = planted.clone().sum().add_scalar(1.0);
        let err = feet(dv)
            .sum_dim(3)
            .mul(planted)
            .sum()
            .div(count)
            .mul_scalar(100.0);
        total = total + err.mul_scalar(config.contact_weight);
    }
    Loss { total, position_cm }
}

/// Input statistics from `batches` batches of random training samples.
pub fn input_stats(
    train: &ClipSet,
    config: &TrainingConfig,
    pae: Option<&PhaseModel>,
    batches: usize,
) -> Result<InputStats> {
    let width = config.model.input();
    let mut rows: Vec<f32> = Vec::new();
    for i in 0..batches {
        let frames = config.window_frames[i % config.window_frames.len()];
        let samples = random_samples(
            train,
            config.batch_size,
            frames,
            config.max_speed_factor,
            &config.augmentation(),
            pae,
            config.model.observed_positions,
            config.seed ^ 0x5EED_0000 ^ i as u64,
        )?;
        for s in samples {
            rows.extend(s.arrays.input);
        }
    }
    Ok(InputStats::from_rows(rows.chunks(width), width))
}

fn scalar(t: Tensor<1>) -> f64 {
    t.into_data()
        .try_into_vec::<f32>()
        .map(|v| v[0] as f64)
        .unwrap_or(f64::NAN)
}

struct Paths {
    checkpoint: PathBuf,
    model: PathBuf,
    optim: PathBuf,
    state: PathBuf,
    best: PathBuf,
}

impl Paths {
    fn new(out: &Path) -> Paths {
        let checkpoint = out.join("checkpoint");
        Paths {
            model: checkpoint.join("model.bpk"),
            optim: checkpoint.join("optim.bpk"),
            state: checkpoint.join("state.json"),
            checkpoint,
            best: out.join("best"),
        }
    }
}

/// What [`train`] starts from.
pub struct Start<'a> {
    /// Weights to start from (fine-tuning); `None`: a fresh, seeded network.
    pub init: Option<CompletionNet>,
    pub stats: &'a InputStats,
}

/// Trains for up to `max_epochs` epochs in this call (resuming from `out`'s
/// checkpoint with `resume`).
#[allow(clippy::too_many_arguments)]
pub fn train(
    config: &TrainingConfig,
    train_set: &ClipSet,
    val: &ValSet,
    pae: Option<&PhaseModel>,
    start: Start<'_>,
    out: &Path,
    resume: bool,
    max_epochs: usize,
    progress: &mut dyn FnMut(&Progress),
) -> Result<TrainingReport> {
    config.validate()?;
    let device = training_device();
    let paths = Paths::new(out);
    std::fs::create_dir_all(&paths.checkpoint)
        .map_err(|e| CompletionError::io(&paths.checkpoint, e))?;
    let optim_config = AdamWConfig::new()
        .with_weight_decay(config.weight_decay)
        .with_grad_clipping(Some(GradientClippingConfig::Norm(config.grad_clip)));
    let resumed = resume && paths.state.exists();
    let (net, mut optim, mut state) = if resumed {
        let text = std::fs::read_to_string(&paths.state)
            .map_err(|e| CompletionError::io(&paths.state, e))?;
        let mut value: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| CompletionError::json(&paths.state, e))?;
        if let Some(model) = value.pointer_mut("/config/model") {
            crate::config::with_added_fields(model);
        }
        let state: CheckpointState =
            serde_json::from_value(value).map_err(|e| CompletionError::json(&paths.state, e))?;
        let mut stored = state.config.clone();
        stored.epochs = config.epochs;
        if &stored != config {
            return Err(CompletionError::ConfigMismatch(format!(
                "{}: the checkpoint was made with another training config (start afresh without --resume, or pass the same options)",
                paths.state.display()
            )));
        }
        let net = store::load_weights(&config.model, &paths.model, &device)?;
        let optim = optim_config
            .init()
            .load(&paths.optim)
            .map_err(|e| CompletionError::record(&paths.optim, e))?;
        (net, optim, state)
    } else {
        let net = match start.init {
            // Through its bytes, so that the weights become trainable leaves on this device.
            Some(n) => {
                let origin = Path::new("<the network fine-tuning starts from>");
                let bytes = n
                    .into_record()
                    .into_bytes()
                    .map_err(|e| CompletionError::record(origin, e))?;
                store::load_weights_bytes(&config.model, bytes.to_vec(), origin, &device)?
            }
            None => config.model.init_seeded(&device, config.seed),
        };
        let state = CheckpointState {
            config: config.clone(),
            stats: start.stats.clone(),
            epochs_done: 0,
            history: Vec::new(),
        };
        (net, optim_config.init(), state)
    };
    let mut net = net.with_dropout(config.dropout.into());
    let stats = state.stats.clone();
    let fk = Kinematics::canonical();
    let steps = config.steps_per_epoch;
    let total_steps = steps * config.epochs;
    progress(&Progress::Start {
        epoch: state.epochs_done,
        epochs: config.epochs,
        steps_per_epoch: steps,
        resumed,
    });
    let normalise = |r: &mut [f32]| stats.normalise(r);
    let last = config
        .epochs
        .min(state.epochs_done.saturating_add(max_epochs));
    for epoch in state.epochs_done..last {
        let started = Instant::now();
        let (mut loss_sum, mut pos_sum) = (0.0, 0.0);
        let mut lr = 0.0;
        for step in 0..steps {
            let global = epoch * steps + step;
            let frames = config.window_frames[global % config.window_frames.len()];
            let seed = config
                .seed
                .wrapping_mul(1_000_003)
                .wrapping_add(global as u64);
            let samples = random_samples(
                train_set,
                config.batch_size,
                frames,
                config.max_speed_factor,
                &config.augmentation(),
                pae,
                config.model.observed_positions,
                seed,
            )?;
            let b = host_batch(&samples, &normalise);
            if config.dropout > 0.0 {
                // The dropped units follow the step, so a resumed run draws what it would have.
                device.seed(seed);
            }
            let l = batch_loss(&net, &b, config, &fk, &device);
            let value = scalar(l.total.clone());
            if !value.is_finite() {
                return Err(CompletionError::Data(format!(
                    "the training loss became {value} at epoch {epoch}, step {step}"
                )));
            }
            pos_sum += scalar(l.position_cm);
            loss_sum += value;
            let grads = GradientsParams::from_grads(l.total.backward(), &net);
            lr = config.learning_rate_at(global, total_steps);
            net = optim.step(lr, net, grads);
            progress(&Progress::Step {
                epoch,
                step,
                steps,
                loss: value,
            });
        }
        let figures = val.evaluate(&net.valid(), &stats, &device.clone().without_autodiff());
        let score = figures
            .iter()
            .find(|p| p.part == "dataset-1")
            .or(figures.first())
            .map_or(loss_sum / steps as f64, |p| p.mean_ratio());
        let best_before = state
            .history
            .iter()
            .filter(|h| h.best)
            .map(|h| h.score)
            .next_back();
        let best = score.is_finite() && best_before.is_none_or(|b| score < b);
        if best {
            store::save_model(
                &paths.best,
                &net.valid(),
                &ModelMeta::new(config.model.clone(), stats.clone()),
            )?;
        }
        store::save_weights(&paths.model, &net)?;
        let optim_tmp = paths.optim.with_extension("tmp");
        optim
            .save(&optim_tmp)
            .map_err(|e| CompletionError::record(&optim_tmp, e))?;
        std::fs::rename(&optim_tmp, &paths.optim)
            .map_err(|e| CompletionError::io(&paths.optim, e))?;
        let seconds = started.elapsed().as_secs_f64();
        let report = EpochReport {
            epoch,
            train_loss: loss_sum / steps as f64,
            train_position_cm: pos_sum / steps as f64,
            learning_rate: lr,
            val: figures,
            score,
            best,
            seconds,
            total_seconds: state.history.last().map_or(0.0, |h| h.total_seconds) + seconds,
        };
        state.history.push(report.clone());
        state.epochs_done = epoch + 1;
        let text = serde_json::to_string_pretty(&state).expect("checkpoint state serialises");
        write_atomic(&paths.state, text.as_bytes())?;
        // A figure, not a checkpoint: a run goes on without it.
        let curves = out.join("val_curves.png");
        if let Err(e) = crate::curves::plot_val_curves(
            &state.history,
            "completion network: val during training",
            &curves,
        ) {
            eprintln!("warning: {e}");
        }
        progress(&Progress::Epoch(report));
    }
    let best_epoch = state
        .history
        .iter()
        .filter(|h| h.best)
        .map(|h| h.epoch)
        .next_back();
    Ok(TrainingReport {
        history: state.history,
        best_epoch,
        best_dir: paths.best,
    })
}
