//! `phasemp denoise IN.bvh -o OUT.bvh`: removes jitter and spikes from
//! mocap with the completion network (`--mode fast`; Butterworth where the
//! motion is unlike what it learned) or with PhaseMP's stage 3 from its
//! answer and from the low-passed input (`--mode quality`).

use std::time::Instant;

use anyhow::Result;
use phasemp_fit::{learned, CancelToken, Control, DenoiseConfig};

use super::fit_io::{self, FitArgs};

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub fit: FitArgs,
}

pub fn run(a: Args) -> Result<()> {
    let input = fit_io::read(&a.fit)?;
    let models = a.fit.prior.models()?;
    let mut config = DenoiseConfig::default();
    config.stage3.schedule = a.fit.prior.schedule(config.stage3.schedule)?;
    let cancel = CancelToken::new();
    let mut bar = fit_io::bar("denoising");
    let started = Instant::now();
    let out = learned::denoise(
        &models,
        &models.network,
        &input.canonical,
        a.fit.prior.mode,
        &config,
        &mut Control {
            cancel: Some(&cancel),
            progress: Some(&mut bar),
        },
    )?;
    println!(
        "{} frames ({})",
        input.canonical.frames(),
        a.fit.prior.describe(&models)
    );
    fit_io::report(&out, a.fit.json.as_deref(), started.elapsed().as_secs_f64())?;
    fit_io::write(&out.motion, &input, &a.fit.out)
}
