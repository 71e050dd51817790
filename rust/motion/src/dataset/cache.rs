//! The preprocessed binary cache of a loaded split, kept outside the repository.
//!
//! A cache file holds every clip of one (data folder, list) pair after parsing
//! and preprocessing. Its name is a hash of the format version, the data
//! folder, the list's entries and each file's size and modification time, so
//! any change to the data makes a new cache. Writes go to a temporary file that
//! is renamed into place, so an interrupted run never leaves a broken cache.

use std::hash::{Hash, Hasher};
use std::io::{BufReader, BufWriter};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};

use super::clip::{Clip, Labels};
use crate::error::{MotionError, Result};
use crate::motion::Motion;
use crate::skeleton::Skeleton;

/// Bumped whenever the cached layout or the preprocessing changes.
pub const CACHE_VERSION: u32 = 2;

/// `$PHASEMP_CACHE`, else `$XDG_CACHE_HOME/phasemp`, else `~/.cache/phasemp`.
pub fn default_cache_dir() -> PathBuf {
    if let Some(p) = std::env::var_os("PHASEMP_CACHE") {
        return PathBuf::from(p);
    }
    if let Some(p) = std::env::var_os("XDG_CACHE_HOME") {
        return PathBuf::from(p).join("phasemp");
    }
    match std::env::var_os("HOME") {
        Some(h) => PathBuf::from(h).join(".cache").join("phasemp"),
        None => std::env::temp_dir().join("phasemp-cache"),
    }
}

#[derive(Serialize, Deserialize)]
struct CachedClip {
    name: String,
    labels: Option<Labels>,
    fps: f32,
    skeleton: Skeleton,
    translations: Vec<Vec3>,
    rotations: Vec<Quat>,
}

#[derive(Serialize, Deserialize)]
struct CachedSet {
    version: u32,
    clips: Vec<CachedClip>,
}

/// The cache file for these clips, or an error if a clip file is missing.
pub(super) fn cache_path(
    cache_dir: &Path,
    data_dir: &Path,
    entries: &[PathBuf],
    tag: &str,
) -> Result<PathBuf> {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    CACHE_VERSION.hash(&mut h);
    tag.hash(&mut h);
    std::fs::canonicalize(data_dir)
        .unwrap_or_else(|_| data_dir.to_path_buf())
        .hash(&mut h);
    for e in entries {
        let p = data_dir.join(e);
        let meta = std::fs::metadata(&p).map_err(|err| MotionError::io(&p, err))?;
        e.hash(&mut h);
        meta.len().hash(&mut h);
        if let Ok(t) = meta.modified() {
            t.hash(&mut h);
        }
    }
    Ok(cache_dir.join(format!("clips-{:016x}.bin", h.finish())))
}

/// Reads a cache file; `None` when it is missing, stale or unreadable (it is
/// then rebuilt, never trusted).
pub(super) fn read(path: &Path) -> Option<Vec<Clip>> {
    let file = std::fs::File::open(path).ok()?;
    let set: CachedSet = bincode::deserialize_from(BufReader::new(file)).ok()?;
    if set.version != CACHE_VERSION {
        return None;
    }
    let mut skeletons: Vec<Arc<Skeleton>> = Vec::new();
    let mut clips = Vec::with_capacity(set.clips.len());
    for c in set.clips {
        // Clips of one data set share a skeleton: keep one Arc per distinct skeleton.
        let skeleton = match skeletons.iter().find(|s| ***s == c.skeleton) {
            Some(s) => s.clone(),
            None => {
                let s = Arc::new(c.skeleton);
                skeletons.push(s.clone());
                s
            }
        };
        let motion = Motion::new(skeleton, c.fps, c.translations, c.rotations).ok()?;
        clips.push(Clip {
            name: c.name,
            labels: c.labels,
            motion,
        });
    }
    Some(clips)
}

/// Writes a cache file atomically (temporary file, then rename).
pub(super) fn write(path: &Path, clips: &[Clip]) -> Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| MotionError::io(dir, e))?;
    let set = CachedSet {
        version: CACHE_VERSION,
        clips: clips
            .iter()
            .map(|c| CachedClip {
                name: c.name.clone(),
                labels: c.labels.clone(),
                fps: c.motion.fps,
                skeleton: (*c.motion.skeleton).clone(),
                translations: c.motion.translations.clone(),
                rotations: c.motion.rotations.clone(),
            })
            .collect(),
    };
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    let file = std::fs::File::create(&tmp).map_err(|e| MotionError::io(&tmp, e))?;
    bincode::serialize_into(BufWriter::new(file), &set)
        .map_err(|e| MotionError::Dataset(format!("writing cache {}: {e}", tmp.display())))?;
    std::fs::rename(&tmp, path).map_err(|e| MotionError::io(path, e))?;
    Ok(())
}
