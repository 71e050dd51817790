//! `phasemp`: the command line of PhaseMP for Blender.

mod commands;
mod input;
mod progress;

use clap::{Parser, Subcommand};

/// PhaseMP for Blender: learned human motion for repairing and completing animation.
#[derive(Parser)]
#[command(name = "phasemp", version, about, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Retarget a BVH file onto another skeleton (by bone map) and/or resample it.
    Convert(commands::convert::Args),
    /// Make a folder of BVH files (any rig, any frame rate) ready for eval and train: check every clip, write train/val/test lists.
    Data(commands::data::Args),
    /// Run one task over a folder of takes: in parallel, resumable, with a JSON report.
    Batch(commands::batch::Args),
    /// Show a BVH file's skeleton, frame rate, length and detected bone-map preset.
    Info(commands::info::Args),
    /// Run a benchmark protocol of BENCHMARKS.md on a split.
    Eval(commands::eval::Args),
    /// Speed benchmarks (BVH parsing, split loading).
    Bench(commands::bench::Args),
    /// Per-frame phase of a clip (periodic autoencoder): summary, JSON, plot.
    Phase(commands::phase::Args),
    /// Fill the frames between key poses (keys kept exactly).
    Inbetween(commands::inbetween::Args),
    /// Remove jitter and spikes from mocap.
    Denoise(commands::denoise::Args),
    /// Fit a body to 3D joint positions with occlusions and gaps (JSON in, BVH out).
    Fill(commands::observed::Args),
    /// Fit a body to sparse 3D trackers, e.g. head, hands, feet and hips (JSON in, BVH out).
    Track(commands::observed::Args),
    /// Lift 2D keypoints from a video (COCO-17 or canonical, with a camera) to 3D (JSON in, BVH out).
    Lift2d(commands::observed::Args),
    /// Train a network (`phasemp train pae`).
    Train(commands::train::Args),
}

fn main() {
    // Behave like other Unix tools when the reader of stdout goes away
    // (`phasemp info clip.bvh | head`): end quietly instead of panicking.
    #[cfg(unix)]
    // SAFETY: restoring the default action of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Convert(a) => commands::convert::run(a),
        Command::Data(a) => commands::data::run(a),
        Command::Batch(a) => commands::batch::run(a),
        Command::Info(a) => commands::info::run(a),
        Command::Eval(a) => commands::eval::run(a),
        Command::Bench(a) => commands::bench::run(a),
        Command::Phase(a) => commands::phase::run(a),
        Command::Inbetween(a) => commands::inbetween::run(a),
        Command::Denoise(a) => commands::denoise::run(a),
        Command::Fill(a) => commands::observed::run(a, phasemp_fit::tasks::ObservedTask::Fill),
        Command::Track(a) => commands::observed::run(a, phasemp_fit::tasks::ObservedTask::Track),
        Command::Lift2d(a) => commands::observed::run(a, phasemp_fit::tasks::ObservedTask::Lift2d),
        Command::Train(a) => commands::train::run(a),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

#[cfg(test)]
mod tests {
    use clap::Parser;
    use phasemp_pae::{ModelCard, PaeConfig, TrainingConfig};

    use super::{Cli, Command};
    use crate::commands::train::{pae, TrainCommand};

    fn train_pae(args: &[&str]) -> pae::Args {
        let cli = Cli::try_parse_from(["phasemp", "train", "pae"].iter().chain(args)).unwrap();
        match cli.command {
            Command::Train(t) => match t.command {
                TrainCommand::Pae(a) => a,
                _ => unreachable!(),
            },
            _ => unreachable!(),
        }
    }

    const SHIPPED_CARD: &str = include_str!("../../pae/model/model_card.json");

    #[test]
    fn train_pae_defaults_are_the_library_defaults() {
        let a = train_pae(&[]);
        assert_eq!(a.training_config(), TrainingConfig::new(PaeConfig::new()));
        assert_eq!(a.data, std::path::Path::new("../shared/data/bandai"));
        assert_eq!((a.resume, a.max_epochs, a.limit_clips), (false, None, None));
        assert_eq!(
            (a.train_group, a.val_group),
            (phasemp_pae::Group::All, phasemp_pae::Group::All)
        );
    }

    #[test]
    fn the_shipped_model_cards_command_rebuilds_its_config() {
        let card = ModelCard::from_json(SHIPPED_CARD, "model_card.json".as_ref()).unwrap();
        let flags = "--data ../shared/data/bandai --out /tmp/pae-train/run --epochs 16 --windows 6144 --val-stride 20";
        assert_eq!(card.command, format!("phasemp train pae {flags}"));
        let args: Vec<&str> = flags.split_whitespace().collect();
        let a = train_pae(&args);
        assert_eq!(a.training_config(), card.config);
        let mut expected = TrainingConfig::new(PaeConfig::new());
        expected.epochs = 16;
        expected.windows_per_epoch = 6144;
        expected.val_stride = 20;
        assert_eq!(card.config, expected);
        assert_eq!(a.out, std::path::Path::new("/tmp/pae-train/run"));
    }

    #[test]
    fn train_pae_options_reach_the_config() {
        let a = train_pae(&[
            "--epochs",
            "3",
            "--windows",
            "100",
            "--batch",
            "10",
            "--lr",
            "1e-3",
            "--seed",
            "7",
            "--val-stride",
            "5",
            "--resume",
            "--max-epochs",
            "1",
            "--limit-clips",
            "4",
            "--train-group",
            "A",
            "--val-group",
            "half-odd",
        ]);
        let c = a.training_config();
        assert_eq!(
            (
                c.epochs,
                c.windows_per_epoch,
                c.batch_size,
                c.learning_rate,
                c.seed,
                c.val_stride
            ),
            (3, 100, 10, 1e-3, 7, 5)
        );
        assert_eq!(
            (a.resume, a.max_epochs, a.limit_clips),
            (true, Some(1), Some(4))
        );
        assert_eq!(
            (a.train_group, a.val_group),
            (phasemp_pae::Group::A, phasemp_pae::Group::HalfOdd)
        );
        let bad = Cli::try_parse_from(["phasemp", "train", "pae", "--train-group", "C"]);
        let msg = bad.err().unwrap().to_string();
        assert!(msg.contains("unknown group 'C'"), "{msg}");
    }
}
