//! `Camera`: the pinhole camera that saw 2D keypoints (for `lift2d`).

use glam::{Quat, Vec2, Vec3};
use phasemp_eval::camera::Camera;
use pyo3::prelude::*;

use crate::errors::{guard, input};

/// A pinhole camera, Y up, looking down its −Z axis.
///
/// * ``focal``: focal length, pixels; ``principal``: principal point
///   ``(u, v)``, pixels; ``size``: image ``(width, height)``, pixels;
/// * ``position``: camera centre in world space, metres;
/// * ``rotation``: camera-to-world unit quaternion ``(w, x, y, z)``.
///
/// ``Camera()`` is the benchmark's: f = 1000 px, 1920×1080, at (0, 1.2, 8) m
/// looking toward −Z.
#[pyclass(module = "phasemp._native", name = "Camera", frozen)]
#[derive(Clone)]
pub struct PyCamera {
    pub inner: Camera,
}

#[pymethods]
impl PyCamera {
    #[new]
    #[pyo3(signature = (focal = 1000.0, principal = (960.0, 540.0), size = (1920, 1080), position = (0.0, 1.2, 8.0), rotation = (1.0, 0.0, 0.0, 0.0)))]
    fn new(
        focal: f32,
        principal: (f32, f32),
        size: (u32, u32),
        position: (f32, f32, f32),
        rotation: (f32, f32, f32, f32),
    ) -> PyResult<Self> {
        guard(|| {
            let q = Quat::from_xyzw(rotation.1, rotation.2, rotation.3, rotation.0);
            let n = q.length();
            if !(focal.is_finite() && focal > 0.0) {
                return Err(input(format!(
                    "camera: focal length {focal} px (must be positive)"
                )));
            }
            if !(n.is_finite() && n > 1e-6) {
                return Err(input(
                    "camera: the rotation must be a non-zero quaternion (w, x, y, z)",
                ));
            }
            let position = Vec3::new(position.0, position.1, position.2);
            let principal = Vec2::new(principal.0, principal.1);
            if !position.is_finite() || !principal.is_finite() {
                return Err(input("camera: position and principal point must be finite"));
            }
            Ok(PyCamera {
                inner: Camera {
                    focal,
                    principal,
                    size: [size.0, size.1],
                    position,
                    rotation: q / n,
                },
            })
        })
    }

    #[getter]
    fn focal(&self) -> f32 {
        self.inner.focal
    }

    #[getter]
    fn principal(&self) -> (f32, f32) {
        (self.inner.principal.x, self.inner.principal.y)
    }

    #[getter]
    fn size(&self) -> (u32, u32) {
        (self.inner.size[0], self.inner.size[1])
    }

    #[getter]
    fn position(&self) -> (f32, f32, f32) {
        self.inner.position.into()
    }

    #[getter]
    fn rotation(&self) -> (f32, f32, f32, f32) {
        let q = self.inner.rotation;
        (q.w, q.x, q.y, q.z)
    }

    fn __repr__(&self) -> String {
        let p = self.inner.position;
        format!(
            "Camera(focal={} px, size={}×{}, position=({}, {}, {}))",
            self.inner.focal, self.inner.size[0], self.inner.size[1], p.x, p.y, p.z
        )
    }
}
