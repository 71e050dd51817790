//! `phasemp inbetween IN.bvh --keys 0,30,60 -o OUT.bvh`: fills the frames
//! between key poses with the completion network (`--mode fast`) or with
//! PhaseMP's stage 3 from its answer (`--mode quality`); the keys come back
//! exactly. Frames of the input between the keys are not read.

use std::time::Instant;

use anyhow::{bail, Result};
use phasemp_fit::{learned, CancelToken, Control, InbetweenConfig};

use super::fit_io::{self, FitArgs};

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub fit: FitArgs,
    /// Key frames (0-based, increasing), comma separated.
    #[arg(long, value_delimiter = ',', conflicts_with = "every")]
    pub keys: Option<Vec<usize>>,
    /// Keys every N frames (0, N, 2N, …) and the last frame.
    #[arg(long)]
    pub every: Option<usize>,
}

/// Key frames from `--keys` or `--every` for a motion of `frames` frames.
pub fn key_frames(a: &Args, frames: usize) -> Result<Vec<usize>> {
    match (&a.keys, a.every) {
        (Some(k), _) => Ok(k.clone()),
        (None, Some(0)) => bail!("--every must be ≥ 1"),
        (None, Some(n)) => {
            let mut k: Vec<usize> = (0..frames).step_by(n).collect();
            if k.last() != Some(&(frames - 1)) {
                k.push(frames - 1);
            }
            Ok(k)
        }
        (None, None) => bail!("give the key frames: --keys 0,30,60 or --every 30"),
    }
}

pub fn run(a: Args) -> Result<()> {
    let input = fit_io::read(&a.fit)?;
    let keys = key_frames(&a, input.canonical.frames())?;
    let models = a.fit.prior.models()?;
    let mut config = InbetweenConfig::default();
    config.stage3.schedule = a.fit.prior.schedule(config.stage3.schedule)?;
    let cancel = CancelToken::new();
    let mut bar = fit_io::bar("in-betweening");
    let started = Instant::now();
    let out = learned::inbetween(
        &models,
        &models.network,
        &input.canonical,
        &keys,
        a.fit.prior.mode,
        &config,
        &mut Control {
            cancel: Some(&cancel),
            progress: Some(&mut bar),
        },
    )?;
    println!(
        "{} keys over {} frames ({})",
        keys.len(),
        input.canonical.frames(),
        a.fit.prior.describe(&models)
    );
    fit_io::report(&out, a.fit.json.as_deref(), started.elapsed().as_secs_f64())?;
    fit_io::write(&out.motion, &input, &a.fit.out)
}
