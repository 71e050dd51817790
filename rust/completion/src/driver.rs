//! Training from a data folder with fixed splits, end to end: load
//! `train.txt` and `val.txt`, prepare windows, train, write the model card.
//! `phasemp train completion` is a thin wrapper around [`run`].

use std::path::PathBuf;
use std::time::Instant;

use phasemp_motion::dataset::{load_clips, LoadOptions};
use phasemp_pae::PhaseModel;
use serde::Serialize;

use crate::config::{CompletionConfig, TrainingConfig};
use crate::data::ClipSet;
use crate::error::{CompletionError, Result};
use crate::infer::Completer;
use crate::store::{self, write_atomic};
use crate::training::{input_stats, train, Progress, Start, TrainingReport};
use crate::validation::ValSet;

/// Where fine-tuning starts.
#[derive(Clone, Debug, Serialize)]
pub enum InitFrom {
    /// The shipped network.
    Shipped,
    /// A model folder from `phasemp train completion`.
    Folder(PathBuf),
}

/// What [`run`] needs. `new` gives the shipped model's settings.
#[derive(Clone, Debug, Serialize)]
pub struct TrainRequest {
    pub data: PathBuf,
    pub out: PathBuf,
    pub config: TrainingConfig,
    pub resume: bool,
    /// Stop after this many epochs in this call (resume later).
    pub max_epochs: Option<usize>,
    /// Use only the first N train clips (and N/8 val clips): quick checks.
    pub limit_clips: Option<usize>,
    /// Fine-tune from this network (its config and input statistics are kept;
    /// a network that reads no positions is widened to read them when
    /// `config` does, and one with a narrower hidden layer to `config`'s,
    /// see [`crate::CompletionNet::widened`]).
    pub init: Option<InitFrom>,
    /// A data folder (its `train.txt`) whose windows join every batch at
    /// `config.replay_share`: the shipped network's training data kept in a
    /// fine-tune on a library, so that the network does not forget it.
    pub replay_data: Option<PathBuf>,
    /// The command line, for the model card.
    pub command: String,
}

impl TrainRequest {
    pub fn new(data: PathBuf, out: PathBuf) -> TrainRequest {
        TrainRequest {
            data,
            out,
            config: TrainingConfig::new(CompletionConfig::new().with_observed_positions(true)),
            resume: false,
            max_epochs: None,
            limit_clips: None,
            init: None,
            replay_data: None,
            command: String::new(),
        }
    }
}

/// A line of progress for a log.
pub fn describe(p: &Progress) -> Option<String> {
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
        Progress::Epoch(r) => {
            let parts: Vec<String> = r
                .val
                .iter()
                .map(|p| {
                    let tasks: Vec<String> = p
                        .tasks
                        .iter()
                        .map(|t| {
                            format!(
                                "{} {:.1}/{:.1} mm ({:.2}×)",
                                t.task,
                                t.network_mm,
                                t.fill_mm,
                                t.ratio()
                            )
                        })
                        .collect();
                    format!("{}: {}", p.part, tasks.join(", "))
                })
                .collect();
            Some(format!(
                "epoch {} loss {:.3} (positions {:.2} cm, lr {:.1e}) | val {} | score {:.3}{} | {:.0}s (total {:.0}s)",
                r.epoch,
                r.train_loss,
                r.train_position_cm,
                r.learning_rate,
                parts.join(" | "),
                r.score,
                if r.best { " *best*" } else { "" },
                r.seconds,
                r.total_seconds
            ))
        }
    }
}

/// Loads the splits, trains and writes `out/model_card.json`.
pub fn run(
    req: &TrainRequest,
    log: &mut dyn FnMut(&str),
    step: &mut dyn FnMut(usize, usize, usize, f64),
) -> Result<TrainingReport> {
    let t0 = Instant::now();
    let mut config = req.config.clone();
    let init = match &req.init {
        None => None,
        Some(InitFrom::Shipped) => Some(crate::embedded::default_model()?),
        Some(InitFrom::Folder(dir)) => Some(Completer::load(dir)?),
    };
    let wants_positions = config.model.observed_positions;
    let wants_hidden = config.model.hidden;
    let wants_window = (
        config.model.window_spans,
        config.model.window_span_width,
        config.model.window_hidden,
    );
    if let Some(c) = &init {
        config.model = c.meta().config.clone();
        config.model.observed_positions |= wants_positions;
        config.model.hidden = config.model.hidden.max(wants_hidden);
        if config.model.window_spans == 0 && wants_window.0 > 0 {
            (
                config.model.window_spans,
                config.model.window_span_width,
                config.model.window_hidden,
            ) = wants_window;
        }
    }
    config.validate()?;
    let opts = LoadOptions::default();
    let mut train_clips = load_clips(&req.data, &req.data.join("train.txt"), &opts)?;
    let mut val_clips = load_clips(&req.data, &req.data.join("val.txt"), &opts)?;
    if let Some(n) = req.limit_clips {
        train_clips.truncate(n);
        val_clips.truncate(n.div_ceil(8).max(1));
    }
    let fps = config.model.fps;
    let mut train_set = ClipSet::from_clips(&train_clips, fps, config.mirror)?;
    let val_set = ClipSet::from_clips(&val_clips, fps, false)?;
    drop((train_clips, val_clips));
    if train_set.is_empty() {
        return Err(CompletionError::Data(format!(
            "no clip of {}/train.txt has {} frames at {fps} fps",
            req.data.display(),
            crate::data::MIN_CLIP_FRAMES
        )));
    }
    log(&format!(
        "loaded {} train windows' clips ({} frames, mirrored included) and {} val clips ({} frames) in {:.1}s",
        train_set.motions.len(),
        train_set.total_frames(),
        val_set.motions.len(),
        val_set.total_frames(),
        t0.elapsed().as_secs_f64()
    ));
    match (&req.replay_data, config.replay_share > 0.0) {
        (Some(dir), true) => {
            let clips = load_clips(dir, &dir.join("train.txt"), &opts)?;
            let replay = ClipSet::from_clips(&clips, fps, config.mirror)?;
            log(&format!(
                "replay: {:.0} % of the windows from {}/train.txt ({} clips, {} frames)",
                100.0 * config.replay_share,
                dir.display(),
                replay.motions.len(),
                replay.total_frames()
            ));
            train_set = train_set.with_replay(replay, config.replay_share)?;
        }
        (None, true) => {
            return Err(CompletionError::Invalid(
                "a replay share needs replay data (a folder with train.txt)".into(),
            ))
        }
        (Some(_), false) => {
            return Err(CompletionError::Invalid(
                "replay data needs a replay share above 0".into(),
            ))
        }
        (None, false) => {}
    }
    let pae = if config.model.uses_phase() {
        Some(phasemp_pae::embedded::default_model()?)
    } else {
        None
    };
    let pae_ref: Option<&PhaseModel> = pae.as_ref();
    let val = ValSet::new(
        &val_set,
        config.val_windows,
        pae_ref,
        config.model.observed_positions,
    )?;
    let (init_net, stats) = match init {
        Some(c) if c.meta().config == config.model => {
            let stats = c.meta().stats.clone();
            (Some(c.into_net()), stats)
        }
        Some(c) => {
            // Widened (to read positions, or a wider hidden layer): the old
            // inputs keep their statistics.
            let from = c.meta().config.clone();
            let old = c.meta().stats.clone();
            let stats = if from.input() == config.model.input() {
                old
            } else {
                let mut stats = input_stats(&train_set, &config, pae_ref, 16)?;
                stats.mean[..old.width()].copy_from_slice(&old.mean);
                stats.std[..old.width()].copy_from_slice(&old.std);
                stats
            };
            log(&format!(
                "widened the starting network from {} inputs and hidden {} to {} inputs and hidden {}{}",
                from.input(),
                from.hidden,
                config.model.input(),
                config.model.hidden,
                if from.window_spans == 0 && config.model.window_spans > 0 {
                    format!(", with a window-wide block of {} spans", config.model.window_spans)
                } else {
                    String::new()
                }
            ));
            (Some(c.into_net().widened(&from, &config.model)?), stats)
        }
        None => {
            let t = Instant::now();
            let s = input_stats(&train_set, &config, pae_ref, 16)?;
            log(&format!(
                "input statistics from 16 batches in {:.1}s",
                t.elapsed().as_secs_f64()
            ));
            (None, s)
        }
    };
    log(&format!(
        "config: {}",
        serde_json::to_string(&config).expect("config serialises")
    ));
    let mut progress = |p: &Progress| {
        if let Progress::Step {
            epoch,
            step: s,
            steps,
            loss,
        } = p
        {
            step(*epoch, *s, *steps, *loss);
        }
        if let Some(line) = describe(p) {
            log(&line);
        }
    };
    let report = train(
        &config,
        &train_set,
        &val,
        pae_ref,
        Start {
            init: init_net,
            stats: &stats,
        },
        &req.out,
        req.resume,
        req.max_epochs.unwrap_or(usize::MAX),
        &mut progress,
    )?;
    let best = report.history.iter().filter(|h| h.best).next_back();
    let card = serde_json::json!({
        "model": if config.model.uses_phase() {
            "PhaseMP completion network (residual over the classical fill, reads the PAE phase of the fill)"
        } else {
            "PhaseMP completion network, no-phase ablation"
        },
        "data": {
            "train": format!("{}/train.txt", req.data.display()),
            "val": format!("{}/val.txt", req.data.display()),
            "train_frames_with_mirrored": train_set.total_frames(),
            "val_frames": val_set.total_frames(),
            "replay": req.replay_data.as_ref().map(|d| serde_json::json!({
                "train": format!("{}/train.txt", d.display()),
                "share": config.replay_share,
            })),
            "processing": "canonical skeleton, 30 fps, clips of at least 67 frames, mirrored copies, random windows of 65/91/121 frames at speeds 0.8-1.25x, observations drawn from every task family",
        },
        "licence": "CC BY-NC 4.0 when trained on the Bandai Namco Research Motion datasets (non-commercial use, attribution required)",
        "command": req.command,
        "fine_tuned_from": req.init,
        "config": config,
        "training_seconds": report.history.last().map(|h| h.total_seconds),
        "epochs": report.history.len(),
        "validation": {
            "metric": "MPJPE (mm) against the capture on fixed val.txt windows per part (dataset-1: the unseen style; dataset-2), network and classical fill on the same input",
            "best_epoch": report.best_epoch,
            "best": best.map(|h| &h.val),
        },
        "history": report.history.iter().map(|h| serde_json::json!({
            "epoch": h.epoch, "seconds": h.total_seconds, "score": h.score, "train_position_cm": h.train_position_cm, "val": h.val,
        })).collect::<Vec<_>>(),
    });
    let text = serde_json::to_string_pretty(&card).expect("card serialises");
    write_atomic(&req.out.join("model_card.json"), text.as_bytes())?;
    if report.best_dir.join(store::META_FILE).is_file() {
        write_atomic(&report.best_dir.join("model_card.json"), text.as_bytes())?;
    }
    Ok(report)
}
