//! `bezier`: per channel cubic Bézier curves through the keys with Blender's
//! default *auto-clamped* handles, the way an animator's F-curves interpolate
//! keys in Blender's Graph Editor.
//!
//! # The handles (what is implemented)
//!
//! Modelled on Blender's F-curve handle computation for `HD_AUTO_ANIM`
//! ("Auto Clamped", the default handle type of new keys) with the F-curve's
//! default *auto handle smoothing* `None` and *constant* extrapolation. For a key
//! `p2 = (x, y)` with neighbouring keys `p1` (before) and `p3` (after):
//!
//! 1. A missing neighbour (first or last key) is mirrored: `p1 = 2·p2 − p3`
//!    or `p3 = 2·p2 − p1`.
//! 2. `a = p2 − p1`, `b = p3 − p2`; their lengths are the *x* distances
//!    `la = a.x`, `lb = b.x` (F-curves measure time only); a zero length counts as 1.
//! 3. Handle direction `d = b / lb + a / la`, so `d.x = 2` and `d.y` is the sum of
//!    the two neighbouring slopes: the handle's slope is the mean of the slopes to
//!    the neighbours (Blender's auto handle).
//! 4. `la = min(la, 5·lb)`, then `lb = min(lb, 5·la)` (limits very unequal spans).
//! 5. Left handle `p2 − d · la / (2.5614 · d.x)`, right handle `p2 + d · lb / (2.5614 · d.x)`:
//!    the handles' *x* extents are `la / 2.5614 ≈ 0.390·la` and `lb / 2.5614` — each
//!    side has its own length when the spacing is not uniform. (Blender's
//!    constant 2.5614; with *auto handle smoothing = Continuous Acceleration* it
//!    would instead force one third of the span and solve a global system, which
//!    is not the default and not implemented here.)
//! 6. Clamping, interior keys only: if the key is a local extremum of the channel
//!    (`y ≥` both neighbours or `y ≤` both, ties included) both handles are made
//!    flat (`handle.y = y`). Otherwise a handle whose *y* goes beyond its
//!    neighbouring key's *y* is clamped to that *y*, and the opposite handle is
//!    re-aligned to keep the two collinear (the left one wins if both were clamped).
//! 7. First and last keys get flat handles (ease in/out; constant extrapolation
//!    beyond them).
//!
//! # Evaluation
//!
//! Between keys `k` and `k+1` the curve is the cubic Bézier `(x_k, y_k)`,
//! right handle of `k`, left handle of `k+1`, `(x_{k+1}, y_{k+1})`, taken as the
//! value `y` as a function of frame `x`: handles whose *x* extents together
//! exceed the span are first scaled towards their keys (as Blender does; never
//! needed with the lengths above), so `x(t)` is monotone and `x(t) = frame` is
//! solved for `t` by bisection to full `f64` precision. At a key's frame the
//! key's value is returned exactly; outside the keys the curve is constant.
//!
//! On a [`Motion`] ([`bezier_motion`]) the channels are the root translation
//! x, y, z and the four components of every joint's local quaternion, the key
//! quaternions made sign-continuous along the keys first and every interpolated
//! quaternion normalised after. Known frames come back bit-for-bit.
//!
//! The code is written from the description above; it computes in `f64` where
//! Blender uses `f32`.

use glam::Quat;
use phasemp_motion::{rotation, Motion};

use super::{hold_known, known_frames, poses};
use crate::error::Result;
use crate::task::{Method, Observation, Prediction, TaskKind};

/// Blender's auto handle constant: an auto handle's *x* extent is the span to
/// the neighbouring key divided by this.
pub const BLENDER_AUTO_HANDLE_DIVISOR: f64 = 2.5614;

/// One key of a Bézier F-curve: the key `(x, y)` and its left and right handles,
/// each `[x, y]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BezierKey {
    pub x: f64,
    pub y: f64,
    pub left: [f64; 2],
    pub right: [f64; 2],
}

/// Blender's auto-clamped handles (see the module documentation) for keys at
/// frames `xs` (strictly increasing) with values `ys`.
///
/// # Panics
/// When `xs` and `ys` differ in length.
pub fn auto_clamped_handles(xs: &[f64], ys: &[f64]) -> Vec<BezierKey> {
    assert_eq!(
        xs.len(),
        ys.len(),
        "auto_clamped_handles: xs and ys differ in length"
    );
    let n = xs.len();
    if n == 1 {
        return vec![BezierKey {
            x: xs[0],
            y: ys[0],
            left: [xs[0] - 1.0, ys[0]],
            right: [xs[0] + 1.0, ys[0]],
        }];
    }
    (0..n)
        .map(|i| {
            let p2 = [xs[i], ys[i]];
            let prev = (i > 0).then(|| [xs[i - 1], ys[i - 1]]);
            let next = (i + 1 < n).then(|| [xs[i + 1], ys[i + 1]]);
            // 1. Mirror a missing neighbour.
            let p1 = prev.unwrap_or_else(|| {
                let p3 = next.expect("two keys or more");
                [2.0 * p2[0] - p3[0], 2.0 * p2[1] - p3[1]]
            });
            let p3 = next.unwrap_or([2.0 * p2[0] - p1[0], 2.0 * p2[1] - p1[1]]);
            // 2. Differences and their x lengths.
            let a = [p2[0] - p1[0], p2[1] - p1[1]];
            let b = [p3[0] - p2[0], p3[1] - p2[1]];
            let mut la = if a[0] == 0.0 { 1.0 } else { a[0] };
            let mut lb = if b[0] == 0.0 { 1.0 } else { b[0] };
            // 3. Direction: sum of the unit-time differences.
            let d = [b[0] / lb + a[0] / la, b[1] / lb + a[1] / la];
            let len = d[0] * BLENDER_AUTO_HANDLE_DIVISOR;
            // 4. Limit very unequal spans.
            la = la.min(5.0 * lb);
            lb = lb.min(5.0 * la);
            // 5. Handles.
            let (fa, fb) = if len != 0.0 {
                (la / len, lb / len)
            } else {
                (0.0, 0.0)
            };
            let mut left = [p2[0] - d[0] * fa, p2[1] - d[1] * fa];
            let mut right = [p2[0] + d[0] * fb, p2[1] + d[1] * fb];
            match (prev, next) {
                (Some(pp), Some(nn)) => {
                    // 6. Clamping of interior keys.
                    let dy1 = pp[1] - p2[1];
                    let dy2 = nn[1] - p2[1];
                    if (dy1 <= 0.0 && dy2 <= 0.0) || (dy1 >= 0.0 && dy2 >= 0.0) {
                        left[1] = p2[1];
                        right[1] = p2[1];
                    } else {
                        let rising = dy1 <= 0.0;
                        let left_clamped = if rising {
                            pp[1] > left[1]
                        } else {
                            pp[1] < left[1]
                        };
                        if left_clamped {
                            left[1] = pp[1];
                        }
                        let right_clamped = if rising {
                            nn[1] < right[1]
                        } else {
                            nn[1] > right[1]
                        };
                        if right_clamped {
                            right[1] = nn[1];
                        }
                        let h1x = left[0] - p2[0];
                        let h2x = p2[0] - right[0];
                        if left_clamped {
                            right[1] = p2[1] + (p2[1] - left[1]) / h1x * h2x;
                        } else if right_clamped {
                            left[1] = p2[1] + (p2[1] - right[1]) / h2x * h1x;
                        }
                    }
                }
                _ => {
                    // 7. End keys: flat (constant extrapolation).
                    left[1] = p2[1];
                    right[1] = p2[1];
                }
            }
            BezierKey {
                x: p2[0],
                y: p2[1],
                left,
                right,
            }
        })
        .collect()
}

fn cubic(p0: f64, p1: f64, p2: f64, p3: f64, t: f64) -> f64 {
    let s = 1.0 - t;
    s * s * s * p0 + 3.0 * s * s * t * p1 + 3.0 * s * t * t * p2 + t * t * t * p3
}

/// The curve's value at frame `x`: exact key values at the keys, constant
/// outside them, the Bézier segment (solved for `x`) in between.
///
/// # Panics
/// When `keys` is empty.
pub fn eval_bezier(keys: &[BezierKey], x: f64) -> f64 {
    let first = keys.first().expect("eval_bezier: no keys");
    let last = keys[keys.len() - 1];
    if x <= first.x {
        return first.y;
    }
    if x >= last.x {
        return last.y;
    }
    // The segment k, k+1 with keys[k].x <= x < keys[k+1].x.
    let k = keys.partition_point(|key| key.x <= x) - 1;
    let (a, b) = (keys[k], keys[k + 1]);
    if x == a.x {
        return a.y;
    }
    let mut h1 = a.right;
    let mut h2 = b.left;
    // Scale handles that overlap in x towards their keys (Blender's bezpart correction).
    let span = b.x - a.x;
    let l1 = (h1[0] - a.x).abs();
    let l2 = (b.x - h2[0]).abs();
    if l1 + l2 > span && l1 + l2 > 0.0 {
        let fac = span / (l1 + l2);
        h1 = [a.x + (h1[0] - a.x) * fac, a.y + (h1[1] - a.y) * fac];
        h2 = [b.x + (h2[0] - b.x) * fac, b.y + (h2[1] - b.y) * fac];
    }
    // x(t) is monotone on [0, 1]: bisection.
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if cubic(a.x, h1[0], h2[0], b.x, mid) < x {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    cubic(a.y, h1[1], h2[1], b.y, 0.5 * (lo + hi))
}

/// One channel: the auto-clamped Bézier through `(key_frames, key_values)`
/// evaluated at `frames`.
pub fn bezier_channel(key_frames: &[f64], key_values: &[f64], frames: &[f64]) -> Vec<f64> {
    let keys = auto_clamped_handles(key_frames, key_values);
    frames.iter().map(|&x| eval_bezier(&keys, x)).collect()
}

/// Bézier in-betweening of a motion through its known frames (see the module
/// documentation). Known frames come back bit-for-bit; unknown frames outside
/// the keys hold the nearest key; non-root translations are held from the key before.
///
/// `known`: `[frames]`. Fails when its length is wrong or no frame is known.
pub fn bezier_motion(m: &Motion, known: &[bool]) -> Result<Motion> {
    let keys = known_frames(m, known)?;
    let mut out = hold_known(m, &keys);
    if keys.len() < 2 {
        return Ok(out);
    }
    let n = m.joints();
    let xs: Vec<f64> = keys.iter().map(|&k| k as f64).collect();
    let (lo, hi) = (keys[0], keys[keys.len() - 1]);
    let todo: Vec<usize> = (lo..=hi).filter(|&f| !known[f]).collect();
    if todo.is_empty() {
        return Ok(out);
    }
    let at: Vec<f64> = todo.iter().map(|&f| f as f64).collect();

    for axis in 0..3 {
        let ys: Vec<f64> = keys
            .iter()
            .map(|&k| m.translation(k, 0)[axis] as f64)
            .collect();
        let v = bezier_channel(&xs, &ys, &at);
        for (&f, v) in todo.iter().zip(v) {
            out.translations[f * n][axis] = v as f32;
        }
    }

    for j in 0..n {
        let mut q: Vec<Quat> = keys.iter().map(|&k| m.rotation(k, j)).collect();
        rotation::make_continuous(&mut q, 1);
        let comps: Vec<Vec<f64>> = (0..4)
            .map(|c| {
                let ys: Vec<f64> = q.iter().map(|q| q.to_array()[c] as f64).collect();
                bezier_channel(&xs, &ys, &at)
            })
            .collect();
        for (i, &f) in todo.iter().enumerate() {
            let v = [comps[0][i], comps[1][i], comps[2][i], comps[3][i]];
            let norm = v.iter().map(|c| c * c).sum::<f64>().sqrt();
            if norm > 1e-12 && norm.is_finite() {
                out.rotations[f * n + j] = Quat::from_xyzw(
                    (v[0] / norm) as f32,
                    (v[1] / norm) as f32,
                    (v[2] / norm) as f32,
                    (v[3] / norm) as f32,
                );
            }
        }
    }
    Ok(out)
}

/// The `bezier` baseline (keys; also runs transition).
#[derive(Clone, Copy, Debug, Default)]
pub struct Bezier;

impl Method for Bezier {
    fn name(&self) -> &str {
        "bezier"
    }

    fn supports(&self, task: TaskKind) -> bool {
        matches!(task, TaskKind::Keys | TaskKind::Transition)
    }

    fn predict(&self, task: TaskKind, observation: &Observation) -> Result<Prediction> {
        let (motion, known) = poses(self, task, observation)?;
        Ok(Prediction::from_motion(bezier_motion(motion, known)?))
    }
}
