//! LaFAN1's L2P and L2Q, and the position statistics L2P standardises with.

use glam::{DVec3, Quat, Vec3};
use serde::{Deserialize, Serialize};

use super::{check_mask, check_pair, counted, Mean};
use crate::error::{EvalError, Result};

/// Per joint and axis mean and (population) standard deviation of global
/// positions over the training windows (BENCHMARKS.md: 50 frames, step 20,
/// normalised), metres. `mean`, `std`: `[joints]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PositionStats {
    pub mean: Vec<Vec3>,
    pub std: Vec<Vec3>,
}

/// Smallest standard deviation used to standardise, metres (a channel that never
/// moves would otherwise divide by zero).
pub const MIN_STD: f32 = 1e-6;

impl PositionStats {
    /// Stats of a sequence of `[frames * joints]` position windows.
    pub fn from_windows<'a, I>(joints: usize, windows: I) -> Result<PositionStats>
    where
        I: IntoIterator<Item = &'a [Vec3]>,
    {
        let mut b = PositionStatsBuilder::new(joints);
        for w in windows {
            b.add(w)?;
        }
        b.finish()
    }

    pub fn joints(&self) -> usize {
        self.mean.len()
    }

    /// Standardised position `(p − mean) / std` of joint `j`.
    pub fn standardise(&self, j: usize, p: Vec3) -> DVec3 {
        (p.as_dvec3() - self.mean[j].as_dvec3()) / self.std[j].max(Vec3::splat(MIN_STD)).as_dvec3()
    }
}

/// Accumulates [`PositionStats`] window by window (sums in f64); [`merge`]
/// combines builders filled in parallel.
///
/// [`merge`]: PositionStatsBuilder::merge
#[derive(Clone, Debug)]
pub struct PositionStatsBuilder {
    joints: usize,
    count: u64,
    sum: Vec<DVec3>,
    sum_sq: Vec<DVec3>,
}

impl PositionStatsBuilder {
    pub fn new(joints: usize) -> PositionStatsBuilder {
        PositionStatsBuilder {
            joints,
            count: 0,
            sum: vec![DVec3::ZERO; joints],
            sum_sq: vec![DVec3::ZERO; joints],
        }
    }

    /// Adds every frame of one `[frames * joints]` window.
    pub fn add(&mut self, positions: &[Vec3]) -> Result<()> {
        if self.joints == 0 || positions.len() % self.joints != 0 {
            return Err(EvalError::Invalid(format!(
                "position stats: {} positions is not frames × {}",
                positions.len(),
                self.joints
            )));
        }
        for (i, p) in positions.iter().enumerate() {
            let p = p.as_dvec3();
            self.sum[i % self.joints] += p;
            self.sum_sq[i % self.joints] += p * p;
        }
        self.count += (positions.len() / self.joints) as u64;
        Ok(())
    }

    pub fn merge(&mut self, other: &PositionStatsBuilder) -> Result<()> {
        if other.joints != self.joints {
            return Err(EvalError::Invalid(
                "position stats: joint counts differ".into(),
            ));
        }
        self.count += other.count;
        for j in 0..self.joints {
            self.sum[j] += other.sum[j];
            self.sum_sq[j] += other.sum_sq[j];
        }
        Ok(())
    }

    /// Frames added so far.
    pub fn frames(&self) -> u64 {
        self.count
    }

    pub fn finish(&self) -> Result<PositionStats> {
        if self.count == 0 {
            return Err(EvalError::Invalid("position stats: no frames".into()));
        }
        let n = self.count as f64;
        let mean: Vec<DVec3> = self.sum.iter().map(|s| *s / n).collect();
        let std = self
            .sum_sq
            .iter()
            .zip(&mean)
            .map(|(sq, m)| (*sq / n - *m * *m).max(DVec3::ZERO))
            .map(|v| DVec3::new(v.x.sqrt(), v.y.sqrt(), v.z.sqrt()).as_vec3())
            .collect();
        Ok(PositionStats {
            mean: mean.iter().map(|m| m.as_vec3()).collect(),
            std,
        })
    }
}

/// L2P (LaFAN1): per frame the L2 norm over all joints and axes of the
/// difference of standardised global positions; mean over the counted frames.
///
/// `pred`, `gt`: `[frames * joints]` metres, with `joints = stats.joints()`;
/// `frames`: frame mask `[frames]` (`None`: all). Item: one frame. Unitless.
pub fn l2p(
    pred: &[Vec3],
    gt: &[Vec3],
    stats: &PositionStats,
    frames: Option<&[bool]>,
) -> Result<Mean> {
    let joints = stats.joints();
    let n = check_pair(pred, gt, joints, "l2p")?;
    check_mask(frames, n, "l2p")?;
    let mut m = Mean::EMPTY;
    for f in 0..n {
        if counted(frames, f) {
            let sq: f64 = (0..joints)
                .map(|j| {
                    let i = f * joints + j;
                    (stats.standardise(j, pred[i]) - stats.standardise(j, gt[i])).length_squared()
                })
                .sum();
            m.push(sq.sqrt());
        }
    }
    Ok(m)
}

/// `q` with its sign chosen to agree with `reference` (`dot ≥ 0`), both normalised.
pub(crate) fn aligned(q: Quat, reference: Quat) -> Quat {
    let q = q.normalize();
    if q.dot(reference.normalize()) < 0.0 {
        -q
    } else {
        q
    }
}

/// L2Q (LaFAN1): per frame the L2 norm over all joints (4 components each) of
/// `q_pred − q_gt` on global unit quaternions, each predicted quaternion's sign
/// chosen to agree with the ground truth's; mean over the counted frames.
///
/// `pred`, `gt`: `[frames * joints]` global rotations; `frames`: frame mask
/// `[frames]` (`None`: all). Item: one frame. Unitless.
pub fn l2q(pred: &[Quat], gt: &[Quat], joints: usize, frames: Option<&[bool]>) -> Result<Mean> {
    let n = check_pair(pred, gt, joints, "l2q")?;
    check_mask(frames, n, "l2q")?;
    let mut m = Mean::EMPTY;
    for f in 0..n {
        if counted(frames, f) {
            let sq: f64 = (f * joints..(f + 1) * joints)
                .map(|i| {
                    let g = gt[i].normalize();
                    let d = glam::Vec4::from(aligned(pred[i], g)) - glam::Vec4::from(g);
                    d.as_dvec4().length_squared()
                })
                .sum();
            m.push(sq.sqrt());
        }
    }
    Ok(m)
}
