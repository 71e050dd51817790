//! `Model`: the networks a learned task needs (the motion prior, its frozen
//! copy for the fit's kernels, and the PAE when the prior reads phase).
//! Loaded once and passed to every task; immutable and shareable across threads.

use std::path::PathBuf;
use std::sync::{Arc, OnceLock};

use phasemp_fit::learned::Network;
use phasemp_fit::Models;
use phasemp_prior::embedded::Shipped;
use pyo3::prelude::*;

use crate::errors::{input, run, Error, Result};

/// The networks of the learned tasks: the completion network, the motion
/// prior and its phase model.
///
/// ``Model()`` or ``Model("phase")``: the embedded default (phase-conditioned);
/// ``Model("nophase")``: the embedded prior without phase (quality mode's ablation);
/// ``Model(name, network=directory)``: either prior with a completion network
/// saved by ``phasemp train completion`` (e.g. fine-tuned on your library);
/// ``Model.load(directory)``: a completion network saved by ``phasemp train
/// completion`` (``completion.bpk``, ``completion.json``; e.g. fine-tuned on
/// your library) with the embedded prior, or a prior saved by ``phasemp train
/// prior`` (``prior.bpk``, ``prior.json``) with the embedded network.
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
    /// `Model(name, network=…)`.
    Embedded(String, Option<PathBuf>),
    Directory(PathBuf),
}

/// Loading errors of a folder the user named are the model's, not the arrays'.
fn as_model_error(e: phasemp_fit::FitError) -> Error {
    match Error::from(e) {
        Error::Input(msg) => Error::Model(msg),
        other => other,
    }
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
    #[pyo3(signature = (name = "phase", *, network = None))]
    fn new(py: Python<'_>, name: &str, network: Option<PathBuf>) -> PyResult<Self> {
        let which = shipped(name).map_err(PyErr::from)?;
        let recipe = Recipe::Embedded(name.into(), network.clone());
        let Some(dir) = network else {
            if which == Shipped::Phase {
                return Ok(PyModel {
                    inner: PyModel::models_or_default(py, None)?,
                    origin: "embedded 'phase'".into(),
                    recipe,
                });
            }
            let inner = run(py, || Ok(Arc::new(Models::embedded(which)?)))?;
            return Ok(PyModel {
                inner,
                origin: format!("embedded '{name}'"),
                recipe,
            });
        };
        let origin = format!("embedded '{name}' prior, network {}", dir.display());
        let inner = run(py, move || {
            let network = Network::load(&dir).map_err(as_model_error)?;
            Ok(Arc::new(Models::embedded(which)?.with_network(network)))
        })?;
        Ok(PyModel {
            inner,
            origin,
            recipe,
        })
    }

    /// The networks saved in ``directory``: a completion network from
    /// ``phasemp train completion`` (``completion.json``; the embedded prior
    /// beside it) or a prior from ``phasemp train prior`` (``prior.json``; the
    /// embedded completion network beside it). ``ModelError`` when the files
    /// are missing, corrupt or of another layout.
    #[staticmethod]
    fn load(py: Python<'_>, directory: PathBuf) -> PyResult<Self> {
        let dir = directory.clone();
        let inner = run(py, move || {
            let loaded = if dir.join("completion.json").is_file() {
                Network::load(&dir)
                    .and_then(|n| Ok(Models::embedded(Shipped::Phase)?.with_network(n)))
            } else {
                Models::load(&dir, None)
            };
            // A path the user gave that does not hold a model is the model's problem, not the arrays'.
            Ok(Arc::new(loaded.map_err(as_model_error)?))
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
            Recipe::Embedded(name, None) => (
                class.into_any(),
                (name.clone(),).into_pyobject(py)?.into_any(),
            ),
            Recipe::Embedded(name, Some(dir)) => {
                // Keyword arguments do not pickle through `__reduce__`: a helper rebuilds it.
                let module = py.import("phasemp._native")?;
                (
                    module.getattr("_model_with_network")?,
                    (name.clone(), dir.clone()).into_pyobject(py)?.into_any(),
                )
            }
            Recipe::Directory(dir) => (
                class.getattr("load")?,
                (dir.clone(),).into_pyobject(py)?.into_any(),
            ),
        })
    }

    /// Where the completion network came from: ``"embedded"`` or its folder.
    #[getter]
    fn network(&self) -> String {
        match &self.recipe {
            Recipe::Embedded(_, Some(dir)) => dir.display().to_string(),
            Recipe::Directory(dir) if dir.join("completion.json").is_file() => {
                dir.display().to_string()
            }
            _ => "embedded".into(),
        }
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

/// `Model(name, network=directory)` for unpickling.
#[pyfunction]
pub fn _model_with_network(py: Python<'_>, name: &str, network: PathBuf) -> PyResult<PyModel> {
    PyModel::new(py, name, Some(network))
}
