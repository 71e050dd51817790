//! `phasemp info FILE.bvh`

use std::path::PathBuf;

use anyhow::Result;
use phasemp_motion::bvh::{self, ReadOptions};
use phasemp_motion::retarget::Preset;

#[derive(clap::Args)]
pub struct Args {
    /// A BVH file (.bvh or .bvh.gz).
    pub file: PathBuf,
    /// File length unit in metres (0.01 for centimetres).
    #[arg(long, default_value_t = 0.01)]
    pub scale: f32,
}

pub fn run(a: Args) -> Result<()> {
    let m = bvh::read_file(&a.file, &ReadOptions { scale: a.scale })?;
    let s = &m.skeleton;
    println!("{}", a.file.display());
    println!(
        "  {} frames at {} fps ({:.2} s), {} joints",
        m.frames(),
        m.fps,
        m.duration(),
        s.len()
    );
    match Preset::detect(s) {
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
