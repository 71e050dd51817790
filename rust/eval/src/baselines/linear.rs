//! `linear`: fill missing 3D joint observations.
//!
//! 1. Every joint seen at least once: linear interpolation of its position over
//!    each missing span between two visible frames; before the first and after
//!    the last visible frame the nearest visible position is held. Visible
//!    positions come back unchanged.
//! 2. Joints never seen in the window (the legs in `occlusion/lowerbody`) are
//!    placed in a standing pose under what is seen. BENCHMARKS.md asks for "rest
//!    offsets under the observed Hips", but Bandai's rest pose is degenerate
//!    (every bone along ±X, the orientation lives in the rotations), so rest
//!    offsets cannot be used as they are, and without rotations they cannot be
//!    turned. Instead only bone *lengths* (`|offset|`) are used, with a body frame
//!    estimated from the seen joints at each frame:
//!    * *left*: the horizontal direction of `Σ (P_left − P_right)` over the seen
//!      left/right joint pairs closest to the root (Bandai: `Shoulder_L/R`);
//!      pairs are matched by name (`_L`/`_R`, `.L`/`.R`, `Left`/`Right`). When
//!      no pair is seen, or the pair is degenerate, the previous frame's
//!      direction, else `+X` (the window faces `+Z`). *Up* is `+Y`,
//!      *forward* = left × up.
//!    * a never-seen joint whose parent is seen (the hip joints, children of
//!      `Hips`) sits `|offset|` from the parent along ±left by its name's side
//!      (straight below when the name has no side);
//!    * a never-seen joint with children (knee, ankle) sits `|offset|` straight
//!      below its parent;
//!    * a never-seen leaf joint (toes) sits `|offset|` forward of its parent.
//!
//!    A root that is never seen is put at the mean of the seen joints (or the
//!    origin when nothing is seen).

use std::collections::HashMap;

use glam::Vec3;
use phasemp_motion::Skeleton;

use super::{horizontal, unsupported, wrong_observation};
use crate::error::{EvalError, Result};
use crate::task::{Method, Observation, Prediction, TaskKind};

/// Per joint linear interpolation over missing frames, holding the nearest
/// visible position at the ends. Joints never visible keep their input values.
///
/// `positions`, `visible`: `[frames * joints]`, frame-major.
///
/// # Panics
/// When the lengths differ or are not a multiple of `joints`.
pub fn linear_fill(positions: &[Vec3], visible: &[bool], joints: usize) -> Vec<Vec3> {
    assert_eq!(
        positions.len(),
        visible.len(),
        "linear_fill: positions and visible differ in length"
    );
    assert!(
        joints > 0 && positions.len() % joints == 0,
        "linear_fill: not frames × joints"
    );
    let frames = positions.len() / joints;
    let mut out = positions.to_vec();
    for j in 0..joints {
        let seen: Vec<usize> = (0..frames).filter(|&f| visible[f * joints + j]).collect();
        let (Some(&first), Some(&last)) = (seen.first(), seen.last()) else {
            continue;
        };
        for f in 0..first {
            out[f * joints + j] = positions[first * joints + j];
        }
        for f in last + 1..frames {
            out[f * joints + j] = positions[last * joints + j];
        }
        for w in seen.windows(2) {
            let (a, b) = (w[0], w[1]);
            let (pa, pb) = (positions[a * joints + j], positions[b * joints + j]);
            for f in a + 1..b {
                let t = (f - a) as f32 / (b - a) as f32;
                out[f * joints + j] = pa + (pb - pa) * t;
            }
        }
    }
    out
}

/// +1 for a left joint, −1 for a right one, 0 when the name says neither; and
/// the name without its side marker (to match pairs).
fn side_of(name: &str) -> (i32, String) {
    for (suffix, side) in [
        ("_L", 1),
        ("_R", -1),
        (".L", 1),
        (".R", -1),
        ("_l", 1),
        ("_r", -1),
    ] {
        if let Some(base) = name.strip_suffix(suffix) {
            return (side, base.to_string());
        }
    }
    for (word, side) in [("Left", 1), ("Right", -1), ("left", 1), ("right", -1)] {
        if name.contains(word) {
            return (side, name.replacen(word, "", 1));
        }
    }
    (0, name.to_string())
}

fn depth(skeleton: &Skeleton, mut j: usize) -> usize {
    let mut d = 0;
    while let Some(p) = skeleton.parent(j) {
        d += 1;
        j = p;
    }
    d
}

/// The `linear` baseline's full answer: [`linear_fill`], then never-seen joints
/// placed in a standing pose (see the module documentation).
///
/// `positions`, `visible`: `[frames * joints]` on `skeleton`. Returns
/// `[frames * joints]` global positions, metres.
pub fn linear_positions(
    skeleton: &Skeleton,
    positions: &[Vec3],
    visible: &[bool],
) -> Result<Vec<Vec3>> {
    let n = skeleton.len();
    if positions.is_empty() || positions.len() != visible.len() || positions.len() % n != 0 {
        return Err(EvalError::Invalid(format!(
            "expected frames × {n} positions and visibilities, got {} and {}",
            positions.len(),
            visible.len()
        )));
    }
    let frames = positions.len() / n;
    let mut out = linear_fill(positions, visible, n);
    let seen: Vec<bool> = (0..n)
        .map(|j| (0..frames).any(|f| visible[f * n + j]))
        .collect();
    if seen.iter().all(|&s| s) {
        return Ok(out);
    }

    // A root that is never seen: the mean of the seen joints.
    if !seen[0] {
        let seen_joints: Vec<usize> = (0..n).filter(|&j| seen[j]).collect();
        for f in 0..frames {
            out[f * n] = if seen_joints.is_empty() {
                Vec3::ZERO
            } else {
                seen_joints.iter().map(|&j| out[f * n + j]).sum::<Vec3>() / seen_joints.len() as f32
            };
        }
    }
    let placed = |j: usize| j == 0 || seen[j];

    // Left/right pairs of seen joints, the ones closest to the root.
    let sides: Vec<(i32, String)> = skeleton.names().map(side_of).collect();
    let mut by_base: HashMap<&str, [Option<usize>; 2]> = HashMap::new();
    for j in 0..n {
        if !seen[j] || sides[j].0 == 0 {
            continue;
        }
        let slot = by_base.entry(sides[j].1.as_str()).or_insert([None, None]);
        slot[if sides[j].0 > 0 { 0 } else { 1 }] = Some(j);
    }
    let mut pairs: Vec<(usize, usize)> = by_base
        .values()
        .filter_map(|p| Some((p[0]?, p[1]?)))
        .collect();
    if let Some(min_depth) = pairs
        .iter()
        .map(|&(l, r)| depth(skeleton, l).min(depth(skeleton, r)))
        .min()
    {
        pairs.retain(|&(l, r)| depth(skeleton, l).min(depth(skeleton, r)) == min_depth);
    }
    pairs.sort_unstable();

    let has_children: Vec<bool> = (0..n)
        .map(|j| skeleton.children(j).next().is_some())
        .collect();
    let mut left = Vec3::X;
    for f in 0..frames {
        let row = f * n;
        let diff: Vec3 = pairs
            .iter()
            .map(|&(l, r)| out[row + l] - out[row + r])
            .sum();
        if let Some(h) = horizontal(diff) {
            left = h;
        }
        let forward = left.cross(Vec3::Y);
        for j in 1..n {
            if placed(j) {
                continue;
            }
            let p = skeleton.parent(j).expect("only the root has no parent");
            let bone = skeleton.joints[j].offset.length();
            let dir = if placed(p) {
                if sides[j].0 != 0 {
                    left * sides[j].0 as f32
                } else {
                    -Vec3::Y
                }
            } else if !has_children[j] {
                forward
            } else {
                -Vec3::Y
            };
            out[row + j] = out[row + p] + dir * bone;
        }
    }
    Ok(out)
}

/// The `linear` baseline (occlusion).
#[derive(Clone, Copy, Debug, Default)]
pub struct Linear;

impl Method for Linear {
    fn name(&self) -> &str {
        "linear"
    }

    fn supports(&self, task: TaskKind) -> bool {
        task == TaskKind::Occlusion
    }

    fn predict(&self, task: TaskKind, observation: &Observation) -> Result<Prediction> {
        if !self.supports(task) {
            return Err(unsupported(self.name(), task));
        }
        match observation {
            Observation::Positions {
                skeleton,
                positions,
                visible,
                ..
            } => Ok(Prediction::from_positions(linear_positions(
                skeleton, positions, visible,
            )?)),
            _ => Err(wrong_observation(self.name(), "3D joint positions")),
        }
    }
}
