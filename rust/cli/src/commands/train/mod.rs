//! `phasemp train <network>`: training PhaseMP's networks, one module per network.

pub mod pae;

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
}

pub fn run(a: Args) -> Result<()> {
    match a.command {
        TrainCommand::Pae(a) => pae::run(a),
    }
}
