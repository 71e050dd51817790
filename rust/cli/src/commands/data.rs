//! `phasemp data DIR`: makes a folder of motion files (BVH, or CMU's ASF/AMC;
//! any rig a preset or a bone map knows, any frame rate) ready for `phasemp
//! eval` and `phasemp train`: checks every clip, names every file it does not
//! use and why, writes train/val/test lists and `phasemp-data.json`.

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
    /// Folder of .bvh / .bvh.gz files and .amc / .amc.gz takes with their .asf
    /// (searched recursively).
    pub dir: PathBuf,
    /// The ASF skeleton of .amc takes that have none beside them (CMU keeps
    /// 01/01.asf beside 01/01_01.amc); saved in phasemp-data.json.
    #[arg(long, value_name = "FILE.asf")]
    pub skeleton: Option<PathBuf>,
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
    /// Split take by take instead of by content group (done anyway when the
    /// groups are too few to fill both train and val).
    #[arg(long)]
    pub by_take: bool,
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
    let skeleton = match &a.skeleton {
        None => None,
        Some(p) => {
            if !p.is_file() {
                bail!("--skeleton {}: no such file", p.display());
            }
            // Relative to the data folder when it lies inside it.
            let abs = std::fs::canonicalize(p).with_context(|| p.display().to_string())?;
            let dir = std::fs::canonicalize(&a.dir).with_context(|| a.dir.display().to_string())?;
            Some(abs.strip_prefix(&dir).map(Path::to_path_buf).unwrap_or(abs))
        }
    };
    let mut m = DataManifest {
        scale: a.scale,
        fps: MODEL_FPS,
        skeleton,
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
    let files = dataset::find_motion_files(&a.dir)
        .with_context(|| format!("looking for motion files in {}", a.dir.display()))?;
    let pb = progress::bar(files.len() as u64, "checking");
    let cb = |done: usize, _: usize| pb.set_position(done as u64);
    let prepared = dataset::prepare_folder(
        &a.dir,
        &PrepareOptions {
            manifest: manifest.clone(),
            val: a.val,
            test: a.test,
            min_frames: a.min_frames,
            by_take: a.by_take,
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
    let eval_list = if prepared.list(Split::Val).is_empty() {
        // One take only: nothing to hold out.
        println!("val is empty (one usable take); the next step evaluates on train.txt");
        " --list train.txt"
    } else {
        ""
    };
    println!(
        "next: phasemp eval keys --data {0}{eval_list}   |   phasemp train prior --data {0} --out runs/prior",
        a.dir.display()
    );
    Ok(())
}

/// The files not used, one line each; many of one kind (e.g. the label files
/// beside every take) share a line that names the first few, and the JSON
/// report (`--json`) names them all.
fn report_ignored(ignored: &[(String, String)]) {
    const EACH: usize = 8;
    let mut by_reason: Vec<(&str, Vec<&str>)> = Vec::new();
    for (name, why) in ignored {
        match by_reason.iter_mut().find(|(w, _)| *w == why.as_str()) {
            Some((_, names)) => names.push(name),
            None => by_reason.push((why, vec![name])),
        }
    }
    for (why, names) in by_reason {
        if names.len() <= EACH {
            for n in names {
                eprintln!("not used {n}: {why}");
            }
        } else {
            eprintln!(
                "not used: {} files, {}, …: {why} (--json FILE names them all)",
                names.len(),
                names[..3].join(", ")
            );
        }
    }
}

fn summarise(p: &Prepared) {
    for (name, why) in &p.rejected {
        eprintln!("left out {name}: {why}");
    }
    report_ignored(&p.ignored);
    if let Some(why) = &p.by_take {
        println!("split take by take, not by content group: {why}; takes of one content can then sit in train and val, so val figures can flatter a model");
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
    let amc = p
        .clips
        .iter()
        .filter(|c| phasemp_motion::asf::is_amc_name(Path::new(&c.name)))
        .count();
    println!(
        "{} clips usable ({} BVH, {} AMC), {} motion files left out, {} other files not used",
        p.clips.len(),
        p.clips.len() - amc,
        amc,
        p.rejected.len(),
        p.ignored.len()
    );
}
