//! A library of takes, one take per call: `process_take` is the function
//! `phasemp batch` runs on each file, for cluster engines (Ray, Dask) to run
//! across machines; `find_takes` lists a folder the way the CLI does.

use std::collections::BTreeMap;
use std::path::PathBuf;

use phasemp_fit::batch::{run_take, TakeLine, TakeOptions, TakeTask};
use phasemp_fit::Control;
use phasemp_motion::dataset::find_bvh_files;
use phasemp_motion::retarget::{BoneMap, Preset};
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
    match task {
        "denoise" => Ok(TakeTask::Denoise),
        "inbetween" => match every {
            Some(0) => Err(input("every must be ≥ 1")),
            every => Ok(TakeTask::Inbetween { every }),
        },
        "convert" => match fps {
            Some(f) if !(f.is_finite() && f > 0.0) => {
                Err(input(format!("fps must be a positive frame rate, got {f}")))
            }
            fps => Ok(TakeTask::Convert { fps }),
        },
        other => Err(input(format!(
            "task '{other}': 'denoise', 'inbetween' or 'convert'"
        ))),
    }
}

/// `bone_map` as the CLI's `--map` (a preset name or a bone-map JSON file) or
/// a `{canonical joint: take joint}` dict.
fn take_options(
    bone_map: Option<&Bound<'_, PyAny>>,
    scale: Option<f32>,
    iterations: Option<i64>,
) -> PyResult<TakeOptions> {
    let mut o = TakeOptions {
        scale,
        ..TakeOptions::default()
    };
    if scale.is_some_and(|s| !(s.is_finite() && s > 0.0)) {
        return Err(input("scale must be a positive number of metres per file unit").into());
    }
    o.iterations = match iterations {
        None => None,
        Some(n) if n >= 1 => Some(n as usize),
        Some(n) => return Err(input(format!("iterations must be at least 1, got {n}")).into()),
    };
    if let Some(m) = bone_map {
        if let Ok(name) = m.extract::<String>() {
            match Preset::parse(&name) {
                Some(p) => o.preset = Some(p),
                None => {
                    let text = std::fs::read_to_string(&name).map_err(|e| {
                        input(format!(
                            "bone_map '{name}' is neither a preset nor a readable bone-map file: {e}"
                        ))
                    })?;
                    o.bone_map =
                        Some(BoneMap::from_json(&text).map_err(crate::errors::Error::from)?);
                }
            }
        } else {
            let dict: BTreeMap<String, String> = m.extract().map_err(|_| {
                input("bone_map: a preset name, a bone-map JSON file, or a {canonical joint: take joint} dict")
            })?;
            o.bone_map = Some(to_bone_map(&dict, None));
        }
    }
    Ok(o)
}

/// Checks `process_take`'s options without processing a take (raises
/// `InputError`): a cluster run refuses bad options once, before any task.
#[pyfunction]
#[pyo3(signature = (task, *, every = None, fps = None, bone_map = None, scale = None, iterations = None))]
pub fn _check_take_options(
    task: &str,
    every: Option<usize>,
    fps: Option<f32>,
    bone_map: Option<&Bound<'_, PyAny>>,
    scale: Option<f32>,
    iterations: Option<i64>,
) -> PyResult<()> {
    take_task(task, every, fps).map_err(PyErr::from)?;
    take_options(bone_map, scale, iterations)?;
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
/// ``fps``, ``seconds``, ``error``); a take that cannot be processed is a
/// ``"failed"`` line, not an exception. Bad arguments raise ``InputError``.
#[pyfunction]
#[pyo3(signature = (task, input_dir, take, output_dir, *, every = None, fps = None, bone_map = None, scale = None, model = None, iterations = None, overwrite = false))]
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
    overwrite: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let task = take_task(task, every, fps).map_err(PyErr::from)?;
    let opts = take_options(bone_map, scale, iterations)?;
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
