//! `phasemp info FILE.bvh` (or an ASF/AMC take `FILE.amc`)

use std::path::PathBuf;

use crate::input::read_motion;
use anyhow::Result;

#[derive(clap::Args)]
pub struct Args {
    /// A BVH file (.bvh or .bvh.gz), or an ASF/AMC take (.amc, .amc.gz).
    pub file: PathBuf,
    /// The ASF skeleton of an .amc take (default: the one beside it, as CMU
    /// lays them out: 01/01.asf beside 01/01_01.amc).
    #[arg(long, value_name = "FILE.asf")]
    pub skeleton: Option<PathBuf>,
    /// File length unit in metres (0.01 for centimetres); default: the detected
    /// preset's unit.
    #[arg(long)]
    pub scale: Option<f32>,
}

pub fn run(a: Args) -> Result<()> {
    let input = read_motion(&a.file, a.skeleton.as_deref(), a.scale)?;
    let (m, preset) = (input.motion, input.preset);
    let s = &m.skeleton;
    println!("{}", a.file.display());
    println!(
        "  {} frames at {} fps ({:.2} s), {} joints",
        m.frames(),
        m.fps,
        m.duration(),
        s.len()
    );
    let rest = s.rest_positions();
    let (lo, hi) = rest.iter().fold((f32::MAX, f32::MIN), |(lo, hi), p| {
        (lo.min(p.y), hi.max(p.y))
    });
    println!("  rest pose height span: {:.3} m", hi - lo);
    match preset {
        Some(p) => println!("  bone-map preset: {}", p.name()),
        None => println!("  bone-map preset: none detected (pass --map FILE.json to convert)"),
    }
    for (i, j) in s.joints.iter().enumerate() {
        let depth = std::iter::successors(j.parent, |&p| s.joints[p].parent).count();
        let channels: Vec<&str> = j.channels.iter().map(|c| c.name()).collect();
        println!(
            "  {:>3} {}{} [{}]",
            i,
            "  ".repeat(depth),
            j.name,
            channels.join(" ")
        );
    }
    Ok(())
}
