//! Retargeting by global rotation transfer with a constant correction per joint.
//!
//! For a target joint `j` driven by source joint `s(j)`:
//! `G_t[j] = G_s[s(j)] · C_j` and `L_t[j] = G_t[parent(j)]⁻¹ · G_t[j]`, where `G` are
//! global rotations and `C_j` is a constant fixed by the two rest poses (all local
//! rotations identity, so all global rotations identity): `C_j` turns the target's
//! rest bone vectors from `j` onto the source's, `C_j · v_t ≈ v_s`.
//!
//! * Bone vectors: for each nearest mapped descendant `c` of `j` (looking through
//!   unmapped target joints), `v_t = rest(c) − rest(j)` in the target and
//!   `v_s = rest(s(c)) − rest(s(j))` in the source. A pair where either vector is
//!   (near) zero — e.g. CMU's `LeftShoulder`, which sits on `Spine1` — is replaced
//!   by the pairs of `c`'s own mapped descendants.
//! * One vector: the shortest arc. Several (Hips: spine and both legs; Chest: neck
//!   and both shoulders): the rotation that best aligns the unit vectors in the
//!   least-squares sense (Wahba's problem, solved by SVD, forced proper). Vectors
//!   that are all parallel fall back to the shortest arc of the first.
//! * A joint with no mapped descendant takes the shortest arc between the two end
//!   sites when both skeletons have a non-zero one, and its nearest mapped
//!   ancestor's `C` otherwise (identity if there is none).
//! * Unmapped target joints keep an identity local rotation.
//!
//! Translations: every target joint keeps its rest offset (so bone lengths are
//! the target's), except the top-most mapped target joint (the motion root),
//! whose global position is the source joint's global position times
//! `target leg length / source leg length`. Leg length is thigh + shin
//! (`UpperLeg → LowerLeg → Foot`) plus the drop of the hip joint below Hips
//! along the rest's up direction (target: Hips → Chest; source: that direction
//! turned by the Hips correction, `C_Hips · up`), summed over the sides whose three
//! canonical joints the target has and the map drives; without any, the ratio is
//! one. The drop matters: CMU's hip joints sit 10 cm below its Hips, Bandai's 2 cm;
//! without it CMU 01_01's lowest ankle lands 8 cm above the source's.

use std::sync::Arc;

use glam::{DMat3, DQuat, DVec3, Quat, Vec3};
use rayon::prelude::*;

use crate::error::{MotionError, Result};
use crate::fk;
use crate::motion::Motion;
use crate::rotation::make_continuous;
use crate::skeleton::Skeleton;

use super::bone_map::BoneMap;

/// A prepared retargeting from one source skeleton onto one target skeleton;
/// apply it to any number of motions on that source skeleton.
#[derive(Clone, Debug)]
pub struct RetargetPlan {
    source: Arc<Skeleton>,
    target: Arc<Skeleton>,
    /// `[target joints]`: index of the driving source joint.
    source_of: Vec<Option<usize>>,
    /// `[target joints]`: the constant correction `C_j` (identity where unmapped).
    pub(crate) corrections: Vec<Quat>,
    /// Target index of the motion root.
    root: usize,
    /// Target rest global position of the motion root's parent (zero for the
    /// skeleton root), metres.
    root_parent_position: Vec3,
    /// Target leg length / source leg length.
    scale: f32,
}

impl RetargetPlan {
    /// Validates `map` ([`BoneMap::validate`]) and computes the corrections and
    /// the translation scale.
    pub fn new(
        source: Arc<Skeleton>,
        map: &BoneMap,
        target: Arc<Skeleton>,
    ) -> Result<RetargetPlan> {
        map.validate(&source, &target)?;
        let n = target.len();
        let mut source_of = vec![None; n];
        for (s, t) in map.pairs() {
            // validate() guarantees both names exist.
            let ti = target.index_of(t).expect("validated target name");
            source_of[ti] = Some(source.index_of(s).expect("validated source name"));
        }
        let rest_t = rest_positions_f64(&target);
        let rest_s = rest_positions_f64(&source);
        let size_t = extent(&rest_t);
        let size_s = extent(&rest_s);

        let mut corrections = vec![Quat::IDENTITY; n];
        for j in 0..n {
            let Some(sj) = source_of[j] else { continue };
            let mut pairs = Vec::new();
            collect_pairs(
                &target, &source_of, &rest_t, &rest_s, size_t, size_s, j, sj, j, &mut pairs,
            );
            corrections[j] = if let Some(c) = align(&pairs) {
                c
            } else if let Some(c) = end_site_arc(&target, &source, j, sj, size_t, size_s) {
                c
            } else {
                nearest_mapped_ancestor(&target, &source_of, j)
                    .map_or(Quat::IDENTITY, |a| corrections[a])
            };
        }

        let root = *map
            .top_targets(&target)
            .first()
            .expect("validated map has one top-most joint");
        let root_parent_position = match target.parent(root) {
            Some(p) => target.rest_positions()[p],
            None => Vec3::ZERO,
        };
        let scale = leg_ratio(&target, &source, &source_of, &corrections, &rest_t, &rest_s);
        Ok(RetargetPlan {
            source,
            target,
            source_of,
            corrections,
            root,
            root_parent_position,
            scale,
        })
    }

    /// The constant corrections `C_j`, `[target joints]` (identity where unmapped).
    pub fn corrections(&self) -> &[Quat] {
        &self.corrections
    }

    /// Target leg length / source leg length: the factor on the root translation.
    pub fn scale(&self) -> f32 {
        self.scale
    }

    /// Index (in the target) of the joint that carries the root translation.
    pub fn root(&self) -> usize {
        self.root
    }

    pub fn target(&self) -> &Arc<Skeleton> {
        &self.target
    }

    /// Retargets one motion, which must be on the plan's source skeleton (same
    /// joint names in the same order). The result has the target skeleton, the
    /// source frame rate and frame count, and sign-continuous rotations.
    pub fn apply(&self, motion: &Motion) -> Result<Motion> {
        let same = Arc::ptr_eq(&motion.skeleton, &self.source)
            || (motion.skeleton.len() == self.source.len()
                && motion.skeleton.names().eq(self.source.names()));
        if !same {
            return Err(MotionError::Invalid(format!(
                "the motion's skeleton ({} joints, root '{}') is not the one this retargeting was prepared for ({} joints, root '{}')",
                motion.skeleton.len(),
                motion.skeleton.joints[0].name,
                self.source.len(),
                self.source.joints[0].name
            )));
        }
        let n = self.target.len();
        let ns = self.source.len();
        let rest = self.target.rest_translations();
        let frames = motion.frames();

        let per_frame: Vec<(Vec<Vec3>, Vec<Quat>)> = (0..frames)
            .into_par_iter()
            .map_init(
                || {
                    (
                        vec![Vec3::ZERO; ns],
                        vec![Quat::IDENTITY; ns],
                        vec![Quat::IDENTITY; n],
                    )
                },
                |(ps, gs, gt), f| {
                    fk::forward_into(
                        &motion.skeleton,
                        motion.frame_translations(f),
                        motion.frame_rotations(f),
                        ps,
                        gs,
                    );
                    for j in 0..n {
                        let parent = self.target.parent(j);
                        gt[j] = match self.source_of[j] {
                            Some(s) => (gs[s] * self.corrections[j]).normalize(),
                            None => parent.map_or(Quat::IDENTITY, |p| gt[p]),
                        };
                    }
                    let rotations: Vec<Quat> = (0..n)
                        .map(|j| match self.target.parent(j) {
                            Some(p) => (gt[p].inverse() * gt[j]).normalize(),
                            None => gt[j],
                        })
                        .collect();
                    let mut translations = rest.clone();
                    let src_root = self.source_of[self.root].expect("the motion root is mapped");
                    // Ancestors of the motion root are unmapped: identity rotations,
                    // so its parent's frame is the world frame shifted to the rest position.
                    translations[self.root] = ps[src_root] * self.scale - self.root_parent_position;
                    (translations, rotations)
                },
            )
            .collect();

        let mut translations = Vec::with_capacity(frames * n);
        let mut rotations = Vec::with_capacity(frames * n);
        for (t, r) in per_frame {
            translations.extend(t);
            rotations.extend(r);
        }
        make_continuous(&mut rotations, n);
        Motion::new(self.target.clone(), motion.fps, translations, rotations)
    }
}

/// Retargets `source` onto `target` through `map` (see the module doc).
///
/// The result has `target`'s skeleton and bone lengths, the source's frame rate
/// and frame count; translations in metres. Errors: the map does not fit the two
/// skeletons ([`MotionError::BoneMap`], naming every offending joint).
pub fn retarget(source: &Motion, map: &BoneMap, target: Arc<Skeleton>) -> Result<Motion> {
    RetargetPlan::new(source.skeleton.clone(), map, target)?.apply(source)
}

/// Global rest positions in f64 (identity rotations), `[joints]`, metres.
fn rest_positions_f64(s: &Skeleton) -> Vec<DVec3> {
    let mut out: Vec<DVec3> = Vec::with_capacity(s.len());
    for j in &s.joints {
        let o = j.offset.as_dvec3();
        out.push(match j.parent {
            Some(p) => out[p] + o,
            None => o,
        });
    }
    out
}

/// Largest distance of a rest joint from the root: the skeleton's size.
fn extent(rest: &[DVec3]) -> f64 {
    rest.iter()
        .map(|p| (*p - rest[0]).length())
        .fold(0.0, f64::max)
}

/// Relative length below which a bone vector counts as zero.
const DEGENERATE: f64 = 1e-5;

/// Bone-vector pairs `(v_t, v_s)` from target joint `j` (source `sj`) to the
/// nearest mapped descendants of `below` with non-degenerate vectors.
#[allow(clippy::too_many_arguments)]
fn collect_pairs(
    target: &Skeleton,
    source_of: &[Option<usize>],
    rest_t: &[DVec3],
    rest_s: &[DVec3],
    size_t: f64,
    size_s: f64,
    j: usize,
    sj: usize,
    below: usize,
    out: &mut Vec<(DVec3, DVec3)>,
) {
    for c in target.children(below) {
        if let Some(sc) = source_of[c] {
            let vt = rest_t[c] - rest_t[j];
            let vs = rest_s[sc] - rest_s[sj];
            if vt.length() > DEGENERATE * size_t && vs.length() > DEGENERATE * size_s {
                out.push((vt, vs));
                continue;
            }
        }
        collect_pairs(
            target, source_of, rest_t, rest_s, size_t, size_s, j, sj, c, out,
        );
    }
}

/// The rotation `C` with `C · v_t ≈ v_s` for every pair (unit vectors, equal
/// weights); `None` for no pairs.
fn align(pairs: &[(DVec3, DVec3)]) -> Option<Quat> {
    let (vt0, vs0) = *pairs.first()?;
    let arc = || DQuat::from_rotation_arc(vt0.normalize(), vs0.normalize()).as_quat();
    if pairs.len() == 1 {
        return Some(arc());
    }
    // Kabsch: H = Σ v_t v_sᵀ = U S Vᵀ, C = V diag(1, 1, d) Uᵀ with d = sign det(V Uᵀ).
    let mut h = nalgebra::Matrix3::<f64>::zeros();
    for (vt, vs) in pairs {
        let a = vt.normalize();
        let b = vs.normalize();
        h += nalgebra::Vector3::new(a.x, a.y, a.z) * nalgebra::RowVector3::new(b.x, b.y, b.z);
    }
    let svd = h.svd(true, true);
    let (u, v_t) = (svd.u?, svd.v_t?);
    let sv = svd.singular_values;
    let (s_max, s_mid) = {
        let mut s = [sv[0], sv[1], sv[2]];
        s.sort_by(|a, b| b.partial_cmp(a).unwrap_or(std::cmp::Ordering::Equal));
        (s[0], s[1])
    };
    if s_mid.is_nan() || s_mid <= 1e-6 * s_max {
        // All vectors parallel: the rotation about them is free.
        return Some(arc());
    }
    let v = v_t.transpose();
    let d = (v * u.transpose()).determinant().signum();
    let c =
        v * nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 1.0, d)) * u.transpose();
    let m = DMat3::from_cols(
        DVec3::new(c[(0, 0)], c[(1, 0)], c[(2, 0)]),
        DVec3::new(c[(0, 1)], c[(1, 1)], c[(2, 1)]),
        DVec3::new(c[(0, 2)], c[(1, 2)], c[(2, 2)]),
    );
    Some(DQuat::from_mat3(&m).normalize().as_quat())
}

/// Shortest arc between the end sites of target joint `j` and source joint `sj`
/// when both are non-degenerate.
fn end_site_arc(
    target: &Skeleton,
    source: &Skeleton,
    j: usize,
    sj: usize,
    size_t: f64,
    size_s: f64,
) -> Option<Quat> {
    let et = target.joints[j].end_site?.as_dvec3();
    let es = source.joints[sj].end_site?.as_dvec3();
    if et.length() > DEGENERATE * size_t && es.length() > DEGENERATE * size_s {
        align(&[(et, es)])
    } else {
        None
    }
}

fn nearest_mapped_ancestor(
    target: &Skeleton,
    source_of: &[Option<usize>],
    j: usize,
) -> Option<usize> {
    let mut p = target.parent(j);
    while let Some(a) = p {
        if source_of[a].is_some() {
            return Some(a);
        }
        p = target.parent(a);
    }
    None
}

/// Target leg length / source leg length (see the module doc).
fn leg_ratio(
    target: &Skeleton,
    source: &Skeleton,
    source_of: &[Option<usize>],
    corrections: &[Quat],
    rest_t: &[DVec3],
    rest_s: &[DVec3],
) -> f32 {
    // Onto a skeleton with canonical names: its legs against the source's.
    let forward = |name: &str| -> Option<(usize, usize)> {
        let t = target.index_of(name)?;
        Some((t, source_of[t]?))
    };
    let up = |h: usize| corrections[h].as_dquat();
    if let Some(r) = legs_ratio(&forward, rest_t, rest_s, &up) {
        return r as f32;
    }
    // Back from one (the source has the canonical names, the target a rig's
    // own): the inverse of the forward ratio, measured the same way, so that a
    // round trip puts the root back where it was.
    let back = |name: &str| -> Option<(usize, usize)> {
        let s = source.index_of(name)?;
        let t = source_of.iter().position(|&x| x == Some(s))?;
        Some((s, t))
    };
    let up = |h_source: usize| {
        let t = source_of
            .iter()
            .position(|&x| x == Some(h_source))
            .expect("the pair exists");
        corrections[t].as_dquat().inverse()
    };
    legs_ratio(&back, rest_s, rest_t, &up).map_or(1.0, |r| (1.0 / r) as f32)
}

/// Leg length of skeleton A over that of skeleton B (hip joint → knee → ankle,
/// plus how far the hip joint sits below Hips along up), averaged over the
/// sides both have. `pair(name)` gives a canonical joint's index in A and in B;
/// `to_b(hips_a)` carries a vector in A's Hips frame into B's (the correction).
fn legs_ratio(
    pair: &dyn Fn(&str) -> Option<(usize, usize)>,
    rest_a: &[DVec3],
    rest_b: &[DVec3],
    to_b: &dyn Fn(usize) -> DQuat,
) -> Option<f64> {
    // Up in A's rest: Hips → Chest; in B's rest, the same direction carried
    // over by the Hips correction.
    let up = pair("Hips").and_then(|(h, hb)| {
        let (chest, _) = pair("Chest")?;
        let ua = (rest_a[chest] - rest_a[h]).try_normalize()?;
        let ub = to_b(h) * ua;
        Some(((h, hb), ua, ub))
    });
    let (mut la, mut lb, mut sides) = (0.0, 0.0, 0);
    for side in ["L", "R"] {
        let idx: Option<Vec<(usize, usize)>> = ["UpperLeg", "LowerLeg", "Foot"]
            .iter()
            .map(|b| pair(&format!("{b}_{side}")))
            .collect();
        let Some(idx) = idx else { continue };
        let bones = |rest: &[DVec3], a: usize, b: usize, c: usize| {
            (rest[b] - rest[a]).length() + (rest[c] - rest[b]).length()
        };
        la += bones(rest_a, idx[0].0, idx[1].0, idx[2].0);
        lb += bones(rest_b, idx[0].1, idx[1].1, idx[2].1);
        if let Some((hips, ua, ub)) = up {
            // How far the hip joint sits below the Hips joint, along up.
            la += ((rest_a[hips.0] - rest_a[idx[0].0]).dot(ua)).max(0.0);
            lb += ((rest_b[hips.1] - rest_b[idx[0].1]).dot(ub)).max(0.0);
        }
        sides += 1;
    }
    (sides > 0 && la > 0.0 && lb > 0.0 && la.is_finite() && lb.is_finite()).then(|| la / lb)
}
