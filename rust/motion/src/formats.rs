//! Which files hold motion, and reading any of them: BVH (`.bvh`,
//! `.bvh.gz`) and ASF/AMC takes (`.amc`, `.amc.gz`, on their `.asf`).
//!
//! Every reader of motion files (the data set loader, `phasemp data`, the
//! command line, Python's `load_bvh`) goes through [`read`] or
//! [`crate::bvh::read_file`], which calls it for AMC takes. [`not_read`] names
//! the motion formats that are not read, with what to do instead.

use std::path::{Path, PathBuf};

use crate::asf;
use crate::bvh::{self, ReadOptions};
use crate::error::{MotionError, Result};
use crate::motion::Motion;
use crate::retarget::Preset;

/// A motion file format that is read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// `.bvh`, `.bvh.gz`.
    Bvh,
    /// `.amc`, `.amc.gz`: an ASF/AMC take (its skeleton is a separate `.asf`).
    Amc,
}

/// The format of a file by its name, or `None` for a name no reader takes.
pub fn format_of(path: &Path) -> Option<Format> {
    if asf::is_amc_name(path) {
        Some(Format::Amc)
    } else if crate::dataset::is_bvh_name(path) {
        Some(Format::Bvh)
    } else {
        None
    }
}

/// True for the names of motion files that are read (`.bvh`, `.bvh.gz`,
/// `.amc`, `.amc.gz`; any case).
pub fn is_motion_name(path: &Path) -> bool {
    format_of(path).is_some()
}

/// Why a file in a motion folder is not read, with what to do, for motion
/// and scene formats that are known but not read (`.fbx`, `.c3d`, …); `None`
/// for motion files that are read and for other files.
pub fn not_read(path: &Path) -> Option<&'static str> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let name = name.strip_suffix(".gz").unwrap_or(&name);
    let ext = name.rsplit_once('.').map(|(_, e)| e)?;
    Some(match ext {
        "fbx" | "dae" | "glb" | "gltf" | "blend" | "ma" | "mb" | "usd" | "usda" | "usdc" | "usdz" => {
            "a scene format (FBX, glTF, Collada, Blender, Maya, USD), not read: import it in Blender and export BVH (File > Export > Motion Capture (.bvh)), or use the PhaseMP add-on on the armature"
        }
        "c3d" | "trc" => {
            "marker positions (C3D/TRC), not a skeleton's motion: solve them onto a skeleton in the capture software (Vicon, Motive, …) and export BVH"
        }
        "htr" | "trc3" | "v" | "vsk" | "bip" | "mot" | "anim" => {
            "a motion format that is not read: export BVH from the program that wrote it (Blender imports many formats and exports BVH)"
        }
        "npz" | "pkl" => {
            "SMPL/AMASS parameters, not read: convert them to BVH (SMPL joint names map through the smpl preset)"
        }
        _ => return None,
    })
}

/// A motion file as read.
#[derive(Clone, Debug)]
pub struct Read {
    /// Lengths × the scale it was read with.
    pub motion: Motion,
    /// Metres per length unit that the file itself declares (an ASF's
    /// `:units`); `None` for BVH, whose unit is a guess.
    pub unit: Option<f32>,
    /// The skeleton file an AMC take was read on.
    pub skeleton: Option<PathBuf>,
}

/// Reads a BVH file or an AMC take; an AMC take uses `skeleton` (an `.asf`)
/// when given, else the one beside it ([`asf::skeleton_beside`]). Lengths ×
/// `opts.scale`. A name [`not_read`] knows is refused with its advice; any
/// other name is read as BVH.
pub fn read(path: &Path, skeleton: Option<&Path>, opts: &ReadOptions) -> Result<Read> {
    match format_of(path) {
        Some(Format::Amc) => {
            let asf_path = match skeleton {
                Some(p) => p.to_path_buf(),
                None => asf::skeleton_beside(path)?,
            };
            let (motion, asf) = asf::read_take(path, &asf_path, opts)?;
            Ok(Read {
                motion,
                unit: Some(asf.metres_per_unit()),
                skeleton: Some(asf_path),
            })
        }
        other => {
            if other.is_none() {
                if let Some(why) = not_read(path) {
                    return Err(MotionError::Invalid(format!("{}: {why}", path.display())));
                }
            }
            let bytes = bvh::read_bytes(path)?;
            let motion = bvh::parse_bytes(&bytes, opts).map_err(|e| match e {
                MotionError::Bvh { line, message, .. } => MotionError::Bvh {
                    path: Some(path.to_path_buf()),
                    line,
                    message,
                },
                other => other,
            })?;
            Ok(Read {
                motion,
                unit: None,
                skeleton: None,
            })
        }
    }
}

/// Metres per length unit of a file read as `read` (at scale 1): `scale` when
/// given, else the unit the file declares, else the detected preset's, else
/// centimetres.
pub fn unit_of(read: &Read, scale: Option<f32>, preset: Option<Preset>) -> f32 {
    scale
        .or(read.unit)
        .or(preset.map(|p| p.default_scale()))
        .unwrap_or(0.01)
}

/// Reads a motion file in metres, with its detected preset: lengths as
/// [`unit_of`] says.
pub fn read_in_metres(
    path: &Path,
    skeleton: Option<&Path>,
    scale: Option<f32>,
) -> Result<(Motion, Option<Preset>)> {
    let raw = read(path, skeleton, &ReadOptions { scale: 1.0 })?;
    let preset = Preset::detect(&raw.motion.skeleton);
    let unit = unit_of(&raw, scale, preset);
    Ok((raw.motion.scaled(unit), preset))
}
