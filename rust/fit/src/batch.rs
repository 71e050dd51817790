//! One take of a library, start to end: read a BVH file on any rig a preset
//! or bone map knows, run a task on the canonical skeleton at 30 fps, and write
//! the result on the take's own skeleton, in its own unit and frame rate.
//!
//! `phasemp batch` runs this over a folder (in parallel, resumable); the
//! Python wheel exposes it as `phasemp.process_take` so that a cluster engine
//! (Ray, Dask) can run the same function on many machines. The input file is
//! never written; the output appears whole or not at all (it is written to a
//! hidden file beside it, then renamed).

use std::path::{Path, PathBuf};
use std::time::Instant;

use phasemp_motion::bvh::{self, ReadOptions, WriteOptions};
use phasemp_motion::dataset::{fold_root_into_child, MODEL_FPS};
use phasemp_motion::resample::resample;
use phasemp_motion::retarget::{self, canonical, BoneMap, Preset};
use phasemp_motion::Motion;

use crate::control::Control;
use crate::error::{FitError, Result};
use crate::models::Models;
use crate::stage3::Schedule;
use crate::tasks::{denoise, inbetween, DenoiseConfig, InbetweenConfig};

/// What to do to each take.
#[derive(Clone, Debug, PartialEq)]
pub enum TakeTask {
    /// Remove jitter and spikes ([`crate::denoise`]); takes at other rates are
    /// fitted at 30 fps and written back at their own rate.
    Denoise,
    /// Keep the frames `0, every, 2·every, …` and the last as keys and fill the
    /// rest ([`crate::inbetween`]); the take must run at 30 fps.
    Inbetween { every: usize },
    /// Retarget onto the canonical skeleton (centimetres), resampled to `fps`
    /// when given. Needs no model.
    Convert { fps: Option<f32> },
}

impl TakeTask {
    /// Whether the task runs a fit (and so needs [`Models`]).
    pub fn needs_models(&self) -> bool {
        !matches!(self, TakeTask::Convert { .. })
    }
}

/// How a take is read and fitted.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TakeOptions {
    /// Bone map of the take's rig; `None`: the preset (or the one detected).
    pub bone_map: Option<BoneMap>,
    pub preset: Option<Preset>,
    /// Metres per file unit; `None`: the preset's unit (centimetres without one).
    pub scale: Option<f32>,
    /// Stage-3 iterations per clip (`None`: the seed's 70).
    pub iterations: Option<usize>,
}

/// What one take gave.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TakeReport {
    /// Frames and frame rate of what was written.
    pub frames: usize,
    pub fps: f32,
    /// Whether a clip's optimisation diverged (its best iterate was kept).
    pub diverged: bool,
    pub seconds: f64,
}

/// Runs `task` on the take at `input` and writes `output` (parent folders are
/// made). Errors with [`FitError::Input`] for a take it cannot use (and names
/// why), [`FitError::Cancelled`] when `control`'s token is set.
pub fn process_take(
    models: Option<&Models>,
    task: &TakeTask,
    input: &Path,
    output: &Path,
    opts: &TakeOptions,
    control: &mut Control,
) -> Result<TakeReport> {
    let started = Instant::now();
    if same_file(input, output) {
        return Err(FitError::Input(format!(
            "the output {} is the input: a take is never overwritten",
            output.display()
        )));
    }
    let raw = bvh::read_file(input, &ReadOptions { scale: 1.0 })?;
    let raw = fold_root_into_child(&raw)?;
    let preset = opts.preset.or_else(|| Preset::detect(&raw.skeleton));
    let unit = opts
        .scale
        .or(preset.map(|p| p.default_scale()))
        .unwrap_or(0.01);
    let original = raw.scaled(unit);
    let map = match (&opts.bone_map, preset) {
        (Some(m), _) => m.clone(),
        (None, Some(p)) => p.bone_map_for(&original.skeleton),
        (None, None) => {
            // to_canonical's error lists how every preset scored.
            retarget::to_canonical(&original)?;
            unreachable!("to_canonical fails without a preset")
        }
    };
    let on_canonical = retarget::retarget(&original, &map, canonical::skeleton())?;

    let (written, write_unit, diverged) = match task {
        TakeTask::Convert { fps } => {
            let out = match fps {
                Some(f) => resample(&on_canonical, *f)?,
                None => on_canonical,
            };
            (out, 0.01, false)
        }
        TakeTask::Denoise | TakeTask::Inbetween { .. } => {
            let models = models.ok_or_else(|| {
                FitError::Input("this task fits the prior: pass the models".into())
            })?;
            let at_model_rate = resample(&on_canonical, MODEL_FPS)?;
            let schedule = |s: Schedule| match opts.iterations {
                Some(n) => s.with_iterations(n),
                None => s,
            };
            let fitted = match task {
                TakeTask::Denoise => {
                    let mut config = DenoiseConfig::default();
                    config.stage3.schedule = schedule(config.stage3.schedule);
                    denoise(models, &at_model_rate, &config, control)?
                }
                TakeTask::Inbetween { every } => {
                    if (on_canonical.fps - MODEL_FPS).abs() > 1e-3 {
                        return Err(FitError::Input(format!(
                            "the take runs at {} fps; keys every {every} frames are read at 30 fps: convert it first (phasemp batch convert --fps 30)",
                            on_canonical.fps
                        )));
                    }
                    let keys = keys_every(*every, at_model_rate.frames())?;
                    let mut config = InbetweenConfig::default();
                    config.stage3.schedule = schedule(config.stage3.schedule);
                    inbetween(models, &at_model_rate, &keys, &config, control)?
                }
                TakeTask::Convert { .. } => unreachable!(),
            };
            let diverged = fitted.diverged();
            let back = at_rate(&fitted.motion, original.fps, original.frames())?;
            let out = retarget::retarget(&back, &map.inverse(), original.skeleton.clone())?;
            (out, unit, diverged)
        }
    };
    write_whole(output, &written, write_unit)?;
    Ok(TakeReport {
        frames: written.frames(),
        fps: written.fps,
        diverged,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// Key frames `0, every, 2·every, …` and the last.
pub fn keys_every(every: usize, frames: usize) -> Result<Vec<usize>> {
    if every == 0 {
        return Err(FitError::Input(
            "keys every 0 frames: give at least 1".into(),
        ));
    }
    let mut keys: Vec<usize> = (0..frames).step_by(every).collect();
    if keys.last() != Some(&(frames.saturating_sub(1))) {
        keys.push(frames - 1);
    }
    Ok(keys)
}

/// `motion` resampled to `fps` with exactly `frames` frames (the last frame
/// repeated where resampling to the same span gives fewer).
fn at_rate(motion: &Motion, fps: f32, frames: usize) -> Result<Motion> {
    let m = resample(motion, fps)?;
    if m.frames() >= frames {
        return Ok(m.slice(0, frames)?);
    }
    let n = m.joints();
    let mut translations = m.translations.clone();
    let mut rotations = m.rotations.clone();
    let last = m.frames() - 1;
    for _ in m.frames()..frames {
        translations.extend_from_within(last * n..(last + 1) * n);
        rotations.extend_from_within(last * n..(last + 1) * n);
    }
    Ok(Motion::new(
        m.skeleton.clone(),
        fps,
        translations,
        rotations,
    )?)
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}

/// Writes `motion` (metres) to `path` in `unit` metres per file unit: into a
/// hidden file in the same folder, then renamed over `path`.
fn write_whole(path: &Path, motion: &Motion, unit: f32) -> Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir)
        .map_err(|e| FitError::Input(format!("cannot make the folder {}: {e}", dir.display())))?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let gz = name.to_ascii_lowercase().ends_with(".gz");
    let tmp = dir.join(format!(
        ".{name}.part{}{}",
        std::process::id(),
        if gz { ".gz" } else { "" }
    ));
    let opts = WriteOptions {
        scale: 1.0 / unit,
        ..WriteOptions::default()
    };
    if let Err(e) = bvh::write_file(&tmp, motion, &opts) {
        let _ = std::fs::remove_file(&tmp);
        return Err(e.into());
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        FitError::Input(format!("cannot write {}: {e}", path.display()))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_every_ends_on_the_last_frame() {
        assert_eq!(keys_every(30, 91).unwrap(), vec![0, 30, 60, 90]);
        assert_eq!(keys_every(30, 100).unwrap(), vec![0, 30, 60, 90, 99]);
        assert!(keys_every(0, 10).is_err());
    }
}
