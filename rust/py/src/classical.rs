//! The classical methods: resampling, in-betweening known frames (interp,
//! bezier) and smoothing (butterworth, savgol).

use phasemp_eval::baselines;
use phasemp_motion::resample as rs;
use pyo3::prelude::*;

use crate::arrays;
use crate::errors::run;
use crate::motion::PyMotion;
use crate::progress::{CancelToken, Progress};

// The Python defaults below are literals (so that they show in the signature);
// they must stay the benchmark's.
const _: () = assert!(baselines::butterworth::DEFAULT_CUTOFF_HZ == 3.0);
const _: () = assert!(baselines::butterworth::DEFAULT_ORDER == 4);
const _: () = assert!(baselines::savgol::DEFAULT_WINDOW == 9);
const _: () = assert!(baselines::savgol::DEFAULT_ORDER == 3);

/// `motion` at `fps` frames per second (linear / spherical interpolation; the
/// first frame and the time span are kept).
#[pyfunction]
pub fn resample(py: Python<'_>, motion: &Bound<'_, PyMotion>, fps: f32) -> PyResult<PyMotion> {
    let m = &motion.get().inner;
    run(py, || Ok(PyMotion::wrap(rs::resample(m, fps)?)))
}

/// Root LERP and local rotation SLERP between the frames where `known` is true;
/// known frames come back bit-for-bit.
#[pyfunction]
#[pyo3(signature = (motion, known, *, progress = None, cancel = None))]
pub fn interp(
    py: Python<'_>,
    motion: &Bound<'_, PyMotion>,
    known: &Bound<'_, PyAny>,
    progress: Option<Py<PyAny>>,
    cancel: Option<PyRef<'_, CancelToken>>,
) -> PyResult<PyMotion> {
    let m = &motion.get().inner;
    let known = arrays::mask(known, "known", m.frames())?;
    let p = Progress::new(progress, cancel.as_deref());
    run(py, || {
        p.step(|| Ok(PyMotion::wrap(baselines::interp_motion(m, &known)?)))
    })
}

/// Per-channel Bézier through the known frames with Blender's auto-clamped
/// handles; known frames come back bit-for-bit.
#[pyfunction]
#[pyo3(signature = (motion, known, *, progress = None, cancel = None))]
pub fn bezier(
    py: Python<'_>,
    motion: &Bound<'_, PyMotion>,
    known: &Bound<'_, PyAny>,
    progress: Option<Py<PyAny>>,
    cancel: Option<PyRef<'_, CancelToken>>,
) -> PyResult<PyMotion> {
    let m = &motion.get().inner;
    let known = arrays::mask(known, "known", m.frames())?;
    let p = Progress::new(progress, cancel.as_deref());
    run(py, || {
        p.step(|| Ok(PyMotion::wrap(baselines::bezier_motion(m, &known)?)))
    })
}

/// Zero-phase Butterworth low-pass of the root translation and the rotations.
#[pyfunction]
#[pyo3(signature = (motion, cutoff_hz = 3.0, order = 4, *, progress = None, cancel = None))]
pub fn butterworth(
    py: Python<'_>,
    motion: &Bound<'_, PyMotion>,
    cutoff_hz: f32,
    order: usize,
    progress: Option<Py<PyAny>>,
    cancel: Option<PyRef<'_, CancelToken>>,
) -> PyResult<PyMotion> {
    let m = &motion.get().inner;
    let p = Progress::new(progress, cancel.as_deref());
    run(py, || {
        p.step(|| {
            Ok(PyMotion::wrap(baselines::butterworth_motion(
                m, cutoff_hz, order,
            )?))
        })
    })
}

/// Savitzky–Golay smoothing (odd `window`, polynomial `order` < window) of the
/// root translation and the rotations.
#[pyfunction]
#[pyo3(signature = (motion, window = 9, order = 3, *, progress = None, cancel = None))]
pub fn savgol(
    py: Python<'_>,
    motion: &Bound<'_, PyMotion>,
    window: usize,
    order: usize,
    progress: Option<Py<PyAny>>,
    cancel: Option<PyRef<'_, CancelToken>>,
) -> PyResult<PyMotion> {
    let m = &motion.get().inner;
    let p = Progress::new(progress, cancel.as_deref());
    run(py, || {
        p.step(|| Ok(PyMotion::wrap(baselines::savgol_motion(m, window, order)?)))
    })
}
