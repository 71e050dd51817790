//! Trains the PAE on Bandai `train.txt`, validating on `val.txt`.
//!
//! ```text
//! cargo run --release -p phasemp-pae --example train -- \
//!     --data ../shared/data/bandai --out /tmp/pae-train [--epochs 40] [--windows 12288] \
//!     [--batch 64] [--lr 2e-3] [--seed 0] [--val-stride 10] [--resume] [--max-epochs N] [--limit-clips N]
//! ```
//! `--train-group G` / `--val-group G` keep only some clips of each split, for
//! the BENCHMARKS `phase` table: `A` (locomotion: walk, walk-turn-left,
//! walk-turn-right, run, dash, walk-back), `B` (every other content),
//! `half-even` / `half-odd` (every other clip of each content, in list order),
//! `all` (default).
//!
//! Checkpoints and the best weights go to `--out` (see `phasemp_pae::training`);
//! at the end `--out/model_card.json` records the data, the command and the
//! validation figures.

use std::path::PathBuf;
use std::time::Instant;

use phasemp_motion::dataset::{load_clips, Clip, LoadOptions};
use phasemp_pae::data::TrainingData;
use phasemp_pae::training::{evaluate, train_for, Progress};
use phasemp_pae::{PaeConfig, PhaseModel, TrainingConfig};

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

/// Locomotion contents: BENCHMARKS `phase` group A.
const GROUP_A: [&str; 6] = ["walk", "walk-turn-left", "walk-turn-right", "run", "dash", "walk-back"];

fn select_group(clips: Vec<Clip>, group: &str) -> Result<Vec<Clip>, Box<dyn std::error::Error>> {
    let content = |c: &Clip| c.labels.as_ref().map(|l| l.content.clone()).unwrap_or_default();
    Ok(match group {
        "all" => clips,
        "A" => clips.into_iter().filter(|c| GROUP_A.contains(&content(c).as_str())).collect(),
        "B" => clips.into_iter().filter(|c| !GROUP_A.contains(&content(c).as_str())).collect(),
        "half-even" | "half-odd" => {
            let keep = usize::from(group == "half-odd");
            let mut seen: std::collections::HashMap<String, usize> = Default::default();
            clips
                .into_iter()
                .filter(|c| {
                    let n = seen.entry(content(c)).or_insert(0);
                    *n += 1;
                    (*n - 1) % 2 == keep
                })
                .collect()
        }
        other => return Err(format!("unknown group '{other}' (all, A, B, half-even, half-odd)").into()),
    })
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let get = |name: &str| args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).cloned();
    let flag = |name: &str| args.iter().any(|a| a == name);
    const KNOWN: [&str; 13] = [
        "--data", "--out", "--epochs", "--windows", "--batch", "--lr", "--seed", "--val-stride", "--resume", "--max-epochs", "--limit-clips",
        "--train-group", "--val-group",
    ];
    if let Some(a) = args.iter().find(|a| a.starts_with("--") && !KNOWN.contains(&a.as_str())) {
        return Err(format!("unknown option {a}").into());
    }
    let data_dir = PathBuf::from(get("--data").unwrap_or_else(|| "../shared/data/bandai".into()));
    let out = PathBuf::from(get("--out").unwrap_or_else(|| "/tmp/pae-train".into()));
    let mut config = TrainingConfig::new(PaeConfig::new());
    if let Some(v) = get("--epochs") {
        config.epochs = v.parse()?;
    }
    if let Some(v) = get("--windows") {
        config.windows_per_epoch = v.parse()?;
    }
    if let Some(v) = get("--batch") {
        config.batch_size = v.parse()?;
    }
    if let Some(v) = get("--lr") {
        config.learning_rate = v.parse()?;
    }
    if let Some(v) = get("--val-stride") {
        config.val_stride = v.parse()?;
    }
    if let Some(v) = get("--seed") {
        config.seed = v.parse()?;
    }
    let max_epochs: usize = get("--max-epochs").map(|v| v.parse()).transpose()?.unwrap_or(usize::MAX);
    let limit: Option<usize> = get("--limit-clips").map(|v| v.parse()).transpose()?;

    let t0 = Instant::now();
    let opts = LoadOptions::default();
    let mut train_clips = load_clips(&data_dir, &data_dir.join("train.txt"), &opts)?;
    let mut val_clips = load_clips(&data_dir, &data_dir.join("val.txt"), &opts)?;
    train_clips = select_group(train_clips, &get("--train-group").unwrap_or_else(|| "all".into()))?;
    val_clips = select_group(val_clips, &get("--val-group").unwrap_or_else(|| "all".into()))?;
    if let Some(n) = limit {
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
    let mut last_print = Instant::now();
    let mut progress = |p: &Progress| match p {
        Progress::Start { epoch, epochs, steps_per_epoch, resumed } => {
            println!("start at epoch {epoch}/{epochs} ({steps_per_epoch} steps each){}", if *resumed { ", resumed" } else { "" })
        }
        Progress::Step { epoch, step, steps, loss, learning_rate } => {
            if last_print.elapsed().as_secs_f64() > 30.0 || *step == 0 {
                println!(
                    "  epoch {epoch} step {step}/{steps} loss {loss:.4} lr {learning_rate:.2e} ({:.0}s)",
                    started.elapsed().as_secs_f64()
                );
                last_print = Instant::now();
            }
        }
        Progress::Epoch(r) => println!(
            "epoch {} train {:.4} val mean {:.4} max {:.4} ({} windows){} {:.1}s (total {:.0}s)",
            r.epoch,
            r.train_loss,
            r.val.mean,
            r.val.max,
            r.val.windows,
            if r.best { " *best*" } else { "" },
            r.seconds,
            started.elapsed().as_secs_f64()
        ),
    };
    let report = train_for(&config, &data, &mut progress, &out, flag("--resume"), max_epochs)?;
    println!(
        "best epoch {}: val mean {:.4} max {:.4} over {} windows; weights in {}",
        report.best_epoch,
        report.best_val.mean,
        report.best_val.max,
        report.best_val.windows,
        report.best_dir.display()
    );
    if report.history.len() < config.epochs {
        println!("stopped after {} of {} epochs; run again with --resume to go on", report.history.len(), config.epochs);
        return Ok(());
    }

    // Validation figures of the best weights on every val frame's window (stride 1).
    let best = PhaseModel::load(&report.best_dir)?;
    let all = data.val.strided(1);
    let full = evaluate(best.module(), &data.val, &all, 256, best.device())?;
    println!("best weights on all {} val windows: mean {:.4} max {:.4}", full.windows, full.mean, full.max);
    let command = format!("cargo run --release -p phasemp-pae --example train -- {}", args.join(" "));
    let card = serde_json::json!({
        "model": "PhaseMP periodic autoencoder (PAE, DeepPhase-style)",
        "data": {
            "train": "Bandai Namco Research Motion datasets 1 and 2, train.txt",
            "val": "val.txt",
            "train_clips": data.train.clips.len(),
            "train_frames": data.train.total_frames(),
            "val_clips": data.val.clips.len(),
            "val_frames": data.val.total_frames(),
        },
        "licence": "CC BY-NC 4.0 (inherited from the Bandai Namco Research Motion datasets; non-commercial use, attribution required)",
        "command": command,
        "config": config,
        "validation": {
            "metric": "per-window mean squared reconstruction error in normalised input units; mean and max over windows",
            "val_stride": config.val_stride,
            "best_epoch": report.best_epoch,
            "mean": report.best_val.mean,
            "max": report.best_val.max,
            "windows": report.best_val.windows,
            "all_frames": { "mean": full.mean, "max": full.max, "windows": full.windows },
        },
        "history": report.history,
        "training_seconds": started.elapsed().as_secs_f64(),
        "machine": format!("{} CPU threads, burn flex backend", std::thread::available_parallelism().map(|n| n.get()).unwrap_or(0)),
    });
    std::fs::write(out.join("model_card.json"), serde_json::to_string_pretty(&card)?)?;
    println!("model card: {}", out.join("model_card.json").display());
    Ok(())
}
