//! `phasemp train <network>`: training PhaseMP's networks, one module per network.

pub mod completion;
pub mod pae;
pub mod prior;

use std::ffi::OsString;

use anyhow::Result;

#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub command: TrainCommand,
}

/// The networks `phasemp train` trains.
#[derive(clap::Subcommand)]
pub enum TrainCommand {
    /// Train the periodic autoencoder (PAE) on train.txt, validating on val.txt.
    Pae(pae::Args),
    /// Train the motion prior (phase-conditioned CVAE; --no-phase for the ablation).
    Prior(prior::Args),
    /// Train the completion network (every task from one model; --no-phase for the ablation,
    /// --init shipped to fine-tune on your own data).
    Completion(completion::Args),
}

pub fn run(a: Args) -> Result<()> {
    match a.command {
        TrainCommand::Pae(a) => pae::run(a),
        TrainCommand::Prior(a) => prior::run(a),
        TrainCommand::Completion(a) => completion::run(a),
    }
}

/// This process's command line as `phasemp …`, quoted for a POSIX shell.
pub(crate) fn command_line(args: impl Iterator<Item = OsString>) -> String {
    let quote = |a: String| {
        if !a.is_empty()
            && a.chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c))
        {
            a
        } else {
            format!("'{}'", a.replace('\'', r"'\''"))
        }
    };
    std::iter::once("phasemp".to_string())
        .chain(args.map(|a| quote(a.to_string_lossy().into_owned())))
        .collect::<Vec<_>>()
        .join(" ")
}
