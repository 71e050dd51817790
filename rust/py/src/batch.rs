//! A library of takes, one take per call: `process_take` is the function
//! `phasemp batch` runs on each file, for cluster engines (Ray, Dask) to run
//! across machines; `find_takes` lists a folder the way the CLI does.

use std::collections::BTreeMap;
use std::path::PathBuf;

use phasemp_fit::batch::{run_take, TakeLine, TakeOptions, TakeTask};
use phasemp_fit::Control;
use phasemp_motion::dataset::find_bvh_files;
use phasemp_motion::retarget::RigMap;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{input, run, Result};
use crate::model::PyModel;
use crate::retarget::to_bone_map;

/// The `.bvh` / `.bvh.gz` files under `folder` (searched recursively), as
/// paths relative to it, sorted: the takes `phasemp batch` processes.
#[pyfunction]
pub fn find_takes(py: Python<'_>, folder: PathBuf) -> PyResult<Vec<String>> {
    run(py, move || {
        if !folder.is_dir() {
            return Err(input(format!(
                "{} is not a folder of takes",
                folder.display()
            )));
        }
        Ok(find_bvh_files(&folder)?)
    })
}

fn take_task(task: &str, every: Option<usize>, fps: Option<f32>) -> Result<TakeTask> {
    let task = match task {
        "denoise" => TakeTask::Denoise,
        "inbetween" => TakeTask::Inbetween { every },
        "convert" => TakeTask::Convert { fps },
        other => {
            return Err(input(format!(
                "task '{other}': 'denoise', 'inbetween' or 'convert'"
            )))
        }
    };
    task.check()?;
    Ok(task)
}

/// `bone_map` as the CLI's `--map` (a preset name or a bone-map JSON file) or
/// a `{canonical joint: take joint}` dict.
fn take_options(
    bone_map: Option<&Bound<'_, PyAny>>,
    scale: Option<f32>,
    iterations: Option<i64>,
    mode: &str,
) -> PyResult<TakeOptions> {
    let mode = mode
        .parse()
        .map_err(|e: phasemp_fit::FitError| input(e.to_string()))?;
    let iterations = match iterations {
        Some(n) if n < 0 => {
            return Err(input(format!("iterations must be at least 1, got {n}")).into())
        }
        n => n.map(|n| n as usize),
    };
    let mut o = TakeOptions {
        scale,
        iterations,
        mode,
        ..TakeOptions::default()
    };
    if let Some(m) = bone_map {
        if let Ok(name) = m.extract::<String>() {
            // A name the user typed wrongly is a bad argument here (InputError).
            let map = RigMap::from_arg(&name).map_err(|e| input(format!("bone_map: {e}")))?;
            o = o.with_rig_map(map);
        } else {
            let dict: BTreeMap<String, String> = m.extract().map_err(|_| {
                input("bone_map: a preset name, a bone-map JSON file, or a {canonical joint: take joint} dict")
            })?;
            o.bone_map = Some(to_bone_map(&dict, None));
        }
    }
    o.check().map_err(crate::errors::Error::from)?;
    Ok(o)
}

/// Checks `process_take`'s options without processing a take (raises
/// `InputError`): a cluster run refuses bad options once, before any task.
#[pyfunction]
#[pyo3(signature = (task, *, every = None, fps = None, bone_map = None, scale = None, iterations = None, mode = "fast"))]
pub fn _check_take_options(
    task: &str,
    every: Option<usize>,
    fps: Option<f32>,
    bone_map: Option<&Bound<'_, PyAny>>,
    scale: Option<f32>,
    iterations: Option<i64>,
    mode: &str,
) -> PyResult<()> {
    take_task(task, every, fps).map_err(PyErr::from)?;
    take_options(bone_map, scale, iterations, mode)?;
    Ok(())
}

fn line_dict<'py>(py: Python<'py>, l: &TakeLine) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("take", &l.take)?;
    d.set_item("status", l.status.as_str())?;
    d.set_item("output", &l.output)?;
    if let Some(f) = l.frames {
        d.set_item("frames", f)?;
    }
    if let Some(f) = l.fps {
        d.set_item("fps", f)?;
    }
    if l.diverged {
        d.set_item("diverged", true)?;
    }
    if let Some(s) = &l.start {
        d.set_item("start", s)?;
    }
    if let Some(s) = l.network_share {
        d.set_item("network_share", s)?;
    }
    d.set_item("seconds", l.seconds)?;
    if let Some(e) = &l.error {
        d.set_item("error", e)?;
    }
    Ok(d)
}

/// Runs `task` (``"denoise"``, ``"inbetween"``, ``"convert"``) on the take
/// `take` (a path relative to `input_dir`) and writes the same relative path
/// under `output_dir`: exactly what ``phasemp batch`` does to each file.
/// Returns the take's report line as a dict (``take``, ``status`` —
/// ``"done"``, ``"skipped"`` or ``"failed"`` —, ``output``, ``frames``,
/// ``fps``, ``start`` — ``"network"`` or ``"classical"``, for a fit —,
/// ``seconds``, ``error``); a take that cannot be processed is a ``"failed"``
/// line, not an exception. Bad arguments raise ``InputError``.
#[pyfunction]
#[pyo3(signature = (task, input_dir, take, output_dir, *, every = None, fps = None, bone_map = None, scale = None, model = None, iterations = None, mode = "fast", overwrite = false))]
#[allow(clippy::too_many_arguments)]
pub fn process_take<'py>(
    py: Python<'py>,
    task: &str,
    input_dir: PathBuf,
    take: String,
    output_dir: PathBuf,
    every: Option<usize>,
    fps: Option<f32>,
    bone_map: Option<&Bound<'py, PyAny>>,
    scale: Option<f32>,
    model: Option<PyRef<'py, PyModel>>,
    iterations: Option<i64>,
    mode: &str,
    overwrite: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let task = take_task(task, every, fps).map_err(PyErr::from)?;
    let opts = take_options(bone_map, scale, iterations, mode)?;
    let models = if task.needs_models() {
        Some(PyModel::models_or_default(py, model.as_deref())?)
    } else {
        None
    };
    let line = run(py, move || {
        Ok(run_take(
            models.as_deref(),
            &task,
            &input_dir,
            &take,
            &output_dir,
            &opts,
            overwrite,
            &mut Control::none(),
        ))
    })?;
    line_dict(py, &line)
}
