//! Reading motion input (BVH, or an ASF/AMC take) with the right length unit.

use std::path::Path;

use anyhow::{Context, Result};
use phasemp_motion::bvh::ReadOptions;
use phasemp_motion::formats;
use phasemp_motion::retarget::Preset;
use phasemp_motion::Motion;

/// A motion file read in metres.
pub struct Input {
    pub motion: Motion,
    /// The bone-map preset detected from its joint names.
    pub preset: Option<Preset>,
    /// Metres per length unit of the file.
    pub unit: f32,
}

/// Reads a BVH file or an AMC take (`.amc`, `.amc.gz`; on `skeleton`, an
/// `.asf`, else the one beside it). With `scale` given, file units × scale =
/// metres; without, the unit the file declares (an ASF's `:units`), else the
/// unit of the detected bone-map preset (CMU files are not in centimetres),
/// else centimetres.
pub fn read_motion(path: &Path, skeleton: Option<&Path>, scale: Option<f32>) -> Result<Input> {
    let raw = formats::read(path, skeleton, &ReadOptions { scale: 1.0 })
        .with_context(|| format!("reading {}", path.display()))?;
    let preset = Preset::detect(&raw.motion.skeleton);
    let unit = formats::unit_of(&raw, scale, preset);
    Ok(Input {
        motion: raw.motion.scaled(unit),
        preset,
        unit,
    })
}

/// [`read_motion`] with the skeleton found beside an AMC take.
pub fn read_bvh(path: &Path, scale: Option<f32>) -> Result<(Motion, Option<Preset>)> {
    let r = read_motion(path, None, scale)?;
    Ok((r.motion, r.preset))
}
