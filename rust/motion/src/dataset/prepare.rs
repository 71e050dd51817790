//! Making a data folder of any BVH files ready for `eval` and `train`:
//! every clip checked (it reads, maps onto the canonical joints, is long
//! enough), and deterministic train / val / test lists.
//!
//! Takes of one content stay in one split, as BENCHMARKS.md keeps Bandai's
//! styles apart: a clip's *group* is its Bandai content and style
//! (`dataset-1_walk_proud_003` → `dataset-1_walk_proud`), or for other names
//! its folder and file stem without the trailing take number
//! (`subject01/walk_fwd_003.bvh` → `subject01/walk_fwd`, `Walking (2).bvh` →
//! `Walking`). Each group goes to a split by a hash of its name alone, so the
//! lists do not depend on the order files are found in, and adding files never
//! moves a group that was already listed.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use super::clip::{fold_root_into_child, Labels};
use super::conform::{Conform, DataManifest, MANIFEST_FILE};
use crate::bvh::ReadOptions;
use crate::error::{MotionError, Result};
use crate::{asf, formats};

/// Which split a clip goes to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Split {
    Train,
    Val,
    Test,
}

/// Options of [`prepare_folder`].
pub struct PrepareOptions<'a> {
    /// How the folder's clips map; saved as `phasemp-data.json`.
    pub manifest: DataManifest,
    /// Shares of the groups that go to val and test (hash thresholds).
    pub val: f64,
    pub test: f64,
    /// Clips shorter than this (after resampling) are left out.
    pub min_frames: usize,
    /// Split take by take instead of by content group (see [`Prepared::by_take`]).
    pub by_take: bool,
    /// BVH unit when the manifest names none and no preset is detected.
    pub read: ReadOptions,
    /// Called with (files checked, files in all).
    pub progress: Option<&'a (dyn Fn(usize, usize) + Sync)>,
}

impl Default for PrepareOptions<'_> {
    fn default() -> Self {
        PrepareOptions {
            manifest: DataManifest::default(),
            val: 0.1,
            test: 0.1,
            min_frames: 31,
            by_take: false,
            read: ReadOptions::default(),
            progress: None,
        }
    }
}

/// One listed clip.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PreparedClip {
    /// Path relative to the data folder, `/`-separated.
    pub name: String,
    pub group: String,
    pub split: Split,
    /// Frames after resampling to the manifest's rate.
    pub frames: usize,
}

/// What [`prepare_folder`] found.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Prepared {
    pub clips: Vec<PreparedClip>,
    /// Motion files left out, with the reason.
    pub rejected: Vec<(String, String)>,
    /// Every other file that is not used, with the reason (formats that are not
    /// read, skeletons no take uses, files that are not motion).
    pub ignored: Vec<(String, String)>,
    /// Why the clips were split take by take rather than by content group
    /// (`--by-take`, or too few groups to fill train and val); `None` when
    /// split by group.
    pub by_take: Option<String>,
}

impl Prepared {
    /// The clip names of one split, in name order.
    pub fn list(&self, split: Split) -> Vec<&str> {
        self.clips
            .iter()
            .filter(|c| c.split == split)
            .map(|c| c.name.as_str())
            .collect()
    }
}

/// Every `.bvh` / `.bvh.gz` file under `dir` (recursively), relative to it,
/// `/`-separated, in name order.
pub fn find_bvh_files(dir: &Path) -> Result<Vec<String>> {
    Ok(all_files(dir)?
        .into_iter()
        .filter(|f| is_bvh_name(Path::new(f)))
        .collect())
}

/// Every motion file that is read ([`formats::is_motion_name`]: BVH and AMC
/// takes) under `dir` (recursively), relative to it, `/`-separated, in name
/// order.
pub fn find_motion_files(dir: &Path) -> Result<Vec<String>> {
    Ok(all_files(dir)?
        .into_iter()
        .filter(|f| formats::is_motion_name(Path::new(f)))
        .collect())
}

/// Every file under `dir` (recursively), relative to it, `/`-separated, in
/// name order.
fn all_files(dir: &Path) -> Result<Vec<String>> {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<String>) -> Result<()> {
        let entries = std::fs::read_dir(dir).map_err(|e| MotionError::io(dir, e))?;
        for entry in entries {
            let entry = entry.map_err(|e| MotionError::io(dir, e))?;
            let path = entry.path();
            let kind = entry.file_type().map_err(|e| MotionError::io(&path, e))?;
            if kind.is_dir() {
                walk(root, &path, out)?;
            } else {
                let rel = path.strip_prefix(root).unwrap_or(&path);
                out.push(rel.to_string_lossy().replace('\\', "/"));
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out)?;
    out.sort();
    Ok(out)
}

/// Files of the folder that are not motion files read, with why, except what
/// `phasemp data` itself writes and hidden files. `skeletons` are the `.asf`
/// files the takes use.
fn not_used(files: &[String], motions: &[String], skeletons: &[String]) -> Vec<(String, String)> {
    let own = ["train.txt", "val.txt", "test.txt", MANIFEST_FILE];
    let stem = |n: &str| {
        let l = n.to_ascii_lowercase();
        let l = l.strip_suffix(".gz").unwrap_or(&l).to_string();
        l.rsplit_once('.').map_or(l.clone(), |(s, _)| s.to_string())
    };
    let motion_stems: std::collections::HashSet<String> = motions.iter().map(|m| stem(m)).collect();
    files
        .iter()
        .filter(|f| !formats::is_motion_name(Path::new(f.as_str())))
        .filter(|f| {
            let base = f.rsplit('/').next().unwrap_or(f);
            !own.contains(&base) && !base.starts_with('.')
        })
        .filter(|f| !skeletons.contains(f))
        .map(|f| {
            let path = Path::new(f.as_str());
            let why = if let Some(advice) = formats::not_read(path) {
                advice.to_string()
            } else if asf::is_asf_name(path) {
                "an ASF skeleton that no .amc take here uses".to_string()
            } else if f.to_ascii_lowercase().ends_with(".json") && motion_stems.contains(&stem(f)) {
                "labels beside a take (not read: a take's group comes from its name)".to_string()
            } else {
                "not a motion file (read: .bvh, .bvh.gz, .amc, .amc.gz with its .asf)".to_string()
            };
            (f.clone(), why)
        })
        .collect()
}

/// True for `*.bvh` and `*.bvh.gz` (any case).
pub fn is_bvh_name(path: &Path) -> bool {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    name.ends_with(".bvh") || name.ends_with(".bvh.gz")
}

/// The group of a clip (see the module doc).
pub fn group_of(name: &str) -> String {
    let (folder, file) = match name.rsplit_once('/') {
        Some((d, f)) => (Some(d), f),
        None => (None, name),
    };
    let lower = file.to_ascii_lowercase();
    let stem_len = if lower.ends_with(".bvh.gz") || lower.ends_with(".amc.gz") {
        file.len() - 7
    } else if lower.ends_with(".bvh") || lower.ends_with(".amc") {
        file.len() - 4
    } else {
        file.len()
    };
    let stem = &file[..stem_len];
    let group = if Labels::from_file_name(file).is_some() {
        // dataset-N_content_style_take: drop the take.
        stem.rsplit_once('_').map_or(stem, |(g, _)| g)
    } else {
        // The trailing take number with the separators around it:
        // `walk_fwd_003`, `Walking (2)`, and for `01_01` (CMU's subject_trial)
        // the trial only. A name that is all number is its own group.
        let separator = |c: char| matches!(c, '_' | '-' | ' ' | '.' | '(' | ')');
        let trimmed = stem
            .trim_end_matches(separator)
            .trim_end_matches(|c: char| c.is_ascii_digit())
            .trim_end_matches(separator);
        if trimmed.is_empty() {
            stem
        } else {
            trimmed
        }
    };
    match folder {
        Some(d) => format!("{d}/{group}"),
        None => group.to_string(),
    }
}

/// A stable number in [0, 1) from a group name: FNV-1a (64 bits), then
/// SplitMix64's finaliser, whose avalanche spreads names that differ only in
/// their last characters (`take001x`, `take002x`) over the whole range (FNV's
/// high bits alone cluster them).
fn unit_hash(group: &str) -> f64 {
    let mut h = group.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    });
    h = (h ^ (h >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    h = (h ^ (h >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    h ^= h >> 31;
    (h >> 11) as f64 / (1u64 << 53) as f64
}

/// The split of each group: `test` below the test share, then `val`, then
/// `train`. With two groups or more, val and train are never empty: the train
/// group nearest the val band moves to val, and the reverse.
fn assign(groups: &[String], val: f64, test: f64) -> Vec<Split> {
    let u: Vec<f64> = groups.iter().map(|g| unit_hash(g)).collect();
    let mut split: Vec<Split> = u
        .iter()
        .map(|&x| {
            if x < test {
                Split::Test
            } else if x < test + val {
                Split::Val
            } else {
                Split::Train
            }
        })
        .collect();
    let count = |s: &[Split], k: Split| s.iter().filter(|&&x| x == k).count();
    let pick = |s: &[Split], k: Split, smallest: bool| {
        let of_kind = (0..groups.len()).filter(|&i| s[i] == k);
        if smallest {
            of_kind.min_by(|&a, &b| u[a].total_cmp(&u[b]))
        } else {
            of_kind.max_by(|&a, &b| u[a].total_cmp(&u[b]))
        }
    };
    if count(&split, Split::Train) == 0 {
        // The group with the largest hash (nearest the train band).
        if let Some(i) = (0..groups.len()).max_by(|&a, &b| u[a].total_cmp(&u[b])) {
            split[i] = Split::Train;
        }
    }
    if groups.len() >= 2 && val > 0.0 && count(&split, Split::Val) == 0 {
        // From train if it can spare a group (the one nearest the val band),
        // else from test.
        let from = if count(&split, Split::Train) >= 2 {
            pick(&split, Split::Train, true)
        } else {
            pick(&split, Split::Test, false)
        };
        if let Some(i) = from {
            split[i] = Split::Val;
        }
    }
    split
}

/// Checks every motion file under `dir` (BVH, and AMC takes on their ASF
/// skeleton) and assigns each usable clip a split. A file that does not read,
/// does not map onto the canonical joints, or is shorter than `min_frames` is
/// rejected with its reason; every other file that is not used is named in
/// [`Prepared::ignored`]. Clips are split by content group, or take by take
/// when asked or when the groups are too few to fill both train and val
/// ([`Prepared::by_take`]). Nothing is written.
pub fn prepare_folder(dir: &Path, opts: &PrepareOptions) -> Result<Prepared> {
    if !dir.is_dir() {
        return Err(MotionError::Dataset(format!(
            "{} is not a folder",
            dir.display()
        )));
    }
    let conform: Conform = opts.manifest.conform()?;
    let skeleton = opts.manifest.skeleton_in(dir);
    let all = all_files(dir)?;
    let files: Vec<String> = all
        .iter()
        .filter(|f| formats::is_motion_name(Path::new(f.as_str())))
        .cloned()
        .collect();
    if files.is_empty() {
        let others: Vec<String> = not_used(&all, &[], &[])
            .into_iter()
            .filter(|(f, _)| formats::not_read(Path::new(f)).is_some())
            .map(|(f, why)| format!("{f}: {why}"))
            .collect();
        return Err(MotionError::Dataset(format!(
            "no .bvh, .bvh.gz, .amc or .amc.gz files under {}{}",
            dir.display(),
            if others.is_empty() {
                String::new()
            } else {
                format!("; {}", others.join("; "))
            }
        )));
    }
    let done = AtomicUsize::new(0);
    let checked: Vec<std::result::Result<(usize, Option<PathBuf>), String>> = files
        .par_iter()
        .map(|name| {
            let r = check(&dir.join(name), skeleton.as_deref(), &conform, opts);
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            if let Some(p) = opts.progress {
                p(n, files.len());
            }
            r
        })
        .collect();
    let mut kept = Vec::new();
    let mut rejected = Vec::new();
    let mut skeletons: Vec<String> = Vec::new();
    for (name, r) in files.iter().cloned().zip(checked) {
        match r {
            Ok((frames, asf)) => {
                if let Some(rel) = asf.as_deref().and_then(|a| a.strip_prefix(dir).ok()) {
                    skeletons.push(rel.to_string_lossy().replace('\\', "/"));
                }
                kept.push((name, frames));
            }
            Err(why) => rejected.push((name, why)),
        }
    }
    // A skeleton counts as used when a take reads on it, or would but failed
    // for another reason.
    for (name, _) in &rejected {
        let path = dir.join(name);
        if asf::is_amc_name(&path) {
            if let Some(rel) = skeleton
                .clone()
                .or_else(|| asf::skeleton_beside(&path).ok())
                .as_deref()
                .and_then(|a| a.strip_prefix(dir).ok().map(|r| r.to_path_buf()))
            {
                skeletons.push(rel.to_string_lossy().replace('\\', "/"));
            }
        }
    }
    skeletons.sort();
    skeletons.dedup();
    let ignored = not_used(&all, &files, &skeletons);

    let group_names: Vec<String> = kept.iter().map(|(n, _)| group_of(n)).collect();
    let mut groups = group_names.clone();
    groups.sort();
    groups.dedup();
    let by_take = if opts.by_take {
        Some("asked for (--by-take)".to_string())
    } else if groups.len() < 2 && kept.len() >= 2 && opts.val > 0.0 {
        Some(format!(
            "all {} takes fall in one content group ({}), which cannot fill both train and val",
            kept.len(),
            groups.first().map_or("", |g| g.as_str())
        ))
    } else {
        None
    };
    let keys: Vec<String> = if by_take.is_some() {
        let mut k: Vec<String> = kept.iter().map(|(n, _)| n.clone()).collect();
        k.sort();
        k
    } else {
        groups
    };
    let splits = assign(&keys, opts.val, opts.test);
    let clips = kept
        .into_iter()
        .zip(group_names)
        .map(|((name, frames), group)| {
            let key = if by_take.is_some() { &name } else { &group };
            let i = keys.binary_search(key).expect("every key was listed");
            PreparedClip {
                split: splits[i],
                name,
                group,
                frames,
            }
        })
        .collect();
    Ok(Prepared {
        clips,
        rejected,
        ignored,
        by_take,
    })
}

/// Frames of one file once conformed and the skeleton file it was read on, or
/// why it cannot be used.
fn check(
    path: &Path,
    skeleton: Option<&Path>,
    conform: &Conform,
    opts: &PrepareOptions,
) -> std::result::Result<(usize, Option<PathBuf>), String> {
    let read = formats::read(path, skeleton, &opts.read).map_err(|e| e.to_string())?;
    let motion = fold_root_into_child(&read.motion).map_err(|e| e.to_string())?;
    let motion = conform
        .apply_declared(motion, opts.read.scale, read.unit)
        .map_err(|e| e.to_string())?;
    let frames = motion.frames();
    if frames < opts.min_frames {
        return Err(format!(
            "{frames} frames at {} fps; at least {} are needed",
            conform.fps, opts.min_frames
        ));
    }
    Ok((frames, read.skeleton))
}

/// Writes `train.txt`, `val.txt`, `test.txt` and `phasemp-data.json` into
/// `dir`; returns the paths written. Lists that exist are replaced.
pub fn write_lists(
    dir: &Path,
    prepared: &Prepared,
    manifest: &DataManifest,
) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    for (split, file) in [
        (Split::Train, "train.txt"),
        (Split::Val, "val.txt"),
        (Split::Test, "test.txt"),
    ] {
        let mut text = format!(
            "# {file}: written by `phasemp data`; one clip per line, relative to this folder\n"
        );
        for name in prepared.list(split) {
            text.push_str(name);
            text.push('\n');
        }
        let path = dir.join(file);
        std::fs::write(&path, text).map_err(|e| MotionError::io(&path, e))?;
        written.push(path);
    }
    let path = dir.join(MANIFEST_FILE);
    let json = serde_json::to_string_pretty(manifest)
        .map_err(|e| MotionError::Dataset(format!("writing {}: {e}", path.display())))?;
    std::fs::write(&path, json + "\n").map_err(|e| MotionError::io(&path, e))?;
    written.push(path);
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_drop_the_take() {
        assert_eq!(
            group_of("dataset-1/dataset-1_walk_proud_003.bvh.gz"),
            "dataset-1/dataset-1_walk_proud"
        );
        assert_eq!(group_of("subject01/walk_fwd_003.bvh"), "subject01/walk_fwd");
        assert_eq!(group_of("Walking (2).BVH"), "Walking");
        assert_eq!(group_of("01_01.bvh"), "01");
        assert_eq!(group_of("01/01_05.amc.gz"), "01/01");
        assert_eq!(group_of("01/01_05.AMC"), "01/01");
        assert_eq!(group_of("1234.bvh"), "1234");
    }

    #[test]
    fn splits_are_stable_and_never_leave_val_or_train_empty() {
        let groups: Vec<String> = (0..200).map(|i| format!("take{i:03}x")).collect();
        let a = assign(&groups, 0.1, 0.1);
        // The same group gets the same split in a different company.
        let b = assign(&groups[50..], 0.1, 0.1);
        assert_eq!(&a[50..], &b[..]);
        let share = |k| a.iter().filter(|&&s| s == k).count() as f64 / 200.0;
        assert!(
            (share(Split::Val) - 0.1).abs() < 0.06,
            "{}",
            share(Split::Val)
        );
        assert!((share(Split::Test) - 0.1).abs() < 0.06);
        for n in 2..6 {
            let s = assign(&groups[..n], 0.1, 0.1);
            assert!(
                s.contains(&Split::Val) && s.contains(&Split::Train),
                "{n}: {s:?}"
            );
        }
        assert_eq!(assign(&groups[..1], 0.1, 0.1), vec![Split::Train]);
    }
}
