//! The metrics of BENCHMARKS.md.
//!
//! Every function is pure: it reads ground-truth (`gt`) and predicted (`pred`)
//! arrays of one window and returns a number; nothing is cached or global.
//!
//! # Shapes and units
//! * Positions: `&[Vec3]`, `[frames * joints]` frame-major, metres (global, as FK
//!   gives them). Position metrics report millimetres (`mm`, `mm/frame`, …).
//! * Rotations: `&[Quat]`, `[frames * joints]` global rotations (unit or not: they
//!   are normalised here).
//! * Masks: a *joint mask* `[frames * joints]` (`true` = counted), or a *frame
//!   mask* `[frames]` (`true` = counted). `None` counts everything.
//! * Joints are found by name ([`joint_index`]); no index is hard-coded.
//!
//! # Aggregation design
//! Every per-window metric returns a [`Mean`]: the *sum* of the per-item values
//! and the *count* of items in that window. The item is what the metric averages:
//!
//! | metric | item | unit |
//! |---|---|---|
//! | [`mpjpe`], [`mpjpe_root_relative`], [`pa_mpjpe`] | (frame, joint) pair | mm |
//! | [`root_error`] | frame | mm |
//! | [`l2p`], [`l2q`] | frame | — |
//! | [`accel_error`] | (frame, joint) pair, interior frames | mm/frame² |
//! | [`jitter`] | (frame, joint) pair, frames `0..frames-3` | mm/frame³ |
//! | [`foot_skating`] | (frame, toe) pair in ground-truth contact | mm/frame |
//!
//! The harness adds the windows' `Mean`s (`total += m`) and reports
//! [`Mean::value`] of the total: the mean over all items of the split, i.e. every
//! window weighted by its item count. With the fixed window lengths and masks of
//! BENCHMARKS.md this equals the mean of per-window means for every metric but
//! foot skating, whose count (contact frames) varies; pooling there is what "mean
//! over frames where the ground truth says it is in contact" means, and a window
//! without any contact adds nothing instead of a NaN.
//!
//! NPSS is the exception: it is a power-weighted average over *features* of all
//! windows (LaFAN1 computes it on the whole batch at once). Use the [`Npss`]
//! accumulator over the split; [`npss`] gives one window's value.
//!
//! # Errors
//! Mismatched array lengths, masks of the wrong length and missing joint names are
//! [`EvalError::Invalid`].

mod dynamics;
mod l2;
mod npss;
mod position;
mod procrustes;
mod skating;

pub use dynamics::{accel_error, jitter};
pub use l2::{l2p, l2q, PositionStats, PositionStatsBuilder};
pub use npss::{npss, Npss};
pub use position::{mpjpe, mpjpe_root_relative, root_error};
pub use procrustes::{pa_mpjpe, similarity_procrustes, Similarity};
pub use skating::{
    foot_skating, foot_skating_above, lowest_toe_heights, CONTACT_ABOVE_LOWEST, CONTACT_SPEED,
    FOOT_SKATING_JOINTS,
};

use std::iter::Sum;
use std::ops::{Add, AddAssign};

use glam::Vec3;
use phasemp_motion::Skeleton;
use serde::{Deserialize, Serialize};

use crate::error::{EvalError, Result};

/// Millimetres per metre.
pub const MM: f64 = 1000.0;

/// A sum of per-item values and the item count (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Mean {
    pub sum: f64,
    pub count: u64,
}

impl Mean {
    /// Nothing counted yet.
    pub const EMPTY: Mean = Mean { sum: 0.0, count: 0 };

    pub fn new(sum: f64, count: u64) -> Mean {
        Mean { sum, count }
    }

    /// Adds one item.
    pub fn push(&mut self, value: f64) {
        self.sum += value;
        self.count += 1;
    }

    /// The mean, or `None` when nothing was counted.
    pub fn value(&self) -> Option<f64> {
        (self.count > 0).then(|| self.sum / self.count as f64)
    }

    /// The mean, or NaN when nothing was counted (for tables).
    pub fn value_or_nan(&self) -> f64 {
        self.value().unwrap_or(f64::NAN)
    }

    pub fn is_empty(&self) -> bool {
        self.count == 0
    }
}

impl Add for Mean {
    type Output = Mean;
    fn add(self, o: Mean) -> Mean {
        Mean {
            sum: self.sum + o.sum,
            count: self.count + o.count,
        }
    }
}

impl AddAssign for Mean {
    fn add_assign(&mut self, o: Mean) {
        self.sum += o.sum;
        self.count += o.count;
    }
}

impl Sum for Mean {
    fn sum<I: Iterator<Item = Mean>>(iter: I) -> Mean {
        iter.fold(Mean::EMPTY, |a, b| a + b)
    }
}

impl<'a> Sum<&'a Mean> for Mean {
    fn sum<I: Iterator<Item = &'a Mean>>(iter: I) -> Mean {
        iter.fold(Mean::EMPTY, |a, b| a + *b)
    }
}

/// Index of the joint called `name`, or [`EvalError::Invalid`].
pub fn joint_index(skeleton: &Skeleton, name: &str) -> Result<usize> {
    skeleton
        .index_of(name)
        .ok_or_else(|| EvalError::Invalid(format!("the skeleton has no joint named '{name}'")))
}

/// `[joints]` mask, true for the named joints. Errors on a missing name.
pub fn joint_set(skeleton: &Skeleton, names: &[&str]) -> Result<Vec<bool>> {
    let mut m = vec![false; skeleton.len()];
    for n in names {
        m[joint_index(skeleton, n)?] = true;
    }
    Ok(m)
}

/// Joint mask `[frames * joints]`: `frame_mask[f] && joint_set[j]`.
pub fn frame_joint_mask(frame_mask: &[bool], joint_set: &[bool]) -> Vec<bool> {
    frame_mask
        .iter()
        .flat_map(|&f| joint_set.iter().map(move |&j| f && j))
        .collect()
}

/// Frame mask `[frames]`, true on `range`.
pub fn frame_range_mask(frames: usize, range: std::ops::Range<usize>) -> Vec<bool> {
    (0..frames).map(|f| range.contains(&f)).collect()
}

/// Checks that `pred` and `gt` have the same `[frames * joints]` shape; returns `frames`.
pub(crate) fn check_pair<T>(pred: &[T], gt: &[T], joints: usize, what: &str) -> Result<usize> {
    if joints == 0 {
        return Err(EvalError::Invalid(format!("{what}: zero joints")));
    }
    if pred.len() != gt.len() || gt.len() % joints != 0 {
        return Err(EvalError::Invalid(format!(
            "{what}: expected two [frames × {joints}] arrays, got {} and {} entries",
            pred.len(),
            gt.len()
        )));
    }
    Ok(gt.len() / joints)
}

/// Checks an optional mask's length.
pub(crate) fn check_mask(mask: Option<&[bool]>, len: usize, what: &str) -> Result<()> {
    match mask {
        Some(m) if m.len() != len => Err(EvalError::Invalid(format!(
            "{what}: mask has {} entries, expected {len}",
            m.len()
        ))),
        _ => Ok(()),
    }
}

pub(crate) fn counted(mask: Option<&[bool]>, i: usize) -> bool {
    mask.is_none_or(|m| m[i])
}

pub(crate) fn dist_mm(a: Vec3, b: Vec3) -> f64 {
    (a.as_dvec3() - b.as_dvec3()).length() * MM
}
