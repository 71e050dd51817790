//! `phasemp train completion`: trains the completion network (or with
//! `--no-phase` its ablation) on `DATA/train.txt`, validating on
//! `DATA/val.txt` — a thin wrapper around `phasemp_completion::driver::run`.
//! `--init shipped|DIR` fine-tunes from a network (a studio's own library).
//!
//! `--out` receives `checkpoint/` after every epoch (resume with `--resume`),
//! `best/completion.bpk` + `best/completion.json` (+ its model card), and
//! `model_card.json` (data, this command line, config, validation figures).

use std::cell::RefCell;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use indicatif::ProgressBar;
use phasemp_completion::driver::{run as train, InitFrom, TrainRequest};
use phasemp_completion::{CompletionConfig, TrainingConfig};

use crate::progress;

fn defaults() -> TrainingConfig {
    TrainingConfig::new(CompletionConfig::new())
}

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Data folder with train.txt and val.txt (clip paths relative to it; `phasemp data DIR` writes them).
    #[arg(long, default_value = "../shared/data/bandai")]
    pub data: PathBuf,
    /// Output folder: checkpoint/, best/ (completion.bpk, completion.json) and model_card.json.
    #[arg(long, default_value = "/tmp/completion-train")]
    pub out: PathBuf,
    /// Train the ablation without phase inputs (otherwise identical).
    #[arg(long)]
    pub no_phase: bool,
    /// A network that reads no observed 3D positions (rotations only, as before they existed).
    #[arg(long)]
    pub no_positions: bool,
    /// Fine-tune from a network: `shipped` (the embedded one) or a model folder.
    #[arg(long, value_name = "shipped|DIR")]
    pub init: Option<String>,
    /// Epochs (each --steps optimiser steps, then validation and a checkpoint).
    #[arg(long, default_value_t = defaults().epochs)]
    pub epochs: usize,
    /// Optimiser steps per epoch.
    #[arg(long, default_value_t = defaults().steps_per_epoch)]
    pub steps: usize,
    /// Windows per optimiser step.
    #[arg(long, default_value_t = defaults().batch_size)]
    pub batch: usize,
    /// Peak learning rate of AdamW (linear warm-up, then cosine decay).
    #[arg(long, default_value_t = defaults().learning_rate)]
    pub lr: f64,
    /// Width of the per-frame features between blocks (with --init: the
    /// starting network's).
    #[arg(long, default_value_t = defaults().model.width)]
    pub width: usize,
    /// Hidden width of each block's MLP (with --init: a value above the
    /// starting network's widens its blocks, computing what it did until trained).
    #[arg(long, default_value_t = defaults().model.hidden)]
    pub hidden: usize,
    /// Spans of a window-wide block (0: none): an MLP over the whole window's
    /// features averaged over this many spans of frames, added back to every
    /// frame (with --init: added to a network without one, computing what it
    /// did until trained).
    #[arg(long, default_value_t = defaults().model.window_spans)]
    pub window_spans: usize,
    /// Loss weight of the feet's velocity error where the capture's foot is planted.
    #[arg(long, default_value_t = defaults().contact_weight)]
    pub contact_weight: f32,
    /// Posture augmentation: σ (radians) of a turn held over half the windows
    /// at each joint of the spine, neck, head and arms (0: none).
    #[arg(long, default_value_t = defaults().posture_sigma)]
    pub posture: f32,
    /// Swing augmentation: half the windows get each spine, neck, head and arm
    /// joint's motion about its mean scaled by a factor in [1/A, A] (1: none).
    #[arg(long, default_value_t = defaults().swing_factor, value_name = "A")]
    pub swing: f32,
    /// Share of each block's hidden units dropped at every training step (0: none).
    #[arg(long, default_value_t = defaults().dropout, value_name = "P")]
    pub dropout: f32,
    /// Keep a share of every batch from another prepared data folder (its
    /// train.txt), e.g. the shipped network's training data while fine-tuning
    /// on a library, so that the network does not forget what it knew.
    #[arg(long, value_name = "DIR")]
    pub replay_data: Option<PathBuf>,
    /// Share of the windows drawn from --replay-data.
    #[arg(long, default_value_t = 0.25, value_name = "S")]
    pub replay_share: f32,
    /// Seed of the weights, the windows and the observations.
    #[arg(long, default_value_t = defaults().seed)]
    pub seed: u64,
    /// Val windows per part (dataset-1, dataset-2) and task.
    #[arg(long, default_value_t = defaults().val_windows)]
    pub val_windows: usize,
    /// Continue from OUT/checkpoint (same config but --epochs).
    #[arg(long)]
    pub resume: bool,
    /// Stop after N epochs in this run; go on later with --resume.
    #[arg(long)]
    pub max_epochs: Option<usize>,
    /// Keep only the first N training clips and N/8 validation clips (quick runs).
    #[arg(long)]
    pub limit_clips: Option<usize>,
}

impl Args {
    /// The request these options give (`command` is the caller's).
    pub fn request(&self, command: String) -> TrainRequest {
        let mut req = TrainRequest::new(self.data.clone(), self.out.clone());
        let c = &mut req.config;
        c.epochs = self.epochs;
        c.steps_per_epoch = self.steps;
        c.batch_size = self.batch;
        c.learning_rate = self.lr;
        c.seed = self.seed;
        c.contact_weight = self.contact_weight;
        c.posture_sigma = self.posture;
        c.swing_factor = self.swing;
        c.dropout = self.dropout;
        c.val_windows = self.val_windows;
        if self.replay_data.is_some() {
            c.replay_share = self.replay_share;
        }
        c.model.width = self.width;
        c.model.hidden = self.hidden;
        c.model.window_spans = self.window_spans;
        if self.no_phase {
            c.model.phase_features = 0;
        }
        if self.no_positions {
            c.model.observed_positions = false;
        }
        req.init = self.init.as_ref().map(|s| {
            if s == "shipped" {
                InitFrom::Shipped
            } else {
                InitFrom::Folder(PathBuf::from(s))
            }
        });
        req.replay_data = self.replay_data.clone();
        req.resume = self.resume;
        req.max_epochs = self.max_epochs;
        req.limit_clips = self.limit_clips;
        req.command = command;
        req
    }
}

pub fn run(a: Args) -> Result<()> {
    let command = super::command_line(std::env::args_os().skip(1).filter(|a| a != "--resume"));
    let req = a.request(command);
    let started = Instant::now();
    let bar: RefCell<Option<ProgressBar>> = RefCell::new(None);
    let mut last_print = Instant::now();
    let report = train(
        &req,
        &mut |line| {
            if let Some(b) = bar.borrow_mut().take() {
                b.finish_and_clear();
            }
            println!("{line}");
        },
        &mut |epoch, step, steps, loss| {
            let mut slot = bar.borrow_mut();
            let b = slot.get_or_insert_with(|| progress::bar(steps as u64, ""));
            b.set_message(format!("epoch {epoch} loss {loss:.3}"));
            b.set_position(step as u64 + 1);
            if b.is_hidden() && (step == 0 || last_print.elapsed().as_secs_f64() > 60.0) {
                println!(
                    "  epoch {epoch} step {step}/{steps} loss {loss:.3} ({:.0}s)",
                    started.elapsed().as_secs_f64()
                );
                last_print = Instant::now();
            }
        },
    )?;
    match report.best_epoch {
        Some(e) => println!("best epoch {e}; weights in {}", report.best_dir.display()),
        None => println!("no epoch finished"),
    }
    if report.history.len() < req.config.epochs {
        println!(
            "stopped after {} of {} epochs; run again with --resume to go on",
            report.history.len(),
            req.config.epochs
        );
    }
    Ok(())
}
