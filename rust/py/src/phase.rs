//! `extract_phase`: the PAE's per-frame phase of a motion.

use numpy::PyArray2;
use phasemp_pae::PhaseTrack;
use pyo3::prelude::*;

use crate::arrays;
use crate::errors::{input, run};
use crate::model::PyModel;
use crate::motion::PyMotion;

/// Per-frame phase of a motion: for each of ``channels`` latent channels of
/// the periodic autoencoder, ``shift`` (phase, cycles in ``[0, 1)``),
/// ``frequency`` (Hz), ``amplitude`` and ``offset``, each ``(F, channels)``
/// float32, at the motion's frame rate ``fps``.
#[pyclass(module = "phasemp._native", name = "PhaseTrack", frozen)]
pub struct PyPhaseTrack {
    track: PhaseTrack,
    frames: usize,
}

#[pymethods]
impl PyPhaseTrack {
    #[getter]
    fn shift<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        arrays::table_to_py(py, self.frames, &self.track.shift)
    }

    #[getter]
    fn frequency<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        arrays::table_to_py(py, self.frames, &self.track.frequency)
    }

    #[getter]
    fn amplitude<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        arrays::table_to_py(py, self.frames, &self.track.amplitude)
    }

    #[getter]
    fn offset<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        arrays::table_to_py(py, self.frames, &self.track.offset)
    }

    #[getter]
    fn channels(&self) -> usize {
        self.track.channels
    }

    #[getter]
    fn fps(&self) -> f32 {
        self.track.fps
    }

    #[getter]
    fn frames(&self) -> usize {
        self.frames
    }

    fn __repr__(&self) -> String {
        format!(
            "PhaseTrack({} frames, {} channels, {} fps)",
            self.frames, self.track.channels, self.track.fps
        )
    }
}

/// The phase of ``motion`` (the canonical joints by name: ``to_canonical`` or
/// ``retarget`` first for another rig; any frame rate, at least about 2 s)
/// through the PAE of ``model`` (default: the embedded one).
#[pyfunction]
#[pyo3(signature = (motion, *, model = None))]
pub fn extract_phase(
    py: Python<'_>,
    motion: &Bound<'_, PyMotion>,
    model: Option<PyRef<'_, PyModel>>,
) -> PyResult<PyPhaseTrack> {
    let m = &motion.get().inner;
    let models = match model.as_deref() {
        Some(model) if !model.inner.uses_phase() => PyModel::models_or_default(py, None)?,
        other => PyModel::models_or_default(py, other)?,
    };
    let frames = m.frames();
    run(py, || {
        let pae = models
            .pae
            .as_ref()
            .ok_or_else(|| input("the model has no phase network"))?;
        Ok(PyPhaseTrack {
            track: pae.extract_phase(m)?,
            frames,
        })
    })
}
