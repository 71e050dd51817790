//! Reading BVH input with the right length unit.

use std::path::Path;

use anyhow::{Context, Result};
use phasemp_motion::bvh::{self, ReadOptions};
use phasemp_motion::retarget::Preset;
use phasemp_motion::Motion;

/// Reads a BVH file. With `scale` given, file units × scale = metres; without,
/// the unit of the detected bone-map preset is used (CMU files are not in
/// centimetres), falling back to centimetres.
pub fn read_bvh(path: &Path, scale: Option<f32>) -> Result<(Motion, Option<Preset>)> {
    let raw = bvh::read_file(path, &ReadOptions { scale: 1.0 })
        .with_context(|| format!("reading {}", path.display()))?;
    let preset = Preset::detect(&raw.skeleton);
    let scale = scale.unwrap_or_else(|| preset.map_or(0.01, |p| p.default_scale()));
    Ok((raw.scaled(scale), preset))
}
