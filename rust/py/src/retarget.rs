//! Bone-map presets, the canonical skeleton and retargeting.
//!
//! A bone map is a `dict[str, str]` from a target joint (for the canonical
//! skeleton: a canonical joint name) to the source joint that drives it.

use std::collections::BTreeMap;
use std::sync::Arc;

use glam::Vec3;
use phasemp_motion::retarget::{self as core, canonical, BoneMap, Preset};
use phasemp_motion::{Joint, Skeleton};
use pyo3::prelude::*;

use crate::errors::{guard, input, run, Result};
use crate::motion::{PyMotion, PySkeleton};

/// A skeleton that only carries names (for preset detection).
fn names_skeleton(names: &[String]) -> Result<Skeleton> {
    if names.is_empty() {
        return Err(input("names: need at least one joint name"));
    }
    let joints = names
        .iter()
        .enumerate()
        .map(|(i, n)| Joint {
            name: n.clone(),
            parent: (i > 0).then_some(0),
            offset: Vec3::ZERO,
            channels: vec![],
            end_site: None,
        })
        .collect();
    Ok(Skeleton::new(joints)?)
}

fn parse_preset(name: &str) -> Result<Preset> {
    Ok(name.parse::<Preset>()?)
}

/// `target → source` dict into a [`BoneMap`] (pairs in the target's order when
/// a target skeleton is given, else sorted by target name).
pub(crate) fn to_bone_map(map: &BTreeMap<String, String>, target: Option<&Skeleton>) -> BoneMap {
    let mut pairs: Vec<(&String, &String)> = map.iter().collect();
    if let Some(t) = target {
        pairs.sort_by_key(|(tgt, _)| t.index_of(tgt).unwrap_or(usize::MAX));
    }
    BoneMap::new(pairs.into_iter().map(|(t, s)| (s.clone(), t.clone())))
}

fn from_bone_map(map: &BoneMap) -> BTreeMap<String, String> {
    map.pairs()
        .iter()
        .map(|(s, t)| (t.clone(), s.clone()))
        .collect()
}

/// Names of the bone-map presets: `bandai`, `mixamo`, `lafan1`, `cmu`, `rigify`, `smpl`.
#[pyfunction]
pub fn presets() -> Vec<&'static str> {
    Preset::ALL.iter().map(|p| p.name()).collect()
}

/// The preset that fits these joint names best, or `None`.
#[pyfunction]
pub fn detect_preset(names: Vec<String>) -> PyResult<Option<&'static str>> {
    guard(|| Ok(Preset::detect(&names_skeleton(&names)?).map(|p| p.name())))
}

/// How every preset fits these names: `(preset, fraction of its names found,
/// source names of required joints that are missing)`.
#[pyfunction]
pub fn preset_scores(names: Vec<String>) -> PyResult<Vec<(&'static str, f32, Vec<&'static str>)>> {
    guard(|| {
        Ok(Preset::scores(&names_skeleton(&names)?)
            .into_iter()
            .map(|s| (s.preset.name(), s.fraction(), s.missing_required.clone()))
            .collect())
    })
}

/// A preset's bone map `{canonical joint: source joint}`; with `names`, source
/// names are spelled as those joints spell them (namespace and case ignored).
#[pyfunction]
#[pyo3(signature = (preset, names = None))]
pub fn preset_bone_map(
    preset: &str,
    names: Option<Vec<String>>,
) -> PyResult<BTreeMap<String, String>> {
    guard(|| {
        let p = parse_preset(preset)?;
        let map = match names {
            Some(n) => p.bone_map_for(&names_skeleton(&n)?),
            None => p.bone_map(),
        };
        Ok(from_bone_map(&map))
    })
}

/// Metres per file unit of a preset's usual BVH files (the `scale` of `load_bvh`).
#[pyfunction]
pub fn preset_scale(preset: &str) -> PyResult<f32> {
    guard(|| Ok(parse_preset(preset)?.default_scale()))
}

/// The canonical skeleton: Bandai's 21 joints in a T-pose (Y up, facing +Z).
#[pyfunction]
pub fn canonical_skeleton() -> PySkeleton {
    PySkeleton {
        inner: canonical::skeleton(),
    }
}

/// Canonical joints that every bone map onto the canonical skeleton must map.
#[pyfunction]
pub fn canonical_required() -> Vec<&'static str> {
    canonical::REQUIRED.to_vec()
}

/// Checks `bone_map` (`{target joint: source joint}`) against both skeletons;
/// raises `BoneMapError` listing every problem at once.
#[pyfunction]
pub fn validate_bone_map(
    bone_map: BTreeMap<String, String>,
    source: &Bound<'_, PySkeleton>,
    target: &Bound<'_, PySkeleton>,
) -> PyResult<()> {
    guard(|| {
        let t = &target.get().inner;
        Ok(to_bone_map(&bone_map, Some(t)).validate(&source.get().inner, t)?)
    })
}

/// Retargets `motion` onto `target` by `bone_map` (`{target joint: source
/// joint}`): global rotation transfer with a constant correction per joint.
#[pyfunction]
pub fn retarget(
    py: Python<'_>,
    motion: &Bound<'_, PyMotion>,
    bone_map: BTreeMap<String, String>,
    target: &Bound<'_, PySkeleton>,
) -> PyResult<PyMotion> {
    let m = &motion.get().inner;
    let t: Arc<Skeleton> = target.get().inner.clone();
    run(py, move || {
        let map = to_bone_map(&bone_map, Some(&t));
        Ok(PyMotion::wrap(core::retarget(m, &map, t)?))
    })
}

/// Retargets `motion` onto the canonical skeleton with `preset`'s map
/// (detected from the joint names when `None`).
#[pyfunction]
#[pyo3(signature = (motion, preset = None))]
pub fn to_canonical(
    py: Python<'_>,
    motion: &Bound<'_, PyMotion>,
    preset: Option<&str>,
) -> PyResult<PyMotion> {
    let m = &motion.get().inner;
    let preset = preset.map(parse_preset).transpose().map_err(PyErr::from)?;
    run(py, move || {
        Ok(PyMotion::wrap(match preset {
            Some(p) => core::to_canonical_with(m, p)?,
            None => core::to_canonical(m)?,
        }))
    })
}
