//! `phasemp convert IN.bvh OUT.bvh`: retarget by bone map and resample.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{bail, Context, Result};
use phasemp_motion::bvh::{self, WriteOptions};
use phasemp_motion::resample::resample;
use phasemp_motion::retarget::{self, canonical, BoneMap, Preset};
use phasemp_motion::Skeleton;

use crate::input::{read_bvh, read_motion};

#[derive(clap::Args)]
pub struct Args {
    /// Input BVH (.bvh or .bvh.gz), or an ASF/AMC take (.amc, .amc.gz).
    pub input: PathBuf,
    /// The ASF skeleton of an .amc input (default: the one beside it, as CMU
    /// lays them out: 01/01.asf beside 01/01_01.amc).
    #[arg(long, value_name = "FILE.asf")]
    pub skeleton: Option<PathBuf>,
    /// Output BVH (.bvh, or .bvh.gz to compress).
    pub output: PathBuf,
    /// Target skeleton: `canonical` (PhaseMP's T-pose skeleton), `none` (keep the
    /// input's skeleton), or a BVH file whose skeleton to use.
    #[arg(long, default_value = "canonical")]
    pub to: String,
    /// Bone map of the input: a preset name (bandai, lafan1, cmu, mixamo, rigify,
    /// smpl) or a JSON file from the input's bones to the target's joints.
    /// Default: the detected preset (and, for a target file, the target's preset).
    #[arg(long)]
    pub map: Option<String>,
    /// Resample to this frame rate (frames per second).
    #[arg(long)]
    pub fps: Option<f32>,
    /// Input length unit in metres (0.01 for centimetres); default: the
    /// detected preset's unit.
    #[arg(long)]
    pub scale: Option<f32>,
    /// Output length unit in metres. Default: centimetres for the canonical
    /// skeleton, else the unit the target (or, with `--to none`, the input) was read in.
    #[arg(long)]
    pub out_scale: Option<f32>,
}

/// The input's bone map onto the canonical skeleton: `--map` or the detected preset.
fn source_map(
    a: &Args,
    detected: Option<Preset>,
    motion: &phasemp_motion::Motion,
) -> Result<BoneMap> {
    Ok(match a.map.as_deref() {
        Some(name) => match Preset::parse(name) {
            Some(p) => p.bone_map_for(&motion.skeleton),
            None => {
                let text = std::fs::read_to_string(name).with_context(|| {
                    format!("'{name}' is neither a preset nor a readable bone-map file")
                })?;
                BoneMap::from_json(&text)?
            }
        },
        None => match detected {
            Some(p) => {
                eprintln!("bone map: detected preset '{}'", p.name());
                p.bone_map_for(&motion.skeleton)
            }
            None => bail!(
                "no bone-map preset matches {}; pass --map with a preset name or a JSON map",
                a.input.display()
            ),
        },
    })
}

pub fn run(a: Args) -> Result<()> {
    let input = read_motion(&a.input, a.skeleton.as_deref(), a.scale)?;
    let (motion, detected) = (input.motion, input.preset);
    let unit_of = |scale: Option<f32>, preset: Option<Preset>| {
        scale.unwrap_or_else(|| preset.map_or(0.01, |p| p.default_scale()))
    };
    let mut out_unit = 0.01;
    let mut out = match a.to.as_str() {
        "none" => {
            out_unit = input.unit;
            motion
        }
        "canonical" => retarget::retarget(
            &motion,
            &source_map(&a, detected, &motion)?,
            canonical::skeleton(),
        )?,
        path => {
            let (rig, rig_preset) = read_bvh(path.as_ref(), None)
                .with_context(|| format!("reading the target skeleton from {path}"))?;
            let target: Arc<Skeleton> = rig.skeleton;
            out_unit = unit_of(None, rig_preset);
            // With a JSON map, it names the input's bones and the target's joints.
            if let Some(name) = a.map.as_deref().filter(|n| Preset::parse(n).is_none()) {
                let text = std::fs::read_to_string(name)
                    .with_context(|| format!("reading the bone map {name}"))?;
                retarget::retarget(&motion, &BoneMap::from_json(&text)?, target)?
            } else {
                // Otherwise go through the canonical skeleton: input → canonical by the
                // input's preset, canonical → target by the target's preset read backwards.
                let Some(rig_preset) = rig_preset else {
                    bail!("no bone-map preset matches the target {path}; pass --map with a JSON map from the input's bones to the target's joints");
                };
                let canon = retarget::retarget(
                    &motion,
                    &source_map(&a, detected, &motion)?,
                    canonical::skeleton(),
                )?;
                let back = rig_preset.bone_map_for(&target).inverse();
                retarget::retarget(&canon, &back, target)?
            }
        }
    };
    if let Some(fps) = a.fps {
        out = resample(&out, fps)?;
    }
    bvh::write_file(
        &a.output,
        &out,
        &WriteOptions {
            scale: 1.0 / a.out_scale.unwrap_or(out_unit),
            ..WriteOptions::default()
        },
    )?;
    println!(
        "wrote {} ({} frames at {} fps, {} joints)",
        a.output.display(),
        out.frames(),
        out.fps,
        out.joints()
    );
    Ok(())
}
