//! `phasemp batch TASK IN_DIR OUT_DIR`: one task over a library of takes, in
//! parallel over files, resumable, with one JSON report.
//!
//! Every `.bvh` / `.bvh.gz` under IN_DIR is processed by
//! [`phasemp_fit::batch::process_take`] into the same relative path under
//! OUT_DIR. A take whose output exists is skipped (unless `--overwrite`), so a
//! stopped run picks up where it was; a take that fails is reported with why
//! and the others go on.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use phasemp_fit::batch::{run_take, TakeLine, TakeOptions, TakeStatus, TakeTask};
use phasemp_fit::{Control, Models};
use phasemp_motion::retarget::RigMap;
use rayon::prelude::*;

use super::fit_io::PriorArgs;
use crate::progress;

/// The report's file name in OUT_DIR unless `--report` says otherwise.
pub const REPORT_FILE: &str = "phasemp-batch.json";

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Task {
    /// Remove jitter and spikes (any frame rate: fitted at 30 fps, written at the take's own).
    Denoise,
    /// Keep key frames and fill the rest (30-fps takes): a take's own keys from the
    /// `.keys` file beside it (`walk.bvh` → `walk.keys`), else every N-th (`--every`).
    Inbetween,
    /// Retarget onto the canonical skeleton, optionally resampled (`--fps`).
    Convert,
}

#[derive(clap::Args, Debug)]
pub struct Args {
    /// What to do to every take.
    #[arg(value_enum)]
    pub task: Task,
    /// Folder of takes (.bvh / .bvh.gz, searched recursively); never written to.
    pub input: PathBuf,
    /// Folder for the results, mirroring the input's layout (made if missing).
    pub output: PathBuf,
    /// In-between: keys every N frames (and the last) for takes without a `.keys` file.
    #[arg(long)]
    pub every: Option<usize>,
    /// Convert: resample to this frame rate.
    #[arg(long)]
    pub fps: Option<f32>,
    /// Takes processed at once (default: one per CPU core).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Process takes whose output already exists (default: skip them).
    #[arg(long)]
    pub overwrite: bool,
    /// Where the JSON report goes (default: OUT_DIR/phasemp-batch.json).
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Bone map of the takes' rig: a preset name or a JSON bone-map file (default: detected per take).
    #[arg(long)]
    pub map: Option<String>,
    /// Length unit of the takes in metres (default: the preset's unit).
    #[arg(long)]
    pub scale: Option<f32>,
    #[command(flatten)]
    pub prior: PriorArgs,
}

fn take_task(a: &Args) -> Result<TakeTask> {
    let task = match a.task {
        Task::Denoise => TakeTask::Denoise,
        Task::Inbetween => TakeTask::Inbetween { every: a.every },
        Task::Convert => TakeTask::Convert { fps: a.fps },
    };
    task.check()?;
    Ok(task)
}

fn take_options(a: &Args) -> Result<TakeOptions> {
    let mut o = TakeOptions {
        scale: a.scale,
        iterations: a.prior.iterations,
        mode: a.prior.mode,
        ..TakeOptions::default()
    };
    if let Some(name) = a.map.as_deref() {
        o = o.with_rig_map(RigMap::from_arg(name).context("--map")?);
    }
    o.check()?;
    Ok(o)
}

/// `path` made absolute with links resolved, for a path that may not exist
/// yet: its nearest existing ancestor canonicalised, the rest appended.
fn resolved(path: &Path) -> PathBuf {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut rest = Vec::new();
    let mut base = absolute.as_path();
    loop {
        if let Ok(real) = std::fs::canonicalize(base) {
            return rest.iter().rev().fold(real, |p, c| p.join(c));
        }
        match (base.parent(), base.file_name()) {
            (Some(parent), Some(name)) => {
                rest.push(name.to_os_string());
                base = parent;
            }
            _ => return absolute,
        }
    }
}

pub fn run(a: Args) -> Result<()> {
    let task = take_task(&a)?;
    let opts = take_options(&a)?;
    if !a.input.is_dir() {
        bail!("{} is not a folder of takes", a.input.display());
    }
    // Checked before the output folder is made: nothing is created inside the input.
    let (input, output) = (resolved(&a.input), resolved(&a.output));
    if output.starts_with(&input) || input.starts_with(&output) {
        bail!(
            "the output folder {} must lie outside the input folder {} (and the reverse)",
            a.output.display(),
            a.input.display()
        );
    }
    std::fs::create_dir_all(&a.output)
        .with_context(|| format!("making the output folder {}", a.output.display()))?;
    let report_path = a
        .report
        .clone()
        .unwrap_or_else(|| a.output.join(REPORT_FILE));
    // A report that cannot be written is found now, not after every take.
    super::fit_io::writable(&report_path)?;
    // BVH and AMC takes; an AMC take's result is written as .bvh.
    let takes = phasemp_motion::dataset::find_motion_files(&a.input)
        .with_context(|| format!("looking for takes in {}", a.input.display()))?;
    if takes.is_empty() {
        bail!(
            "no .bvh, .bvh.gz, .amc or .amc.gz files under {}",
            a.input.display()
        );
    }
    let models: Option<Models> = if task.needs_models() {
        Some(a.prior.models()?)
    } else {
        None
    };
    let jobs = a
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if jobs == 0 {
        bail!("--jobs must be at least 1");
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .context("starting the worker threads")?;

    let started = Instant::now();
    let pb = progress::bar(takes.len() as u64, &format!("{:?}", a.task).to_lowercase());
    let lines: Vec<TakeLine> = pool.install(|| {
        takes
            .par_iter()
            .map(|take| {
                let line = run_take(
                    models.as_ref(),
                    &task,
                    &a.input,
                    take,
                    &a.output,
                    &opts,
                    a.overwrite,
                    &mut Control::none(),
                );
                if let Some(e) = &line.error {
                    // Above the bar on a terminal; a plain line in a log.
                    if pb.is_hidden() {
                        eprintln!("failed {take}: {e}");
                    } else {
                        pb.println(format!("failed {take}: {e}"));
                    }
                }
                pb.inc(1);
                line
            })
            .collect()
    });
    pb.finish_and_clear();
    let count = |s: TakeStatus| lines.iter().filter(|l| l.status == s).count();
    let (done, skipped, failed) = (
        count(TakeStatus::Done),
        count(TakeStatus::Skipped),
        count(TakeStatus::Failed),
    );
    let seconds = started.elapsed().as_secs_f64();
    let report = serde_json::json!({
        "task": format!("{:?}", a.task).to_lowercase(),
        "input": a.input,
        "output": a.output,
        "jobs": jobs,
        "takes": lines.len(),
        "done": done,
        "skipped": skipped,
        "failed": failed,
        "seconds": seconds,
        "results": lines,
    });
    std::fs::write(&report_path, serde_json::to_string_pretty(&report)? + "\n")
        .with_context(|| format!("writing the report {}", report_path.display()))?;
    let fitted: Vec<f64> = lines
        .iter()
        .filter(|l| l.status == TakeStatus::Done)
        .map(|l| l.seconds)
        .collect();
    println!(
        "{} takes: {done} done, {skipped} skipped (output there already), {failed} failed, in {seconds:.1} s{}",
        lines.len(),
        if fitted.is_empty() {
            String::new()
        } else {
            format!(
                " ({:.2} s per take on one of {jobs} workers)",
                fitted.iter().sum::<f64>() / fitted.len() as f64
            )
        }
    );
    println!("report: {}", report_path.display());
    if failed > 0 {
        bail!(
            "{failed} of {} takes failed (why: in the report)",
            lines.len()
        );
    }
    Ok(())
}
