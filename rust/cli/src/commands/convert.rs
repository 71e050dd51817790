//! `phasemp convert IN.bvh OUT.bvh`: retarget by bone map and resample.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{bail, Context, Result};
use phasemp_motion::bvh::{self, ReadOptions, WriteOptions};
use phasemp_motion::resample::resample;
use phasemp_motion::retarget::{self, canonical, BoneMap, Preset};
use phasemp_motion::Skeleton;

use crate::input::read_bvh;

#[derive(clap::Args)]
pub struct Args {
    /// Input BVH (.bvh or .bvh.gz).
    pub input: PathBuf,
    /// Output BVH (.bvh, or .bvh.gz to compress).
    pub output: PathBuf,
    /// Target skeleton: `canonical` (PhaseMP's T-pose skeleton), `none` (keep the
    /// input's skeleton), or a BVH file whose skeleton to use.
    #[arg(long, default_value = "canonical")]
    pub to: String,
    /// Bone map from the input's bones to the target's joints: a preset name
    /// (bandai, lafan1, cmu, mixamo, rigify, smpl) or a JSON file. Default: detect.
    #[arg(long)]
    pub map: Option<String>,
    /// Resample to this frame rate (frames per second).
    #[arg(long)]
    pub fps: Option<f32>,
    /// Input length unit in metres (0.01 for centimetres); default: the
    /// detected preset's unit.
    #[arg(long)]
    pub scale: Option<f32>,
    /// Output length unit in metres.
    #[arg(long, default_value_t = 0.01)]
    pub out_scale: f32,
}

pub fn run(a: Args) -> Result<()> {
    let (motion, detected) = read_bvh(&a.input, a.scale)?;
    let target: Option<Arc<Skeleton>> = match a.to.as_str() {
        "none" => None,
        "canonical" => Some(canonical::skeleton()),
        path => {
            let t = bvh::read_file(path.as_ref(), &ReadOptions { scale: a.out_scale })
                .with_context(|| format!("reading the target skeleton from {path}"))?;
            Some(t.skeleton)
        }
    };
    let mut out = match target {
        None => motion,
        Some(target) => {
            let map = match a.map.as_deref() {
                Some(name) => match Preset::parse(name) {
                    Some(p) => p.bone_map(),
                    None => {
                        let text = std::fs::read_to_string(name)
                            .with_context(|| format!("'{name}' is neither a preset nor a readable bone-map file"))?;
                        BoneMap::from_json(&text)?
                    }
                },
                None => match detected {
                    Some(p) => {
                        eprintln!("bone map: detected preset '{}'", p.name());
                        p.bone_map()
                    }
                    None => bail!(
                        "no bone-map preset matches {}; pass --map with a preset name or a JSON map",
                        a.input.display()
                    ),
                },
            };
            retarget::retarget(&motion, &map, target)?
        }
    };
    if let Some(fps) = a.fps {
        out = resample(&out, fps)?;
    }
    bvh::write_file(
        &a.output,
        &out,
        &WriteOptions {
            scale: 1.0 / a.out_scale,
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
