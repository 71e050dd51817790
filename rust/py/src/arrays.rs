//! numpy ⇄ Rust conversions. Every input failure is an `InputError` that names
//! the argument and the shape it should have.
//!
//! Conventions of the Python API:
//! * positions and translations: `float32`, metres, last axis `(x, y, z)`;
//! * rotations: `float32` unit quaternions, last axis `(w, x, y, z)` — Blender's
//!   order, not glam's `(x, y, z, w)`.

use glam::{Quat, Vec2, Vec3};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayLikeDyn};
use pyo3::prelude::*;

use crate::errors::{input, Result};

/// Reads any array-like of numbers as `f32` with the shape `[.., last]`
/// (`lead` leading axes), returning the leading shape and the flat values.
fn read_f32(
    obj: &Bound<'_, PyAny>,
    name: &str,
    lead: usize,
    last: usize,
) -> Result<(Vec<usize>, Vec<f32>)> {
    let (shape, flat) = read_f32_any(obj, name, lead, last)?;
    if let Some(i) = flat.iter().position(|v| !v.is_finite()) {
        return Err(input(format!("{name}: non-finite value at flat index {i}")));
    }
    Ok((shape, flat))
}

/// [`read_f32`] that lets NaN and infinities through (where they mean "not seen").
fn read_f32_any(
    obj: &Bound<'_, PyAny>,
    name: &str,
    lead: usize,
    last: usize,
) -> Result<(Vec<usize>, Vec<f32>)> {
    let want = shape_text(lead, last);
    let arr = obj
        .extract::<PyArrayLikeDyn<'_, f32, AllowTypeChange>>()
        .map_err(|e| {
            input(format!(
                "{name}: expected a numeric array of shape {want}: {e}"
            ))
        })?;
    let view = arr.as_array();
    let shape = view.shape().to_vec();
    if shape.len() != lead + 1 || shape[lead] != last {
        return Err(input(format!(
            "{name}: expected shape {want}, got {:?}",
            shape
        )));
    }
    let flat: Vec<f32> = view.iter().copied().collect();
    Ok((shape[..lead].to_vec(), flat))
}

fn shape_text(lead: usize, last: usize) -> String {
    match lead {
        1 => format!("(J, {last})"),
        _ => format!("(F, J, {last})"),
    }
}

/// `(F, J, 3)` → `(F, J, [F * J] vectors)`; NaN allowed (it marks a joint not seen).
pub fn vec3s_3d_unseen(obj: &Bound<'_, PyAny>, name: &str) -> Result<(usize, usize, Vec<Vec3>)> {
    let (lead, flat) = read_f32_any(obj, name, 2, 3)?;
    Ok((
        lead[0],
        lead[1],
        flat.chunks_exact(3).map(Vec3::from_slice).collect(),
    ))
}

/// `(F, J, 2)` → `(F, J, [F * J] points)`; NaN allowed (it marks a joint not seen).
pub fn vec2s_3d_unseen(obj: &Bound<'_, PyAny>, name: &str) -> Result<(usize, usize, Vec<Vec2>)> {
    let (lead, flat) = read_f32_any(obj, name, 2, 2)?;
    Ok((
        lead[0],
        lead[1],
        flat.chunks_exact(2).map(Vec2::from_slice).collect(),
    ))
}

/// `(F, J)` finite numbers → `[F * J]` values.
pub fn per_joint(
    obj: &Bound<'_, PyAny>,
    name: &str,
    frames: usize,
    joints: usize,
) -> Result<Vec<f32>> {
    let arr = obj
        .extract::<PyArrayLikeDyn<'_, f32, AllowTypeChange>>()
        .map_err(|e| {
            input(format!(
                "{name}: expected a numeric array of shape ({frames}, {joints}): {e}"
            ))
        })?;
    let view = arr.as_array();
    if view.shape() != [frames, joints] {
        return Err(input(format!(
            "{name}: expected shape ({frames}, {joints}), got {:?}",
            view.shape()
        )));
    }
    let flat: Vec<f32> = view.iter().copied().collect();
    if let Some(i) = flat.iter().position(|v| !v.is_finite()) {
        return Err(input(format!(
            "{name}: non-finite value at frame {}, joint {}",
            i / joints,
            i % joints
        )));
    }
    Ok(flat)
}

/// `[F * C]` values → `(F, C)` float32.
pub fn table_to_py<'py>(
    py: Python<'py>,
    frames: usize,
    values: &[f32],
) -> Bound<'py, PyArray2<f32>> {
    let c = if frames == 0 {
        0
    } else {
        values.len() / frames
    };
    Array2::from_shape_vec((frames, c), values.to_vec())
        .expect("length is frames * columns")
        .into_pyarray(py)
}

/// `(J, 3)` → `[J]` vectors.
pub fn vec3s_2d(obj: &Bound<'_, PyAny>, name: &str) -> Result<Vec<Vec3>> {
    let (_, flat) = read_f32(obj, name, 1, 3)?;
    Ok(flat.chunks_exact(3).map(Vec3::from_slice).collect())
}

/// `(F, J, 3)` → `(F, J, [F * J] vectors)`.
pub fn vec3s_3d(obj: &Bound<'_, PyAny>, name: &str) -> Result<(usize, usize, Vec<Vec3>)> {
    let (lead, flat) = read_f32(obj, name, 2, 3)?;
    Ok((
        lead[0],
        lead[1],
        flat.chunks_exact(3).map(Vec3::from_slice).collect(),
    ))
}

/// `(F, J, 4)` quaternions `(w, x, y, z)` → `(F, J, [F * J] unit quaternions)`.
/// Each is normalised; a zero one is an error.
pub fn quats_3d(obj: &Bound<'_, PyAny>, name: &str) -> Result<(usize, usize, Vec<Quat>)> {
    let (lead, flat) = read_f32(obj, name, 2, 4)?;
    let j = lead[1].max(1);
    let mut out = Vec::with_capacity(flat.len() / 4);
    for (i, c) in flat.chunks_exact(4).enumerate() {
        let q = Quat::from_xyzw(c[1], c[2], c[3], c[0]);
        let n = q.length();
        if n.is_nan() || n <= 1e-6 {
            return Err(input(format!(
                "{name}: zero quaternion at frame {}, joint {}",
                i / j,
                i % j
            )));
        }
        out.push(q / n);
    }
    Ok((lead[0], lead[1], out))
}

/// A `(F,)` boolean mask from any array-like (numbers are cast: non-zero is true).
pub fn mask(obj: &Bound<'_, PyAny>, name: &str, frames: usize) -> Result<Vec<bool>> {
    let arr = obj
        .extract::<PyArrayLikeDyn<'_, bool, AllowTypeChange>>()
        .map_err(|e| {
            input(format!(
                "{name}: expected a boolean array of shape ({frames},): {e}"
            ))
        })?;
    let view = arr.as_array();
    if view.shape() != [frames] {
        return Err(input(format!(
            "{name}: expected shape ({frames},) (one entry per frame), got {:?}",
            view.shape()
        )));
    }
    Ok(view.iter().copied().collect())
}

/// `[F * J]` vectors → `(F, J, 3)` float32.
pub fn vec3s_to_py<'py>(
    py: Python<'py>,
    frames: usize,
    joints: usize,
    v: &[Vec3],
) -> Bound<'py, PyArray3<f32>> {
    let flat: Vec<f32> = v.iter().flat_map(|p| p.to_array()).collect();
    Array3::from_shape_vec((frames, joints, 3), flat)
        .expect("length is frames * joints * 3")
        .into_pyarray(py)
}

/// `[F * J]` quaternions → `(F, J, 4)` float32 in `(w, x, y, z)` order.
pub fn quats_to_py<'py>(
    py: Python<'py>,
    frames: usize,
    joints: usize,
    q: &[Quat],
) -> Bound<'py, PyArray3<f32>> {
    let flat: Vec<f32> = q.iter().flat_map(|q| [q.w, q.x, q.y, q.z]).collect();
    Array3::from_shape_vec((frames, joints, 4), flat)
        .expect("length is frames * joints * 4")
        .into_pyarray(py)
}

/// `[J]` vectors → `(J, 3)` float32.
pub fn offsets_to_py<'py>(py: Python<'py>, v: &[Vec3]) -> Bound<'py, PyArray2<f32>> {
    let flat: Vec<f32> = v.iter().flat_map(|p| p.to_array()).collect();
    Array2::from_shape_vec((v.len(), 3), flat)
        .expect("length is joints * 3")
        .into_pyarray(py)
}

/// Parent indices → `(J,)` int32, −1 for the root.
pub fn parents_to_py<'py>(
    py: Python<'py>,
    parents: impl Iterator<Item = Option<usize>>,
) -> Bound<'py, PyArray1<i32>> {
    Array1::from_iter(parents.map(|p| p.map_or(-1, |p| p as i32))).into_pyarray(py)
}
