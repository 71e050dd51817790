//! `Model`: the networks a learned task needs (the motion prior, its frozen
//! copy for the fit's kernels, and the PAE when the prior reads phase).
//! Loaded once and passed to every task; immutable and shareable across threads.

use std::path::PathBuf;
use std::sync::{Arc, OnceLock};

use phasemp_fit::Models;
use phasemp_prior::embedded::Shipped;
use pyo3::prelude::*;

use crate::errors::{input, run, Error, Result};

/// A motion prior with its phase model, ready for the learned tasks.
///
/// ``Model()`` or ``Model("phase")``: the embedded default (phase-conditioned);
/// ``Model("nophase")``: the embedded ablation without phase;
/// ``Model.load(directory)``: a prior saved by ``phasemp train prior``
/// (``prior.bpk`` and ``prior.json``) with the embedded PAE.
#[pyclass(module = "phasemp._native", name = "Model", frozen)]
#[derive(Clone)]
pub struct PyModel {
    pub inner: Arc<Models>,
    origin: String,
    /// How to make it again (pickling, for cluster workers).
    recipe: Recipe,
}

#[derive(Clone)]
enum Recipe {
    Embedded(String),
    Directory(PathBuf),
}

/// The embedded default, loaded on first use and shared (tasks called
/// without `model=`).
static DEFAULT: OnceLock<Arc<Models>> = OnceLock::new();

fn shipped(name: &str) -> Result<Shipped> {
    match name {
        "phase" => Ok(Shipped::Phase),
        "nophase" => Ok(Shipped::NoPhase),
        other => Err(input(format!(
            "unknown embedded model '{other}': 'phase' (the default) or 'nophase'"
        ))),
    }
}

impl PyModel {
    /// `model`'s networks, or the embedded default's.
    pub fn models_or_default(py: Python<'_>, model: Option<&PyModel>) -> PyResult<Arc<Models>> {
        if let Some(m) = model {
            return Ok(m.inner.clone());
        }
        if let Some(m) = DEFAULT.get() {
            return Ok(m.clone());
        }
        let loaded = run(py, || Ok(Arc::new(Models::embedded(Shipped::Phase)?)))?;
        Ok(DEFAULT.get_or_init(|| loaded).clone())
    }
}

#[pymethods]
impl PyModel {
    #[new]
    #[pyo3(signature = (name = "phase"))]
    fn new(py: Python<'_>, name: &str) -> PyResult<Self> {
        let which = shipped(name).map_err(PyErr::from)?;
        if which == Shipped::Phase {
            return Ok(PyModel {
                inner: PyModel::models_or_default(py, None)?,
                origin: "embedded 'phase'".into(),
                recipe: Recipe::Embedded(name.into()),
            });
        }
        let inner = run(py, || Ok(Arc::new(Models::embedded(which)?)))?;
        Ok(PyModel {
            inner,
            origin: format!("embedded '{name}'"),
            recipe: Recipe::Embedded(name.into()),
        })
    }

    /// A prior trained by ``phasemp train prior`` from ``directory``
    /// (``prior.bpk``, ``prior.json``); ``ModelError`` when the files are
    /// missing, corrupt or of another state layout.
    #[staticmethod]
    fn load(py: Python<'_>, directory: PathBuf) -> PyResult<Self> {
        let dir = directory.clone();
        let inner = run(py, move || {
            Ok(Arc::new(Models::load(&dir, None).map_err(
                |e| match Error::from(e) {
                    // A path the user gave that does not hold a model is the model's problem, not the arrays'.
                    Error::Input(msg) => Error::Model(msg),
                    other => other,
                },
            )?))
        })?;
        Ok(PyModel {
            inner,
            origin: directory.display().to_string(),
            recipe: Recipe::Directory(directory),
        })
    }

    /// Pickles as the way it was made (``Model(name)`` or ``Model.load(dir)``),
    /// so a model can be sent to cluster workers; they load it again.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let class = py.get_type::<PyModel>();
        Ok(match &self.recipe {
            Recipe::Embedded(name) => (
                class.into_any(),
                (name.clone(),).into_pyobject(py)?.into_any(),
            ),
            Recipe::Directory(dir) => (
                class.getattr("load")?,
                (dir.clone(),).into_pyobject(py)?.into_any(),
            ),
        })
    }

    /// True when the prior reads phase (the default), False for the ablation.
    #[getter]
    fn uses_phase(&self) -> bool {
        self.inner.uses_phase()
    }

    /// The frame rate the prior works at (motions must be at it).
    #[getter]
    fn fps(&self) -> f32 {
        self.inner.prior.config().fps
    }

    /// Phase features the prior reads per frame (0 for the ablation).
    #[getter]
    fn phase_features(&self) -> usize {
        self.inner.prior.config().phase_features
    }

    fn __repr__(&self) -> String {
        format!(
            "Model({}, {}, {} fps)",
            self.origin,
            if self.uses_phase() {
                "phase"
            } else {
                "no phase"
            },
            self.fps()
        )
    }
}
