//! `Skeleton` and `Motion`: immutable Python views of the Rust core types.
//! Array properties return new numpy arrays (copies) each time they are read.

use std::sync::Arc;

use numpy::{PyArray1, PyArray2, PyArray3};
use phasemp_motion::{Joint, Motion, Skeleton};
use pyo3::prelude::*;

use crate::arrays;
use crate::errors::{guard, input, run, Result};

/// A joint hierarchy: names, parents (parents before children, joint 0 the
/// root) and rest offsets from the parent (metres).
#[pyclass(module = "phasemp._native", name = "Skeleton", frozen)]
#[derive(Clone)]
pub struct PySkeleton {
    pub inner: Arc<Skeleton>,
}

impl PySkeleton {
    fn build(names: Vec<String>, parents: Vec<i64>, offsets: Vec<glam::Vec3>) -> Result<Skeleton> {
        let n = names.len();
        if parents.len() != n || offsets.len() != n {
            return Err(input(format!(
                "skeleton: {n} names, {} parents and {} offsets; they must match",
                parents.len(),
                offsets.len()
            )));
        }
        let joints = names
            .into_iter()
            .zip(parents)
            .zip(offsets)
            .map(|((name, parent), offset)| {
                let parent = match parent {
                    p if p < 0 => None,
                    p => Some(p as usize),
                };
                Joint {
                    name,
                    parent,
                    offset,
                    channels: vec![],
                    end_site: None,
                }
            })
            .collect();
        Ok(Skeleton::new(joints)?)
    }
}

#[pymethods]
impl PySkeleton {
    #[new]
    fn new(names: Vec<String>, parents: Vec<i64>, offsets: &Bound<'_, PyAny>) -> PyResult<Self> {
        guard(|| {
            let offsets = arrays::vec3s_2d(offsets, "offsets")?;
            Ok(PySkeleton {
                inner: Arc::new(Self::build(names, parents, offsets)?),
            })
        })
    }

    /// Joint names, `J` strings.
    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner.names().map(str::to_string).collect()
    }

    /// Parent index of each joint, `(J,)` int32, −1 for the root.
    #[getter]
    fn parents<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<i32>>> {
        guard(|| {
            Ok(arrays::parents_to_py(
                py,
                self.inner.joints.iter().map(|j| j.parent),
            ))
        })
    }

    /// Rest offset of each joint from its parent, `(J, 3)` float32, metres.
    #[getter]
    fn offsets<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        guard(|| Ok(arrays::offsets_to_py(py, &self.inner.rest_translations())))
    }

    /// Index of the joint called `name`; `InputError` when there is none.
    fn index(&self, name: &str) -> PyResult<usize> {
        guard(|| {
            self.inner
                .index_of(name)
                .ok_or_else(|| input(format!("no joint called '{name}'")))
        })
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Skeleton({} joints, root '{}')",
            self.inner.len(),
            self.inner.joints[0].name
        )
    }
}

/// A clip: a skeleton, a frame rate and per-frame local transforms.
///
/// * `translations`: `(F, J, 3)` float32, metres — each joint's local
///   translation in its parent's frame (the root's is its global position).
/// * `rotations`: `(F, J, 4)` float32 unit quaternions in `(w, x, y, z)` order
///   (Blender's), local to the parent.
#[pyclass(module = "phasemp._native", name = "Motion", frozen)]
pub struct PyMotion {
    pub inner: Motion,
}

impl PyMotion {
    pub fn wrap(inner: Motion) -> PyMotion {
        PyMotion { inner }
    }
}

#[pymethods]
impl PyMotion {
    #[new]
    fn new(
        skeleton: &Bound<'_, PySkeleton>,
        translations: &Bound<'_, PyAny>,
        rotations: &Bound<'_, PyAny>,
        fps: f32,
    ) -> PyResult<Self> {
        guard(|| {
            let skel = skeleton.get().inner.clone();
            let (f, j, t) = arrays::vec3s_3d(translations, "translations")?;
            let (fr, jr, r) = arrays::quats_3d(rotations, "rotations")?;
            if j != skel.len() || jr != skel.len() || f != fr {
                return Err(input(format!(
                    "translations {:?} and rotations {:?} must be (F, {n}, 3) and (F, {n}, 4) for a skeleton of {n} joints",
                    (f, j, 3),
                    (fr, jr, 4),
                    n = skel.len()
                )));
            }
            Ok(PyMotion::wrap(Motion::new(skel, fps, t, r)?))
        })
    }

    #[getter]
    fn skeleton(&self) -> PySkeleton {
        PySkeleton {
            inner: self.inner.skeleton.clone(),
        }
    }

    /// Joint names, `J` strings.
    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner.skeleton.names().map(str::to_string).collect()
    }

    /// `(J,)` int32 parent indices, −1 for the root.
    #[getter]
    fn parents<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<i32>>> {
        guard(|| {
            Ok(arrays::parents_to_py(
                py,
                self.inner.skeleton.joints.iter().map(|j| j.parent),
            ))
        })
    }

    /// `(J, 3)` float32 rest offsets, metres.
    #[getter]
    fn offsets<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        guard(|| {
            Ok(arrays::offsets_to_py(
                py,
                &self.inner.skeleton.rest_translations(),
            ))
        })
    }

    /// `(F, J, 3)` float32 local translations, metres.
    #[getter]
    fn translations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f32>>> {
        guard(|| {
            Ok(arrays::vec3s_to_py(
                py,
                self.inner.frames(),
                self.inner.joints(),
                &self.inner.translations,
            ))
        })
    }

    /// `(F, J, 4)` float32 local unit quaternions `(w, x, y, z)`.
    #[getter]
    fn rotations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f32>>> {
        guard(|| {
            Ok(arrays::quats_to_py(
                py,
                self.inner.frames(),
                self.inner.joints(),
                &self.inner.rotations,
            ))
        })
    }

    /// Frames per second.
    #[getter]
    fn fps(&self) -> f32 {
        self.inner.fps
    }

    /// Number of frames `F`.
    #[getter]
    fn frames(&self) -> usize {
        self.inner.frames()
    }

    /// Number of joints `J`.
    #[getter]
    fn joints(&self) -> usize {
        self.inner.joints()
    }

    /// Global joint positions by forward kinematics, `(F, J, 3)` float32, metres.
    fn global_positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f32>>> {
        let p = run(py, || Ok(self.inner.global_positions()))?;
        guard(|| {
            Ok(arrays::vec3s_to_py(
                py,
                self.inner.frames(),
                self.inner.joints(),
                &p,
            ))
        })
    }

    /// Global joint rotations, `(F, J, 4)` float32 `(w, x, y, z)`.
    fn global_rotations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f32>>> {
        let q = run(py, || Ok(self.inner.global_rotations()))?;
        guard(|| {
            Ok(arrays::quats_to_py(
                py,
                self.inner.frames(),
                self.inner.joints(),
                &q,
            ))
        })
    }

    /// Frames `start..end` (end excluded) as a new motion.
    fn slice(&self, start: usize, end: usize) -> PyResult<PyMotion> {
        guard(|| Ok(PyMotion::wrap(self.inner.slice(start, end)?)))
    }

    fn __len__(&self) -> usize {
        self.inner.frames()
    }

    fn __repr__(&self) -> String {
        format!(
            "Motion({} frames, {} joints, {} fps)",
            self.inner.frames(),
            self.inner.joints(),
            self.inner.fps
        )
    }
}
