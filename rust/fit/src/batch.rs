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
use phasemp_motion::dataset::MODEL_FPS;
use phasemp_motion::resample::resample;
use phasemp_motion::retarget::{self, canonical, BoneMap, Preset, RigMap};
use phasemp_motion::Motion;

use crate::control::Control;
use crate::error::{FitError, Result};
use crate::learned::{self, Mode};
use crate::models::Models;
use crate::stage3::Schedule;
use crate::tasks::{DenoiseConfig, InbetweenConfig};

/// What to do to each take.
#[derive(Clone, Debug, PartialEq)]
pub enum TakeTask {
    /// Remove jitter and spikes ([`learned::denoise`]); takes at other rates are
    /// fitted at 30 fps and written back at their own rate.
    Denoise,
    /// Keep key frames and fill the rest ([`learned::inbetween`]); the take must
    /// run at 30 fps. The keys are the take's own when a key file sits beside
    /// it ([`keys_file_of`]: `walk.bvh` → `walk.keys`), else `0, every,
    /// 2·every, …` and the last; a take with neither fails.
    Inbetween { every: Option<usize> },
    /// Retarget onto the canonical skeleton (centimetres), resampled to `fps`
    /// when given. Needs no model.
    Convert { fps: Option<f32> },
}

impl TakeTask {
    /// Refuses settings no take could use (keys every 0 frames, a frame rate
    /// that is not positive), before any take is read.
    pub fn check(&self) -> Result<()> {
        match self {
            TakeTask::Inbetween { every: Some(0) } => Err(FitError::Input(
                "keys every 0 frames: every must be ≥ 1".into(),
            )),
            TakeTask::Convert { fps: Some(f) } if !(f.is_finite() && *f > 0.0) => Err(
                FitError::Input(format!("fps must be a positive frame rate, got {f}")),
            ),
            _ => Ok(()),
        }
    }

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
    /// Stage-3 iterations per clip (`None`: the seed's 70; quality mode).
    pub iterations: Option<usize>,
    /// The learned fit's mode: the network alone, or with stage 3.
    pub mode: Mode,
}

impl TakeOptions {
    /// Sets the rig's map from what a user named (`--map`, `bone_map=`).
    pub fn with_rig_map(mut self, map: RigMap) -> TakeOptions {
        match map {
            RigMap::Preset(p) => self.preset = Some(p),
            RigMap::Map(m) => self.bone_map = Some(m),
        }
        self
    }

    /// Refuses a unit that is not positive and zero iterations.
    pub fn check(&self) -> Result<()> {
        if let Some(s) = self.scale.filter(|s| !(s.is_finite() && *s > 0.0)) {
            return Err(FitError::Input(format!(
                "scale must be a positive number of metres per file unit, got {s}"
            )));
        }
        if self.iterations == Some(0) {
            return Err(FitError::Input("iterations must be at least 1".into()));
        }
        Ok(())
    }
}

/// What one take gave.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TakeReport {
    /// Frames and frame rate of what was written.
    pub frames: usize,
    pub fps: f32,
    /// Whether a clip's optimisation diverged (its best iterate was kept).
    pub diverged: bool,
    /// Where a fit's result came from ([`crate::learned::Start`]); `None` for a conversion.
    pub start: Option<String>,
    /// Denoising: the network's share of the answer ([`crate::FitOutput::network_share`]).
    pub network_share: Option<f32>,
    pub seconds: f64,
}

/// How one take of a library ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum TakeStatus {
    /// Processed and written.
    Done,
    /// Its output was there already (and overwriting was not asked for).
    Skipped,
    /// It could not be processed; the line's `error` says why.
    Failed,
}

impl TakeStatus {
    pub fn as_str(self) -> &'static str {
        match self {
            TakeStatus::Done => "done",
            TakeStatus::Skipped => "skipped",
            TakeStatus::Failed => "failed",
        }
    }
}

/// One take's line in a batch report (`phasemp batch`'s JSON, and what
/// `phasemp.process_take` returns in Python).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TakeLine {
    /// The take's path relative to the input folder.
    pub take: String,
    pub status: TakeStatus,
    /// Where its result is (or would have been) written.
    pub output: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frames: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fps: Option<f32>,
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub diverged: bool,
    /// Where a fit's result came from: `network` or `classical`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start: Option<String>,
    /// Denoising: the network's share of the answer (1: its own, 0:
    /// Butterworth's, between: blended towards the filter's), to 4 decimals
    /// (so that the report's JSON and Python's dict hold the same number).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub network_share: Option<f64>,
    /// Wall time spent on the take.
    pub seconds: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// Runs `task` on the take `take` (relative to `input_dir`) into the same
/// relative path under `output_dir`, skipping it when that output exists and
/// `overwrite` is false. Never fails: a take that cannot be processed is a
/// [`TakeStatus::Failed`] line with the reason. This is the one function
/// every way of running a library (the CLI's threads, a cluster's tasks) calls
/// per take.
#[allow(clippy::too_many_arguments)]
pub fn run_take(
    models: Option<&Models>,
    task: &TakeTask,
    input_dir: &Path,
    take: &str,
    output_dir: &Path,
    opts: &TakeOptions,
    overwrite: bool,
    control: &mut Control,
) -> TakeLine {
    let started = Instant::now();
    let out = output_dir.join(output_name(take));
    let mut line = TakeLine {
        take: take.to_string(),
        status: TakeStatus::Done,
        output: out.to_string_lossy().into_owned(),
        frames: None,
        fps: None,
        diverged: false,
        start: None,
        network_share: None,
        seconds: 0.0,
        error: None,
    };
    if out.exists() && !overwrite {
        line.status = TakeStatus::Skipped;
    } else {
        // A panic is a bug, but one take's bug must not stop a library's run.
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            process_take(models, task, &input_dir.join(take), &out, opts, control)
        }));
        match result {
            Ok(Ok(rep)) => {
                line.frames = Some(rep.frames);
                line.fps = Some(rep.fps);
                line.diverged = rep.diverged;
                line.start = rep.start;
                line.network_share = rep.network_share.map(|s| (s as f64 * 1e4).round() / 1e4);
            }
            Ok(Err(e)) => {
                line.status = TakeStatus::Failed;
                line.error = Some(e.to_string());
            }
            Err(payload) => {
                let what = payload
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| payload.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "unknown panic".into());
                line.status = TakeStatus::Failed;
                line.error = Some(format!(
                    "internal error (a bug in phasemp; please report it with this take): {what}"
                ));
            }
        }
    }
    line.seconds = started.elapsed().as_secs_f64();
    line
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
    // The take's own skeleton, root bone above the hips included: that is what
    // is written back.
    let raw = bvh::read_file(input, &ReadOptions { scale: 1.0 })?;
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

    let (written, write_unit, diverged, start, network_share) = match task {
        TakeTask::Convert { fps } => {
            let out = match fps {
                Some(f) => resample(&on_canonical, *f)?,
                None => on_canonical,
            };
            (out, 0.01, false, None, None)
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
                    learned::denoise(
                        models,
                        &models.network,
                        &at_model_rate,
                        opts.mode,
                        &config,
                        control,
                    )?
                }
                TakeTask::Inbetween { every } => {
                    if (on_canonical.fps - MODEL_FPS).abs() > 1e-3 {
                        return Err(FitError::Input(format!(
                            "the take runs at {} fps; key frames are read at 30 fps: convert it first (phasemp batch convert --fps 30)",
                            on_canonical.fps
                        )));
                    }
                    let keys = take_keys(input, *every, at_model_rate.frames())?;
                    let mut config = InbetweenConfig::default();
                    config.stage3.schedule = schedule(config.stage3.schedule);
                    learned::inbetween(
                        models,
                        &models.network,
                        &at_model_rate,
                        &keys,
                        opts.mode,
                        &config,
                        control,
                    )?
                }
                TakeTask::Convert { .. } => unreachable!(),
            };
            let diverged = fitted.diverged();
            let back = at_rate(&fitted.motion, original.fps, original.frames())?;
            let out = retarget::retarget(&back, &map.inverse(), original.skeleton.clone())?;
            (
                out,
                unit,
                diverged,
                Some(fitted.start.name().to_string()),
                fitted.network_share,
            )
        }
    };
    write_whole(output, &written, write_unit)?;
    Ok(TakeReport {
        frames: written.frames(),
        fps: written.fps,
        diverged,
        start,
        network_share,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// Where a take's result goes, relative to the output folder: the take's own
/// path, with an AMC take's `.amc` / `.amc.gz` written as `.bvh` / `.bvh.gz`
/// (the result is BVH).
pub fn output_name(take: &str) -> String {
    let lower = take.to_ascii_lowercase();
    if lower.ends_with(".amc.gz") {
        format!("{}.bvh.gz", &take[..take.len() - ".amc.gz".len()])
    } else if lower.ends_with(".amc") {
        format!("{}.bvh", &take[..take.len() - ".amc".len()])
    } else {
        take.to_string()
    }
}

/// The key file of a take: its path with `.bvh` / `.bvh.gz` (or `.amc` / `.amc.gz`) replaced by
/// `.keys`. It lists 0-based frame numbers, separated by commas, spaces or
/// new lines; `#` starts a comment.
pub fn keys_file_of(take: &Path) -> PathBuf {
    let name = take
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let lower = name.to_ascii_lowercase();
    let stem = [".bvh.gz", ".bvh", ".amc.gz", ".amc"]
        .iter()
        .find(|ext| lower.ends_with(*ext))
        .map_or(name.as_str(), |ext| &name[..name.len() - ext.len()]);
    take.with_file_name(format!("{stem}.keys"))
}

/// Reads a key file ([`keys_file_of`]).
pub fn read_keys_file(path: &Path) -> Result<Vec<usize>> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        FitError::Input(format!("cannot read the key file {}: {e}", path.display()))
    })?;
    let mut keys = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("");
        for word in line.split(|c: char| c == ',' || c.is_whitespace()) {
            if word.is_empty() {
                continue;
            }
            keys.push(word.parse::<usize>().map_err(|_| {
                FitError::Input(format!(
                    "{} line {}: '{word}' is not a frame number (0-based, whole)",
                    path.display(),
                    n + 1
                ))
            })?);
        }
    }
    Ok(keys)
}

/// The keys of a take: its key file's when there is one, else every `every`
/// frames.
fn take_keys(take: &Path, every: Option<usize>, frames: usize) -> Result<Vec<usize>> {
    let file = keys_file_of(take);
    if file.exists() {
        let keys = read_keys_file(&file)?;
        crate::tasks::keys::check_keys(&keys, frames)
            .map_err(|e| FitError::Input(format!("{}: {e}", file.display())))?;
        return Ok(keys);
    }
    match every {
        Some(n) => keys_every(n, frames),
        None => Err(FitError::Input(format!(
            "no key file {} beside the take and no spacing given (--every N)",
            file.display()
        ))),
    }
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

    #[test]
    fn an_amc_take_s_result_is_written_as_bvh() {
        assert_eq!(output_name("01/01_01.amc"), "01/01_01.bvh");
        assert_eq!(output_name("01/01_02.AMC.gz"), "01/01_02.bvh.gz");
        assert_eq!(output_name("walk.bvh.gz"), "walk.bvh.gz");
        assert_eq!(
            keys_file_of(Path::new("01/01_01.amc.gz")),
            Path::new("01/01_01.keys")
        );
    }

    #[test]
    fn a_take_s_key_file_sits_beside_it() {
        assert_eq!(
            keys_file_of(Path::new("lib/walk_01.bvh")),
            Path::new("lib/walk_01.keys")
        );
        assert_eq!(
            keys_file_of(Path::new("lib/Run.BVH.gz")),
            Path::new("lib/Run.keys")
        );
    }

    #[test]
    fn key_files_take_commas_spaces_lines_and_comments() {
        let dir = std::env::temp_dir().join(format!("phasemp-keys-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let take = dir.join("walk.bvh");
        std::fs::write(
            dir.join("walk.keys"),
            "# blocking pass\n0, 12 40\n\n75 # end\n",
        )
        .unwrap();
        assert_eq!(take_keys(&take, Some(30), 76).unwrap(), vec![0, 12, 40, 75]);
        // The key file wins over the spacing; one past the end names the file.
        let err = take_keys(&take, Some(30), 60).unwrap_err().to_string();
        assert!(err.contains("walk.keys") && err.contains("75"), "{err}");
        std::fs::write(dir.join("walk.keys"), "0 ten 20").unwrap();
        let err = take_keys(&take, None, 60).unwrap_err().to_string();
        assert!(err.contains("line 1") && err.contains("'ten'"), "{err}");
        // Without a key file: the spacing, or an error that says what to give.
        let other = dir.join("run.bvh");
        assert_eq!(take_keys(&other, Some(30), 61).unwrap(), vec![0, 30, 60]);
        let err = take_keys(&other, None, 61).unwrap_err().to_string();
        assert!(err.contains("run.keys") && err.contains("--every"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
