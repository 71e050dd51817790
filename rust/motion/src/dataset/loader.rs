//! Loading the clips of a split, in parallel, through the cache.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use super::cache;
use super::clip::{fold_root_into_child, Clip, Labels};
use super::conform::{Conform, DataManifest};
use super::split::read_split;
use crate::bvh::ReadOptions;
use crate::error::{MotionError, Result};
use crate::formats;

/// How to load a split.
pub struct LoadOptions<'a> {
    /// Where the binary cache lives; `None` disables it.
    pub cache_dir: Option<PathBuf>,
    /// BVH length unit → metres (an AMC take's `:units` decide for it).
    pub read: ReadOptions,
    /// Fold a root with one child (Bandai's `joint_Root`) into that child.
    pub fold_root: bool,
    /// How clips reach the canonical joints at 30 fps; `None`: as the data
    /// folder's `phasemp-data.json` says, else each clip's detected preset.
    pub conform: Option<Conform>,
    /// Called with (clips done, clips in all) while parsing.
    pub progress: Option<&'a (dyn Fn(usize, usize) + Sync)>,
}

impl Default for LoadOptions<'_> {
    fn default() -> Self {
        LoadOptions {
            cache_dir: Some(super::cache::default_cache_dir()),
            read: ReadOptions::default(),
            fold_root: true,
            conform: None,
            progress: None,
        }
    }
}

/// Loads every clip that `list` names (paths relative to `data_dir`), in list
/// order, using and refreshing the cache when enabled. Every clip comes back on
/// canonical joint names in metres at the conform's frame rate (a clip of
/// another rig retargeted onto the canonical skeleton, see [`Conform::apply`]).
pub fn load_clips(data_dir: &Path, list: &Path, opts: &LoadOptions) -> Result<Vec<Clip>> {
    let entries = read_split(list)?;
    let manifest = DataManifest::read(data_dir)?;
    let conform = match (&opts.conform, &manifest) {
        (Some(c), _) => c.clone(),
        (None, Some(m)) => m.conform()?,
        (None, None) => Conform::default(),
    };
    // The skeleton of `.amc` takes with none beside them.
    let skeleton = manifest.as_ref().and_then(|m| m.skeleton_in(data_dir));
    let tag = format!(
        "scale={} fold_root={} conform={conform:?} skeleton={skeleton:?}",
        opts.read.scale, opts.fold_root
    );
    let cache_file = match &opts.cache_dir {
        Some(dir) => Some(cache::cache_path(dir, data_dir, &entries, &tag)?),
        None => None,
    };
    if let Some(clips) = cache_file.as_deref().and_then(cache::read) {
        if let Some(p) = opts.progress {
            p(clips.len(), clips.len());
        }
        return Ok(clips);
    }
    let done = AtomicUsize::new(0);
    let total = entries.len();
    let clips = entries
        .par_iter()
        .map(|rel| {
            let read = formats::read(&data_dir.join(rel), skeleton.as_deref(), &opts.read)?;
            let motion = if opts.fold_root {
                fold_root_into_child(&read.motion)?
            } else {
                read.motion
            };
            let name = rel.to_string_lossy().replace('\\', "/");
            let motion = conform
                .apply_declared(motion, opts.read.scale, read.unit)
                .map_err(|e| MotionError::Dataset(format!("{name}: {e}")))?;
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            if let Some(p) = opts.progress {
                p(n, total);
            }
            Ok(Clip {
                labels: Labels::from_file_name(&name),
                name,
                motion,
            })
        })
        .collect::<Result<Vec<Clip>>>()?;
    if let Some(path) = &cache_file {
        // A cache that cannot be written only costs time next run.
        if let Err(e) = cache::write(path, &clips) {
            eprintln!("warning: could not write the clip cache: {e}");
        }
    }
    Ok(clips)
}
