//! `phasemp train pae`: trains the periodic autoencoder on `DATA/train.txt`,
//! validating on `DATA/val.txt`.
//!
//! Checkpoints and the best weights go to `--out` (see `phasemp_pae::training`:
//! `checkpoint/` after every epoch, `best/pae.bpk` + `best/pae.json`, loadable
//! with `phasemp phase --model OUT/best`). When every epoch is done,
//! `OUT/model_card.json` ([`phasemp_pae::ModelCard`]) records the data, this
//! command line, the config and the validation figures.
//!
//! `--train-group G` / `--val-group G` keep only some clips of each split, for
//! the BENCHMARKS `phase` table ([`phasemp_pae::groups`]).

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use indicatif::ProgressBar;
use phasemp_motion::dataset::{load_clips, read_split, Clip, LoadOptions};
use phasemp_pae::card::{CardData, CARD_FILE};
use phasemp_pae::data::TrainingData;
use phasemp_pae::training::{evaluate, train_for, Progress};
use phasemp_pae::{select_group, Group, ModelCard, PaeConfig, PhaseModel, TrainingConfig};

use crate::progress;

/// The library's defaults, which the options below start from.
fn defaults() -> TrainingConfig {
    TrainingConfig::new(PaeConfig::new())
}

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Data folder with train.txt and val.txt (clip paths relative to it).
    #[arg(long, default_value = "../shared/data/bandai")]
    pub data: PathBuf,
    /// Output folder: checkpoint/, best/ (pae.bpk, pae.json) and model_card.json.
    #[arg(long, default_value = "/tmp/pae-train")]
    pub out: PathBuf,
    /// Epochs (each a sample of --windows training windows).
    #[arg(long, default_value_t = defaults().epochs)]
    pub epochs: usize,
    /// Training windows drawn per epoch.
    #[arg(long, default_value_t = defaults().windows_per_epoch)]
    pub windows: usize,
    /// Windows per optimiser step.
    #[arg(long, default_value_t = defaults().batch_size)]
    pub batch: usize,
    /// Peak learning rate of AdamW (linear warm-up, then cosine decay).
    #[arg(long, default_value_t = defaults().learning_rate)]
    pub lr: f64,
    /// Seed of the weights and of the windows drawn.
    #[arg(long, default_value_t = defaults().seed)]
    pub seed: u64,
    /// Validate on windows centred on every N-th frame of each validation clip.
    #[arg(long, default_value_t = defaults().val_stride)]
    pub val_stride: usize,
    /// Continue from OUT/checkpoint (same config; --epochs may grow).
    #[arg(long)]
    pub resume: bool,
    /// Stop after N epochs in this run; go on later with --resume.
    #[arg(long)]
    pub max_epochs: Option<usize>,
    /// Keep only the first N training clips and N/8 (rounded up) validation
    /// clips, after the group selection (quick runs).
    #[arg(long)]
    pub limit_clips: Option<usize>,
    /// Training clips: all, A (locomotion), B (every other content),
    /// half-even or half-odd (every other clip of each content).
    #[arg(long, default_value_t = Group::All)]
    pub train_group: Group,
    /// Validation clips, as --train-group.
    #[arg(long, default_value_t = Group::All)]
    pub val_group: Group,
}

impl Args {
    /// The training config these options give.
    pub fn training_config(&self) -> TrainingConfig {
        let mut config = defaults();
        config.epochs = self.epochs;
        config.windows_per_epoch = self.windows;
        config.batch_size = self.batch;
        config.learning_rate = self.lr;
        config.seed = self.seed;
        config.val_stride = self.val_stride;
        config
    }
}

fn load(data: &Path, list: &Path, what: &str) -> Result<Vec<Clip>> {
    let n = read_split(list)?.len();
    let pb = progress::bar(n as u64, what);
    let cb = |done: usize, _total: usize| pb.set_position(done as u64);
    let clips = load_clips(
        data,
        list,
        &LoadOptions {
            progress: Some(&cb),
            ..LoadOptions::default()
        },
    )
    .with_context(|| format!("loading {}", list.display()))?;
    pb.finish_and_clear();
    Ok(clips)
}

/// Prints training progress: a bar per epoch on a terminal, else a line at
/// the first step of each epoch and every 30 s; a line per epoch.
struct Reporter {
    started: Instant,
    last_print: Instant,
    bar: Option<ProgressBar>,
}

impl Reporter {
    fn on(&mut self, p: &Progress) {
        match p {
            Progress::Start {
                epoch,
                epochs,
                steps_per_epoch,
                resumed,
            } => println!(
                "start at epoch {epoch}/{epochs} ({steps_per_epoch} steps each){}",
                if *resumed { ", resumed" } else { "" }
            ),
            Progress::Step {
                epoch,
                step,
                steps,
                loss,
                learning_rate,
            } => {
                let bar = self
                    .bar
                    .get_or_insert_with(|| progress::bar(*steps as u64, ""));
                bar.set_message(format!("epoch {epoch} loss {loss:.4}"));
                bar.set_position(*step as u64 + 1);
                if bar.is_hidden() && (*step == 0 || self.last_print.elapsed().as_secs_f64() > 30.0)
                {
                    println!(
                        "  epoch {epoch} step {step}/{steps} loss {loss:.4} lr {learning_rate:.2e} ({:.0}s)",
                        self.started.elapsed().as_secs_f64()
                    );
                    self.last_print = Instant::now();
                }
            }
            Progress::Epoch(r) => {
                if let Some(bar) = self.bar.take() {
                    bar.finish_and_clear();
                }
                println!(
                    "epoch {} train {:.4} val mean {:.4} max {:.4} ({} windows){} {:.1}s (total {:.0}s)",
                    r.epoch,
                    r.train_loss,
                    r.val.mean,
                    r.val.max,
                    r.val.windows,
                    if r.best { " *best*" } else { "" },
                    r.seconds,
                    self.started.elapsed().as_secs_f64()
                );
            }
        }
    }
}

pub fn run(a: Args) -> Result<()> {
    let config = a.training_config();
    config.validate()?;

    let t0 = Instant::now();
    let train_clips = load(&a.data, &a.data.join("train.txt"), "train split")?;
    let val_clips = load(&a.data, &a.data.join("val.txt"), "val split")?;
    let mut train_clips = select_group(train_clips, a.train_group);
    let mut val_clips = select_group(val_clips, a.val_group);
    if let Some(n) = a.limit_clips {
        train_clips.truncate(n);
        val_clips.truncate(n.div_ceil(8));
    }
    let data = TrainingData::from_clips(&train_clips, &val_clips, &config)?;
    drop((train_clips, val_clips));
    println!(
        "data: {} train clips ({} frames, {} too short), {} val clips ({} frames), loaded in {:.1}s",
        data.train.clips.len(),
        data.train.total_frames(),
        data.train.skipped.len(),
        data.val.clips.len(),
        data.val.total_frames(),
        t0.elapsed().as_secs_f64()
    );
    println!("config: {}", serde_json::to_string(&config)?);

    let started = Instant::now();
    let mut reporter = Reporter {
        started,
        last_print: started,
        bar: None,
    };
    let max_epochs = a.max_epochs.unwrap_or(usize::MAX);
    let report = train_for(
        &config,
        &data,
        &mut |p| reporter.on(p),
        &a.out,
        a.resume,
        max_epochs,
    )
    .with_context(|| format!("training into {}", a.out.display()))?;
    println!(
        "best epoch {}: val mean {:.4} max {:.4} over {} windows; weights in {}",
        report.best_epoch,
        report.best_val.mean,
        report.best_val.max,
        report.best_val.windows,
        report.best_dir.display()
    );
    if report.history.len() < config.epochs {
        println!(
            "stopped after {} of {} epochs; run again with --resume to go on",
            report.history.len(),
            config.epochs
        );
        return Ok(());
    }

    // Validation figures of the best weights on every val frame's window (stride 1).
    let best = PhaseModel::load(&report.best_dir)?;
    let all = data.val.strided(1);
    let full = evaluate(best.module(), &data.val, &all, 256, best.device())?;
    println!(
        "best weights on all {} val windows: mean {:.4} max {:.4}",
        full.windows, full.mean, full.max
    );
    let mut card_data = CardData::bandai(&data);
    card_data.dir = Some(a.data.display().to_string());
    card_data.train_group = (a.train_group != Group::All).then(|| a.train_group.to_string());
    card_data.val_group = (a.val_group != Group::All).then(|| a.val_group.to_string());
    card_data.limit_clips = a.limit_clips;
    let command = super::command_line(std::env::args_os().skip(1));
    let card = ModelCard::new(
        command,
        &config,
        card_data,
        &report,
        full,
        started.elapsed().as_secs_f64(),
    );
    let path = a.out.join(CARD_FILE);
    card.write(&path)?;
    println!("model card: {}", path.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_command_line_is_quoted_for_a_shell() {
        use super::super::command_line;
        use std::ffi::OsString;
        let args = ["train", "pae", "--out", "/tmp/my run", "--data", "it's"].map(OsString::from);
        assert_eq!(
            command_line(args.into_iter()),
            r"phasemp train pae --out '/tmp/my run' --data 'it'\''s'"
        );
    }
}
