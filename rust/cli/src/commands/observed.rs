//! `phasemp fill | track | lift2d OBS.json -o OUT.bvh`: a body fitted to 3D
//! joint positions with gaps (fill), to sparse trackers (track) or to 2D
//! keypoints seen by a camera (lift2d). The file formats are documented in
//! `phasemp_fit::formats` and the README.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Result};
use phasemp_fit::formats::{read_keypoints, read_positions};
use phasemp_fit::tasks::{stage1_only, ObservedConfig, ObservedTask};
use phasemp_fit::{learned, CancelToken, Control};
use phasemp_motion::bvh::{self, WriteOptions};
use phasemp_motion::retarget;

use super::fit_io;
use crate::input::read_bvh;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The observations: a JSON file of 3D joint positions (fill, track) or
    /// 2D keypoints with a camera (lift2d).
    pub input: PathBuf,
    /// Output BVH file (the canonical skeleton, or --skeleton's).
    #[arg(long, short)]
    pub out: PathBuf,
    /// Write the result on this BVH file's skeleton (any rig a bone-map preset knows).
    #[arg(long)]
    pub skeleton: Option<PathBuf>,
    /// Stop after stage 1 (alignment and smoothness, no network, no prior).
    #[arg(long)]
    pub stage1: bool,
    #[command(flatten)]
    pub prior: fit_io::PriorArgs,
    /// Write per-frame diagnostics (contacts, per-clip energies) as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

pub fn run(a: Args, task: ObservedTask) -> Result<()> {
    if a.out == a.input {
        bail!("--out must not be the input file ({})", a.input.display());
    }
    fit_io::writable(&a.out)?;
    if let Some(json) = &a.json {
        fit_io::writable(json)?;
    }
    let (obs, fps) = match task {
        ObservedTask::Lift2d => read_keypoints(&a.input)?,
        ObservedTask::Fill | ObservedTask::Track => read_positions(&a.input)?,
    };
    if (fps - 30.0).abs() > 1e-3 {
        bail!(
            "{} runs at {fps} fps; the networks work at 30 fps: resample the observations first",
            a.input.display()
        );
    }
    let target = match &a.skeleton {
        Some(path) => Some(read_bvh(path, None)?),
        None => None,
    };
    let mut config = ObservedConfig::for_task(task);
    config.stage3.schedule = a.prior.schedule(config.stage3.schedule)?;
    let cancel = CancelToken::new();
    let mut bar = fit_io::bar(match task {
        ObservedTask::Fill => "filling",
        ObservedTask::Track => "tracking",
        ObservedTask::Lift2d => "lifting",
    });
    let started = Instant::now();
    let mut control = Control {
        cancel: Some(&cancel),
        progress: Some(&mut bar),
    };
    let motion = if a.stage1 {
        let m = stage1_only(&obs, fps, &config.stage1, &mut control)?;
        println!(
            "{} frames, stage 1 only, in {:.2} s",
            m.frames(),
            started.elapsed().as_secs_f64()
        );
        m
    } else {
        let models = a.prior.models()?;
        // Markers (fill) carry noise; trackers do not; keypoints read their confidences.
        let noisy = task == ObservedTask::Fill;
        let out = learned::fit_observed(
            &models,
            &models.network,
            &obs,
            fps,
            noisy,
            a.prior.mode,
            &config,
            &mut control,
        )?;
        println!(
            "{} frames ({})",
            out.motion.frames(),
            a.prior.describe(&models)
        );
        fit_io::report(&out, a.json.as_deref(), started.elapsed().as_secs_f64())?;
        out.motion
    };
    let (written, scale) = match target {
        Some((reference, preset)) => {
            let unit = preset.map_or(0.01, |p| p.default_scale());
            (
                retarget::from_canonical(&motion, reference.skeleton.clone())?,
                1.0 / unit,
            )
        }
        None => (motion, 100.0),
    };
    bvh::write_file(
        &a.out,
        &written,
        &WriteOptions {
            scale,
            ..WriteOptions::default()
        },
    )?;
    println!(
        "wrote {} ({} frames at {} fps, {} joints)",
        a.out.display(),
        written.frames(),
        written.fps,
        written.joints()
    );
    Ok(())
}
