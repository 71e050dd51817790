//! `phasemp train prior`: trains the motion prior (phase-conditioned CVAE,
//! or with `--no-phase` the ablation) on `DATA/train.txt`, validating on
//! `DATA/val.txt` — a thin wrapper around `phasemp_prior::driver::run`.
//!
//! `--out` receives `checkpoint/` after every epoch (resume with
//! `--resume`), `best/prior.bpk` + `best/prior.json`, and `model_card.json`
//! (data, this command line, config, validation figures).

use std::cell::RefCell;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use indicatif::ProgressBar;
use phasemp_prior::driver::{run as train, TrainRequest};
use phasemp_prior::{PriorConfig, TrainingConfig};

use crate::progress;

fn defaults() -> TrainingConfig {
    TrainingConfig::new(PriorConfig::new())
}

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Data folder with train.txt and val.txt (clip paths relative to it).
    #[arg(long, default_value = "../shared/data/bandai")]
    pub data: PathBuf,
    /// Output folder: checkpoint/, best/ (prior.bpk, prior.json) and model_card.json.
    #[arg(long, default_value = "/tmp/prior-train")]
    pub out: PathBuf,
    /// Train the ablation without phase inputs (otherwise identical).
    #[arg(long)]
    pub no_phase: bool,
    /// Epochs (each a sample of --sequences subsequences).
    #[arg(long, default_value_t = defaults().epochs)]
    pub epochs: usize,
    /// Subsequences drawn per epoch.
    #[arg(long, default_value_t = defaults().sequences_per_epoch)]
    pub sequences: usize,
    /// Subsequences per optimiser step.
    #[arg(long, default_value_t = defaults().batch_size)]
    pub batch: usize,
    /// Peak learning rate of AdamW (linear warm-up, then cosine decay).
    #[arg(long, default_value_t = defaults().learning_rate)]
    pub lr: f64,
    /// Weight of the KL term once annealed (the reconstruction term is a mean
    /// over the state's values, the KL a sum over the latent).
    #[arg(long, default_value_t = defaults().kl_weight)]
    pub kl_weight: f64,
    /// Seed of the weights, the subsequences, the latent noise and the scheduled sampling.
    #[arg(long, default_value_t = defaults().seed)]
    pub seed: u64,
    /// Width of every hidden layer (the test-time fit's speed depends on it).
    #[arg(long, default_value_t = defaults().model.hidden)]
    pub hidden: usize,
    /// SIREN frequency factor ω₀ of the decoder's sine layers (the seed: 60).
    #[arg(long, default_value_t = defaults().model.siren_omega)]
    pub siren_omega: f32,
    /// The encoder reads the normalised change x_t − x_{t−1} (the decoder's
    /// target) in place of x_t.
    #[arg(long)]
    pub encoder_reads_change: bool,
    /// Gaussian noise (normalised state units) added to each previous state
    /// the model reads in training, the target unchanged: teaches the model
    /// to pull a drifting rollout back toward the data (0: none).
    #[arg(long, default_value_t = defaults().input_noise)]
    pub input_noise: f32,
    /// Predicted frames per training subsequence (the seed: 10); scheduled
    /// sampling rolls the model out over this many of its own predictions.
    #[arg(long, default_value_t = defaults().sequence_frames)]
    pub frames: usize,
    /// Epochs fed the ground-truth previous state before scheduled sampling starts.
    #[arg(long, default_value_t = defaults().teacher_epochs)]
    pub teacher_epochs: usize,
    /// Epochs over which the share of fed-back predictions rises to 1.
    #[arg(long, default_value_t = defaults().mixed_epochs)]
    pub mixed_epochs: usize,
    /// A PAE model folder for the phase (default: the embedded PAE).
    #[arg(long)]
    pub pae: Option<PathBuf>,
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
        c.sequences_per_epoch = self.sequences;
        c.batch_size = self.batch;
        c.learning_rate = self.lr;
        c.kl_weight = self.kl_weight;
        c.seed = self.seed;
        c.input_noise = self.input_noise;
        c.sequence_frames = self.frames;
        c.teacher_epochs = self.teacher_epochs;
        c.mixed_epochs = self.mixed_epochs;
        c.model.hidden = self.hidden;
        c.model.siren_omega = self.siren_omega;
        c.model.encoder_reads_change = self.encoder_reads_change.then_some(true);
        req.no_phase = self.no_phase;
        req.pae = self.pae.clone();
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
    // One bar per epoch, shared by the two callbacks.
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
            b.set_message(format!("epoch {epoch} loss {loss:.4}"));
            b.set_position(step as u64 + 1);
            if b.is_hidden() && (step == 0 || last_print.elapsed().as_secs_f64() > 60.0) {
                println!(
                    "  epoch {epoch} step {step}/{steps} loss {loss:.4} ({:.0}s)",
                    started.elapsed().as_secs_f64()
                );
                last_print = Instant::now();
            }
        },
    )?;
    println!(
        "best epoch {}: val recon {:.4} (one-step {:.4}), KL {:.2} nats/frame, contact accuracy {:.3}; weights in {}",
        report.best_epoch,
        report.best_val.recon,
        report.best_val.recon_teacher,
        report.best_val.kl,
        report.best_val.contact_accuracy,
        report.best_dir.display()
    );
    if report.history.len() < req.config.epochs {
        println!(
            "stopped after {} of {} epochs; run again with --resume to go on",
            report.history.len(),
            req.config.epochs
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        args: Args,
    }

    #[test]
    fn the_shipped_models_commands_build_their_configs() {
        // The default command and its ablation.
        let phase = Cli::parse_from([
            "x",
            "--data",
            "../shared/data/bandai",
            "--out",
            "/tmp/prior-train/phase",
        ]);
        let want = defaults();
        assert_eq!(phase.args.request(String::new()).effective_config(), want);
        let ablation = Cli::parse_from([
            "x",
            "--data",
            "../shared/data/bandai",
            "--out",
            "/tmp/prior-train/nophase",
            "--no-phase",
        ]);
        let mut no_phase = want.clone();
        no_phase.model.phase_features = 0;
        assert_eq!(
            ablation.args.request(String::new()).effective_config(),
            no_phase
        );
        // Each shipped card's recorded command rebuilds the config it records,
        // and the two shipped models differ only by the phase inputs.
        let mut configs = Vec::new();
        for dir in ["phase", "nophase"] {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../prior/model")
                .join(dir)
                .join("model_card.json");
            let card: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
            let stored: TrainingConfig = serde_json::from_value(card["config"].clone()).unwrap();
            let command = card["command"].as_str().unwrap();
            let words: Vec<&str> = command.split_whitespace().collect();
            assert_eq!(&words[..3], ["phasemp", "train", "prior"], "{command}");
            let rebuilt = Cli::parse_from(std::iter::once("x").chain(words[3..].iter().copied()));
            assert_eq!(
                rebuilt.args.request(String::new()).effective_config(),
                stored,
                "{}",
                path.display()
            );
            configs.push(stored);
        }
        let mut without = configs[0].clone();
        without.model.phase_features = 0;
        assert_eq!(without, configs[1]);
    }
}
