//! Similarity Procrustes alignment (Umeyama 1991) and PA-MPJPE.

use glam::{DMat3, DVec3, Vec3};
use nalgebra::{Matrix3, Vector3};

use super::{check_mask, check_pair, counted, Mean, MM};
use crate::error::Result;

/// A similarity transform `x ↦ scale · rotation · x + translation`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Similarity {
    pub scale: f64,
    /// A proper rotation (determinant +1).
    pub rotation: DMat3,
    pub translation: DVec3,
}

impl Similarity {
    pub fn apply(&self, p: Vec3) -> DVec3 {
        self.scale * (self.rotation * p.as_dvec3()) + self.translation
    }
}

/// The similarity (rotation, translation, uniform scale ≥ 0) that best maps
/// `source` onto `target` in least squares, `min Σ |s R x_i + t − y_i|²`, with
/// `det R = +1` (a reflection is never returned: when the best orthogonal map
/// would reflect, the axis of the smallest singular value is flipped, as
/// Umeyama does).
///
/// `source`, `target`: `[points]`, same length. When `source` is a single point
/// (or all points coincide) the scale is 0 and the map sends everything to the
/// target centroid.
pub fn similarity_procrustes(source: &[Vec3], target: &[Vec3]) -> Similarity {
    assert_eq!(
        source.len(),
        target.len(),
        "similarity_procrustes: lengths differ"
    );
    let n = source.len().max(1) as f64;
    let mx = source.iter().map(|p| p.as_dvec3()).sum::<DVec3>() / n;
    let my = target.iter().map(|p| p.as_dvec3()).sum::<DVec3>() / n;
    let mut cov = Matrix3::<f64>::zeros();
    let mut var_x = 0.0;
    for (x, y) in source.iter().zip(target) {
        let dx = x.as_dvec3() - mx;
        let dy = y.as_dvec3() - my;
        cov += Vector3::new(dy.x, dy.y, dy.z) * Vector3::new(dx.x, dx.y, dx.z).transpose();
        var_x += dx.length_squared();
    }
    cov /= n;
    var_x /= n;
    let svd = cov.svd(true, true);
    let (u, v_t) = (svd.u.unwrap(), svd.v_t.unwrap());
    let d = svd.singular_values;
    let mut s = Vector3::new(1.0, 1.0, 1.0);
    if u.determinant() * v_t.determinant() < 0.0 {
        s[d.imin()] = -1.0;
    }
    let r = u * Matrix3::from_diagonal(&s) * v_t;
    let scale = if var_x > 1e-20 {
        d.dot(&s) / var_x
    } else {
        0.0
    };
    let rotation = DMat3::from_cols_array(&[
        r[(0, 0)],
        r[(1, 0)],
        r[(2, 0)],
        r[(0, 1)],
        r[(1, 1)],
        r[(2, 1)],
        r[(0, 2)],
        r[(1, 2)],
        r[(2, 2)],
    ]);
    let translation = my - scale * (rotation * mx);
    Similarity {
        scale,
        rotation,
        translation,
    }
}

/// PA-MPJPE, mm: per frame, the prediction's joints are aligned onto the ground
/// truth's by [`similarity_procrustes`] (over all joints of that frame), then
/// MPJPE.
///
/// `pred`, `gt`: `[frames * joints]` metres; `frames`: frame mask `[frames]`
/// (`None`: all). Item: one (frame, joint) pair.
pub fn pa_mpjpe(
    pred: &[Vec3],
    gt: &[Vec3],
    joints: usize,
    frames: Option<&[bool]>,
) -> Result<Mean> {
    let n = check_pair(pred, gt, joints, "pa_mpjpe")?;
    check_mask(frames, n, "pa_mpjpe")?;
    let mut m = Mean::EMPTY;
    for f in 0..n {
        if !counted(frames, f) {
            continue;
        }
        let p = &pred[f * joints..(f + 1) * joints];
        let g = &gt[f * joints..(f + 1) * joints];
        let sim = similarity_procrustes(p, g);
        for (a, b) in p.iter().zip(g) {
            m.push((sim.apply(*a) - b.as_dvec3()).length() * MM);
        }
    }
    Ok(m)
}
