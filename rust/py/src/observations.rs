//! The CLI's JSON observation files (`phasemp_fit::formats`) as arrays:
//! 3D joint positions (fill, track) and 2D keypoints with a camera (lift2d).

use std::path::PathBuf;

use glam::Vec2;
use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray2, PyArray3};
use phasemp_fit::formats;
use phasemp_prior::state::JOINTS;
use pyo3::prelude::*;

use crate::camera::PyCamera;
use crate::errors::{run, Error};

type Positions<'py> = (Bound<'py, PyArray3<f32>>, Bound<'py, PyArray2<f32>>, f32);
type Keypoints2d<'py> = (
    Bound<'py, PyArray3<f32>>,
    Bound<'py, PyArray2<f32>>,
    PyCamera,
    f32,
);

/// A 3D positions file → ``(positions, weights, fps)``: ``positions``
/// ``(F, 21, 3)`` metres in canonical joint order, NaN where not seen;
/// ``weights`` ``(F, 21)``. Ready for :func:`fit_positions`.
#[pyfunction]
pub fn load_positions(py: Python<'_>, path: PathBuf) -> PyResult<Positions<'_>> {
    let (obs, fps) = run(py, || formats::read_positions(&path).map_err(Error::from))?;
    let f = obs.frames();
    let flat: Vec<f32> = obs
        .positions
        .iter()
        .zip(&obs.weights)
        .flat_map(|(p, w)| {
            if *w > 0.0 {
                p.to_array()
            } else {
                [f32::NAN; 3]
            }
        })
        .collect();
    let positions = Array3::from_shape_vec((f, JOINTS, 3), flat)
        .expect("F * J * 3")
        .into_pyarray(py);
    let weights = Array2::from_shape_vec((f, JOINTS), obs.weights)
        .expect("F * J")
        .into_pyarray(py);
    Ok((positions, weights, fps))
}

/// A 2D keypoints file (``canonical`` or ``coco17`` layout) → ``(keypoints,
/// confidence, camera, fps)``: ``keypoints`` ``(F, 21, 2)`` pixels on the
/// canonical joints (COCO-17 mapped), NaN where not seen; ``confidence``
/// ``(F, 21)``; the file's :class:`Camera` (the benchmark's when it has none).
/// Ready for :func:`lift2d` (``layout="canonical"``).
#[pyfunction]
pub fn load_keypoints(py: Python<'_>, path: PathBuf) -> PyResult<Keypoints2d<'_>> {
    let (obs, fps) = run(py, || formats::read_keypoints(&path).map_err(Error::from))?;
    let kp = obs.keypoints.expect("a keypoints file has keypoints");
    let f = kp.points.len() / JOINTS;
    let flat: Vec<f32> = kp
        .points
        .iter()
        .zip(&kp.confidence)
        .flat_map(|(p, c): (&Vec2, &f32)| {
            if *c > 0.0 {
                p.to_array()
            } else {
                [f32::NAN; 2]
            }
        })
        .collect();
    let points = Array3::from_shape_vec((f, JOINTS, 2), flat)
        .expect("F * J * 2")
        .into_pyarray(py);
    let confidence = Array2::from_shape_vec((f, JOINTS), kp.confidence)
        .expect("F * J")
        .into_pyarray(py);
    Ok((points, confidence, PyCamera { inner: kp.camera }, fps))
}
