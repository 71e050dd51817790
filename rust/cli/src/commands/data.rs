//! `phasemp data DIR`: makes a folder of BVH files (any rig a preset or a
//! bone map knows, any frame rate) ready for `phasemp eval` and `phasemp train`:
//! checks every clip, writes train/val/test lists and `phasemp-data.json`.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use phasemp_motion::bvh::ReadOptions;
use phasemp_motion::dataset::{
    self, DataManifest, PrepareOptions, Prepared, Split, MANIFEST_FILE, MODEL_FPS,
};
use phasemp_motion::retarget::RigMap;

use crate::progress;

/// The first line of every list `phasemp data` writes; a list without it was
/// made by hand and is not replaced unless `--force`.
const MARK: &str = "written by `phasemp data`";

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Folder of .bvh / .bvh.gz files (searched recursively).
    pub dir: PathBuf,
    /// Bone map of the folder's rig: a preset name (bandai, lafan1, cmu, mixamo,
    /// rigify, smpl) or a JSON bone-map file. Default: detected per file.
    #[arg(long)]
    pub map: Option<String>,
    /// File length unit in metres (0.01 for centimetres). Default: the preset's unit.
    #[arg(long)]
    pub scale: Option<f32>,
    /// Share of the content groups that go to val.
    #[arg(long, default_value_t = 0.1)]
    pub val: f64,
    /// Share of the content groups that go to test.
    #[arg(long, default_value_t = 0.1)]
    pub test: f64,
    /// Clips with fewer frames than this at 30 fps are left out.
    #[arg(long, default_value_t = 31)]
    pub min_frames: usize,
    /// Check and report only; write nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// Replace train.txt / val.txt / test.txt even when they were not written by `phasemp data`.
    #[arg(long)]
    pub force: bool,
    /// Also write the report (every clip's split and frames, every rejected file and why) as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

fn manifest(a: &Args) -> Result<DataManifest> {
    let mut m = DataManifest {
        scale: a.scale,
        fps: MODEL_FPS,
        ..DataManifest::default()
    };
    match a
        .map
        .as_deref()
        .map(RigMap::from_arg)
        .transpose()
        .context("--map")?
    {
        None => {}
        Some(RigMap::Preset(p)) => m.preset = Some(p.name().to_string()),
        Some(RigMap::Map(map)) => m.bone_map = Some(map),
    }
    m.conform()?;
    Ok(m)
}

/// Refuses to replace a list the user made by hand.
fn check_lists(dir: &Path, force: bool) -> Result<()> {
    if force {
        return Ok(());
    }
    for file in ["train.txt", "val.txt", "test.txt"] {
        let path = dir.join(file);
        if let Ok(text) = std::fs::read_to_string(&path) {
            if !text.lines().next().is_some_and(|l| l.contains(MARK)) {
                bail!(
                    "{} exists and was not written by `phasemp data`; move it away or pass --force to replace it",
                    path.display()
                );
            }
        }
    }
    Ok(())
}

pub fn run(a: Args) -> Result<()> {
    if !(0.0..1.0).contains(&a.val) || !(0.0..1.0).contains(&a.test) || a.val + a.test >= 1.0 {
        bail!("--val and --test must be shares in [0, 1) that sum to less than 1");
    }
    let manifest = manifest(&a)?;
    if !a.dry_run {
        check_lists(&a.dir, a.force)?;
    }
    let files = dataset::find_bvh_files(&a.dir)
        .with_context(|| format!("looking for BVH files in {}", a.dir.display()))?;
    let pb = progress::bar(files.len() as u64, "checking");
    let cb = |done: usize, _: usize| pb.set_position(done as u64);
    let prepared = dataset::prepare_folder(
        &a.dir,
        &PrepareOptions {
            manifest: manifest.clone(),
            val: a.val,
            test: a.test,
            min_frames: a.min_frames,
            read: ReadOptions::default(),
            progress: Some(&cb),
        },
    )?;
    pb.finish_and_clear();
    summarise(&prepared);
    if let Some(path) = &a.json {
        std::fs::write(path, serde_json::to_string_pretty(&prepared)? + "\n")
            .with_context(|| format!("writing {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    if prepared.clips.is_empty() {
        bail!(
            "no usable clip in {}: see the reasons above",
            a.dir.display()
        );
    }
    if a.dry_run {
        println!("dry run: nothing written (without --dry-run: train.txt, val.txt, test.txt and {MANIFEST_FILE})");
        return Ok(());
    }
    for path in dataset::write_lists(&a.dir, &prepared, &manifest)? {
        println!("wrote {}", path.display());
    }
    println!(
        "next: phasemp eval keys --data {0}   |   phasemp train prior --data {0} --out runs/prior",
        a.dir.display()
    );
    Ok(())
}

fn summarise(p: &Prepared) {
    for (name, why) in &p.rejected {
        eprintln!("left out {name}: {why}");
    }
    for split in [Split::Train, Split::Val, Split::Test] {
        let clips: Vec<_> = p.clips.iter().filter(|c| c.split == split).collect();
        let mut groups: Vec<&str> = clips.iter().map(|c| c.group.as_str()).collect();
        groups.sort();
        groups.dedup();
        let frames: usize = clips.iter().map(|c| c.frames).sum();
        println!(
            "{:>5}: {} clips, {} content group{}, {} frames ({:.1} min at 30 fps)",
            format!("{split:?}").to_lowercase(),
            clips.len(),
            groups.len(),
            if groups.len() == 1 { "" } else { "s" },
            frames,
            frames as f64 / MODEL_FPS as f64 / 60.0
        );
    }
    println!(
        "{} clips usable, {} files left out",
        p.clips.len(),
        p.rejected.len()
    );
}
