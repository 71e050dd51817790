//! BVH reading and writing.

use std::path::PathBuf;

use phasemp_motion::bvh::{self, ReadOptions, WriteOptions};
use phasemp_motion::formats;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyString};

use crate::errors::{input, run, Result};
use crate::motion::PyMotion;

fn read_opts(scale: f32) -> Result<ReadOptions> {
    if !(scale.is_finite() && scale != 0.0) {
        return Err(input(format!(
            "scale must be finite and non-zero, got {scale}"
        )));
    }
    Ok(ReadOptions { scale })
}

fn write_opts(scale: f32, precision: usize) -> Result<WriteOptions> {
    if !(scale.is_finite() && scale != 0.0) {
        return Err(input(format!(
            "scale must be finite and non-zero, got {scale}"
        )));
    }
    Ok(WriteOptions { scale, precision })
}

/// Reads a `.bvh` or `.bvh.gz` file, or an ASF/AMC take (`.amc`, `.amc.gz`) on
/// `skeleton` (an `.asf`; default: the one beside it, as CMU lays them out);
/// lengths × `scale` (metres per file unit; default: 0.01 for BVH, the unit
/// an ASF's `:units` state for AMC).
#[pyfunction]
#[pyo3(signature = (path, scale = None, skeleton = None))]
pub fn load_bvh(
    py: Python<'_>,
    path: PathBuf,
    scale: Option<f32>,
    skeleton: Option<PathBuf>,
) -> PyResult<PyMotion> {
    run(py, || {
        if formats::format_of(&path) == Some(formats::Format::Amc) {
            let r = formats::read(&path, skeleton.as_deref(), &read_opts(1.0)?)?;
            let unit = match scale {
                Some(s) => read_opts(s)?.scale,
                None => r.unit.unwrap_or(0.01),
            };
            return Ok(PyMotion::wrap(r.motion.scaled(unit)));
        }
        Ok(PyMotion::wrap(bvh::read_file(
            &path,
            &read_opts(scale.unwrap_or(0.01))?,
        )?))
    })
}

/// Parses BVH text (`str`, or UTF-8 `bytes`).
#[pyfunction]
#[pyo3(signature = (data, scale = 0.01))]
pub fn parse_bvh(py: Python<'_>, data: &Bound<'_, PyAny>, scale: f32) -> PyResult<PyMotion> {
    let bytes: Vec<u8> = if let Ok(s) = data.cast::<PyString>() {
        s.to_str()?.as_bytes().to_vec()
    } else if let Ok(b) = data.cast::<PyBytes>() {
        b.as_bytes().to_vec()
    } else {
        return Err(input("data: expected str or bytes").into());
    };
    run(py, || {
        Ok(PyMotion::wrap(bvh::parse_bytes(
            &bytes,
            &read_opts(scale)?,
        )?))
    })
}

/// Writes a motion as BVH (gzip when the name ends in `.gz`); lengths ×
/// `scale` (file units per metre), `precision` decimals.
#[pyfunction]
#[pyo3(signature = (motion, path, scale = 100.0, precision = 6))]
pub fn save_bvh(
    py: Python<'_>,
    motion: &Bound<'_, PyMotion>,
    path: PathBuf,
    scale: f32,
    precision: usize,
) -> PyResult<()> {
    let m = &motion.get().inner;
    run(py, || {
        Ok(bvh::write_file(&path, m, &write_opts(scale, precision)?)?)
    })
}

/// The BVH text of a motion.
#[pyfunction]
#[pyo3(signature = (motion, scale = 100.0, precision = 6))]
pub fn bvh_string(
    py: Python<'_>,
    motion: &Bound<'_, PyMotion>,
    scale: f32,
    precision: usize,
) -> PyResult<String> {
    let m = &motion.get().inner;
    run(py, || {
        Ok(bvh::write_string(m, &write_opts(scale, precision)?))
    })
}
