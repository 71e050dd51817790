//! Training a prior from a data folder with fixed splits, end to end: load
//! `train.txt` and `val.txt`, extract phase with the PAE, train, write the
//! model card. `phasemp train prior` is a thin wrapper around [`run`].

use std::path::PathBuf;
use std::time::Instant;

use phasemp_motion::dataset::{load_clips, LoadOptions};
use phasemp_pae::PhaseModel;
use serde::Serialize;

use crate::config::{PriorConfig, TrainingConfig};
use crate::data::TrainingData;
use crate::error::{PriorError, Result};
use crate::store::write_atomic;
use crate::training::{train, Progress, TrainingReport};

/// What [`run`] needs. `Default` gives the shipped model's settings.
#[derive(Clone, Debug, Serialize)]
pub struct TrainRequest {
    /// Folder with the clips and `train.txt` / `val.txt`.
    pub data: PathBuf,
    /// Output folder: `checkpoint/`, `best/`, `model_card.json`.
    pub out: PathBuf,
    pub config: TrainingConfig,
    /// Train the no-phase ablation.
    pub no_phase: bool,
    /// A PAE model folder; `None`: the embedded default.
    pub pae: Option<PathBuf>,
    pub resume: bool,
    /// Stop after this many epochs in this call (resume later).
    pub max_epochs: Option<usize>,
    /// Use only the first N train clips (and N/8 val clips): quick checks.
    pub limit_clips: Option<usize>,
    /// The command line, for the model card.
    pub command: String,
}

impl TrainRequest {
    pub fn new(data: PathBuf, out: PathBuf) -> TrainRequest {
        TrainRequest {
            data,
            out,
            config: TrainingConfig::new(PriorConfig::new()),
            no_phase: false,
            pae: None,
            resume: false,
            max_epochs: None,
            limit_clips: None,
            command: String::new(),
        }
    }

    /// The training config with the phase switched off for the ablation.
    pub fn effective_config(&self) -> TrainingConfig {
        let mut c = self.config.clone();
        if self.no_phase {
            c.model.phase_features = 0;
        }
        c
    }
}

/// A line of progress for a log.
pub fn describe(p: &Progress, started: &Instant) -> Option<String> {
    match p {
        Progress::Start {
            epoch,
            epochs,
            steps_per_epoch,
            resumed,
        } => Some(format!(
            "start at epoch {epoch}/{epochs} ({steps_per_epoch} steps each){}",
            if *resumed { ", resumed" } else { "" }
        )),
        Progress::Step { .. } => None,
        Progress::Epoch(r) => Some(format!(
            "epoch {} loss {:.4} (recon {:.4}, kl {:.2}, β {:.1e}, own-input p {:.2}) | val recon {:.4} one-step {:.4} kl {:.2} contacts {:.3}{} | {:.0}s (total {:.0}s)",
            r.epoch,
            r.train_loss,
            r.train_recon,
            r.train_kl,
            r.kl_weight,
            r.sampling_probability,
            r.val.recon,
            r.val.recon_teacher,
            r.val.kl,
            r.val.contact_accuracy,
            if r.best { " *best*" } else { "" },
            r.seconds,
            started.elapsed().as_secs_f64()
        )),
    }
}

/// Loads the splits, trains, and writes `out/model_card.json`. `log` gets a
/// line at the start of each stage and after each epoch; `step` after each
/// optimiser step (epoch, step, steps, loss).
pub fn run(
    req: &TrainRequest,
    log: &mut dyn FnMut(&str),
    step: &mut dyn FnMut(usize, usize, usize, f64),
) -> Result<TrainingReport> {
    let config = req.effective_config();
    config.validate()?;
    let t0 = Instant::now();
    let opts = LoadOptions::default();
    let mut train_clips = load_clips(&req.data, &req.data.join("train.txt"), &opts)?;
    let mut val_clips = load_clips(&req.data, &req.data.join("val.txt"), &opts)?;
    if let Some(n) = req.limit_clips {
        train_clips.truncate(n);
        val_clips.truncate(n.div_ceil(8).max(1));
    }
    log(&format!(
        "loaded {} train and {} val clips in {:.1}s",
        train_clips.len(),
        val_clips.len(),
        t0.elapsed().as_secs_f64()
    ));
    let pae = if config.model.uses_phase() {
        Some(match &req.pae {
            Some(dir) => PhaseModel::load(dir)?,
            None => phasemp_pae::embedded::default_model()?,
        })
    } else {
        None
    };
    let t1 = Instant::now();
    let data = TrainingData::from_clips(
        &train_clips,
        &val_clips,
        &config,
        pae.as_ref(),
        &mut |_, _| {},
    )?;
    drop((train_clips, val_clips));
    log(&format!(
        "prepared: {} train clips ({} frames; {} of 2 s or less dropped), {} val clips ({} frames) in {:.1}s",
        data.train.clips.len(),
        data.train.total_frames(),
        data.train.skipped.len(),
        data.val.clips.len(),
        data.val.total_frames(),
        t1.elapsed().as_secs_f64()
    ));
    log(&format!(
        "config: {}",
        serde_json::to_string(&config).expect("config serialises")
    ));
    let started = Instant::now();
    let mut progress = |p: &Progress| {
        if let Progress::Step {
            epoch,
            step: s,
            steps,
            loss,
            ..
        } = p
        {
            step(*epoch, *s, *steps, *loss);
        }
        if let Some(line) = describe(p, &started) {
            log(&line);
        }
    };
    let report = train(
        &config,
        &data,
        &mut progress,
        &req.out,
        req.resume,
        req.max_epochs.unwrap_or(usize::MAX),
    )?;
    let card = serde_json::json!({
        "model": if config.model.uses_phase() {
            "PhaseMP motion prior (phase-conditioned CVAE, SIREN decoder)"
        } else {
            "PhaseMP motion prior, no-phase ablation (the same CVAE without phase inputs)"
        },
        "data": {
            "train": "Bandai Namco Research Motion datasets 1 and 2, train.txt",
            "val": "val.txt",
            "train_clips": data.train.clips.len(),
            "train_frames": data.train.total_frames(),
            "val_clips": data.val.clips.len(),
            "val_frames": data.val.total_frames(),
            "processing": "canonical skeleton, 30 fps, clips of 2 s or less dropped, phase from the PAE on the whole clip, first and last 10% of frames dropped",
        },
        "phase_model": if config.model.uses_phase() {
            req.pae.as_ref().map_or("embedded default PAE (rust/pae/model)".to_string(), |p| p.display().to_string())
        } else {
            "none".to_string()
        },
        "licence": "CC BY-NC 4.0 (inherited from the Bandai Namco Research Motion datasets; non-commercial use, attribution required)",
        "command": req.command,
        "config": config,
        "validation": {
            "metric": "mean squared error of 10-frame rollouts in normalised state units, the model's own predictions fed back, latents at the posterior means (recon); the same from ground-truth inputs (recon_teacher); KL(q||p) per frame in nats; contact accuracy",
            "best_epoch": report.best_epoch,
            "best": report.best_val,
        },
        "history": report.history,
        "epochs_done": report.history.len(),
        "training_seconds": started.elapsed().as_secs_f64(),
        "machine": format!("{} CPU threads, burn flex backend", std::thread::available_parallelism().map(|n| n.get()).unwrap_or(0)),
    });
    let path = req.out.join("model_card.json");
    write_atomic(
        &path,
        serde_json::to_string_pretty(&card)
            .expect("card serialises")
            .as_bytes(),
    )?;
    log(&format!("model card: {}", path.display()));
    if report.history.is_empty() {
        return Err(PriorError::Data("no epoch was trained".into()));
    }
    Ok(report)
}
