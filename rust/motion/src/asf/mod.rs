//! ASF/AMC (Acclaim skeleton and motion), the CMU database's own format.
//!
//! * [`parse_asf`], [`read_asf`] read a skeleton file (`.asf`) into an [`Asf`].
//! * [`parse_amc`] reads a motion file's frames for a skeleton.
//! * [`skeleton`] and [`motion`] build a [`Skeleton`](crate::Skeleton) and a
//!   [`Motion`] in the crate's BVH convention (see `build.rs`'s doc: a bone's
//!   local rotation is `C · M · C⁻¹`).
//! * [`read_take`] reads an `.amc` or `.amc.gz` file with its skeleton;
//!   [`skeleton_beside`] finds that skeleton as CMU lays them out (`01/01.asf`
//!   beside `01/01_01.amc`).
//!
//! # What the reader accepts
//! LF or CRLF line ends, `#` comments, a UTF-8 byte-order mark, keywords in any
//! case; gzip-compressed files (recognised by their magic bytes). `:units`
//! gives `length` (the file's lengths are inches × `length`: CMU's 0.45 makes
//! a unit 1/0.45 inch), `angle` (`deg` or `rad`; an AMC's `:DEGREES` or
//! `:RADIANS` decides for its values) and `mass` (checked, unused). Bone `dof`
//! may be any of `rx ry rz tx ty tz l`; the root's `order` any of `TX TY TZ RX
//! RY RZ`. AMC files state no frame rate: 120 fps ([`AMC_FPS`], CMU's).
//!
//! # Units
//! As the BVH reader: lengths in the file × [`ReadOptions::scale`]
//! (`bvh::ReadOptions`); [`Asf::metres_per_unit`] is what the file's `:units`
//! say a unit is, which [`crate::formats::read`] reports so that callers can
//! prefer it to a guess. CMU's unit equals the unit of its BVH conversion
//! ([`crate::retarget::Preset::Cmu`]'s `default_scale`).
//!
//! # Errors
//! Every problem in the text is a [`MotionError::Asf`] naming the file (the
//! `.asf` or the `.amc`) and the 1-based line; the reader never panics.

mod build;
mod lines;
mod motion_file;
mod skeleton_file;

use std::path::{Path, PathBuf};

pub use build::{motion, skeleton, AMC_FPS};
pub use motion_file::{parse_amc, AmcFrames, Layout};
pub use skeleton_file::{parse_asf, AngleUnit, Asf, AxisOrder, Bone, Dof, Root, Units};

use crate::bvh::{self, ReadOptions};
use crate::error::{MotionError, Result};
use crate::motion::Motion;

impl Asf {
    /// Metres per length unit of the file, as its `:units` say.
    pub fn metres_per_unit(&self) -> f32 {
        self.units.metres_per_unit() as f32
    }
}

/// True for `*.amc` and `*.amc.gz` (any case).
pub fn is_amc_name(path: &Path) -> bool {
    let name = lower_name(path);
    name.ends_with(".amc") || name.ends_with(".amc.gz")
}

/// True for `*.asf` and `*.asf.gz` (any case).
pub fn is_asf_name(path: &Path) -> bool {
    let name = lower_name(path);
    name.ends_with(".asf") || name.ends_with(".asf.gz")
}

fn lower_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default()
}

fn with_path(e: MotionError, p: &Path) -> MotionError {
    match e {
        MotionError::Asf { line, message, .. } => MotionError::Asf {
            path: Some(p.to_path_buf()),
            line,
            message,
        },
        other => other,
    }
}

/// Parses ASF bytes (UTF-8 text).
pub fn parse_asf_bytes(bytes: &[u8]) -> Result<Asf> {
    parse_asf(lines::utf8(bytes)?)
}

/// Parses AMC bytes (UTF-8 text) for `asf` into a motion, lengths ×
/// `opts.scale`.
pub fn parse_amc_bytes(bytes: &[u8], asf: &Asf, opts: &ReadOptions) -> Result<Motion> {
    check_scale(opts)?;
    let frames = parse_amc(lines::utf8(bytes)?, asf)?;
    motion(asf, &frames, opts.scale)
}

fn check_scale(opts: &ReadOptions) -> Result<()> {
    if opts.scale.is_finite() && opts.scale != 0.0 {
        Ok(())
    } else {
        Err(MotionError::Invalid(format!(
            "scale must be finite and non-zero, got {}",
            opts.scale
        )))
    }
}

/// Reads an `.asf` file (or a gzip-compressed one).
pub fn read_asf(path: &Path) -> Result<Asf> {
    let bytes = bvh::read_bytes(path)?;
    parse_asf_bytes(&bytes).map_err(|e| with_path(e, path))
}

/// Reads the take `amc` (`.amc` or `.amc.gz`) on the skeleton `asf`; lengths ×
/// `opts.scale`. Returns the motion and the skeleton file as read.
pub fn read_take(amc: &Path, asf: &Path, opts: &ReadOptions) -> Result<(Motion, Asf)> {
    check_scale(opts)?;
    let skeleton = read_asf(asf)?;
    let bytes = bvh::read_bytes(amc)?;
    let frames = lines::utf8(&bytes)
        .and_then(|text| parse_amc(text, &skeleton))
        .map_err(|e| with_path(e, amc))?;
    let m = motion(&skeleton, &frames, opts.scale).map_err(|e| match e {
        MotionError::Invalid(msg) => MotionError::Invalid(format!("{}: {msg}", amc.display())),
        other => other,
    })?;
    Ok((m, skeleton))
}

/// The skeleton of the take `amc` as CMU lays them out: in the take's folder,
/// `SUBJECT.asf` for `SUBJECT_TRIAL.amc` (`01.asf` for `01_01.amc`,
/// `cmu_01.asf` for `cmu_01_01.amc.gz`), else the folder's only `.asf`.
/// The error says what was looked for and how to name one (`--skeleton`).
pub fn skeleton_beside(amc: &Path) -> Result<PathBuf> {
    let dir = match amc.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = lower_name(amc);
    let stem = name
        .strip_suffix(".gz")
        .unwrap_or(&name)
        .strip_suffix(".amc")
        .unwrap_or(&name)
        .to_string();
    let subject = stem.rsplit_once('_').map(|(s, _)| s.to_string());
    let entries = std::fs::read_dir(&dir).map_err(|e| MotionError::io(&dir, e))?;
    let mut skeletons: Vec<PathBuf> = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| MotionError::io(&dir, e))?;
        let path = entry.path();
        if is_asf_name(&path) && path.is_file() {
            skeletons.push(path);
        }
    }
    skeletons.sort();
    let asf_stem = |p: &Path| {
        let n = lower_name(p);
        let n = n.strip_suffix(".gz").unwrap_or(&n);
        n.strip_suffix(".asf").unwrap_or(n).to_string()
    };
    for want in subject.iter().chain(std::iter::once(&stem)) {
        if let Some(p) = skeletons.iter().find(|p| asf_stem(p) == *want) {
            return Ok(p.clone());
        }
    }
    let wanted = subject.as_deref().unwrap_or(&stem);
    match skeletons.as_slice() {
        [only] => Ok(only.clone()),
        [] => Err(MotionError::io(
            amc,
            std::io::Error::new(
                std::io::ErrorKind::NotFound,
                format!(
                    "no skeleton: an .amc take needs its .asf, and {} holds none (CMU keeps {wanted}.asf beside {wanted}_NN.amc); pass --skeleton FILE.asf",
                    dir.display()
                ),
            ),
        )),
        many => Err(MotionError::io(
            amc,
            std::io::Error::new(
                std::io::ErrorKind::NotFound,
                format!(
                    "which skeleton? {} holds {} .asf files and none is {wanted}.asf; pass --skeleton FILE.asf",
                    dir.display(),
                    many.len()
                ),
            ),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ASF: &str = "# test\r\n:version 1.10\r\n:units\r\n  mass 1.0\r\n  length 0.45\r\n  angle deg\r\n:documentation\r\n  anything : here\r\n:root\r\n   order TX TY TZ RX RY RZ\r\n   axis XYZ\r\n   position 0 0 0\r\n   orientation 0 0 0\r\n:bonedata\r\n  begin\r\n     id 1\r\n     name thigh\r\n     direction 0 -1 0\r\n     length 10\r\n     axis 0 0 90 XYZ\r\n    dof rx ry rz\r\n    limits (-160.0 20.0)\r\n           (-70.0 70.0)\r\n           (-60.0 70.0)\r\n  end\r\n  begin\r\n     name shin\r\n     direction 0 -1 0\r\n     length 5\r\n     axis 0 0 0 XYZ\r\n    dof rx\r\n  end\r\n:hierarchy\r\n  begin\r\n    root thigh\r\n    thigh shin\r\n  end\r\n";

    fn asf() -> Asf {
        parse_asf(ASF).unwrap()
    }

    #[test]
    fn asf_units_bones_and_hierarchy() {
        let a = asf();
        assert_eq!(a.units.length, 0.45);
        assert_eq!(a.units.angle, AngleUnit::Degrees);
        assert_eq!(a.bones.len(), 2);
        assert_eq!(a.bones[0].name, "thigh");
        assert_eq!(a.bones[0].parent, None);
        assert_eq!(a.bones[1].parent, Some(0));
        assert_eq!(a.bones[1].dof, vec![Dof::Rx]);
        let s = skeleton(&a, 1.0).unwrap();
        let names: Vec<&str> = s.names().collect();
        assert_eq!(names, ["root", "thigh", "shin"]);
        assert_eq!(s.joints[2].offset, glam::Vec3::new(0.0, -10.0, 0.0));
        assert_eq!(s.joints[2].end_site, Some(glam::Vec3::new(0.0, -5.0, 0.0)));
        assert!((a.metres_per_unit() - 0.0254 / 0.45).abs() < 1e-7);
    }

    #[test]
    fn rotation_is_c_m_c_inverse() {
        let a = asf();
        // thigh: C = Rz(90°); M = Rx(30°). C·M·C⁻¹ is a 30° turn about C·x = y.
        let amc = ":FULLY-SPECIFIED\n:DEGREES\n1\nroot 1 2 3 0 0 0\nthigh 30 0 0\nshin 0\n";
        let frames = parse_amc(amc, &a).unwrap();
        let m = motion(&a, &frames, 1.0).unwrap();
        assert_eq!(m.fps, 120.0);
        assert_eq!(m.translation(0, 0), glam::Vec3::new(1.0, 2.0, 3.0));
        let q = m.rotation(0, 1);
        let want = glam::Quat::from_rotation_y(30f32.to_radians());
        assert!(q.dot(want).abs() > 1.0 - 1e-6, "{q:?}");
    }

    #[test]
    fn errors_name_the_line() {
        let a = asf();
        for (amc, line, says) in [
            ("1\nroot 0 0 0 0 0 0\nknee 3\n", 3, "no bone 'knee'"),
            ("1\nroot 0 0 0 0 0\n", 2, "6 degrees of freedom"),
            ("1\nshin x\n", 2, "expected a number"),
            ("shin 1\n", 1, "before the first frame"),
            ("1\n3\n", 2, "frame 3 follows frame 1"),
            ("1\nshin 1\nshin 2\n", 3, "twice"),
            (":FULLY-SPECIFIED\n", 1, "no frames"),
        ] {
            match parse_amc(amc, &a) {
                Err(MotionError::Asf {
                    line: l, message, ..
                }) => {
                    assert_eq!(l, line, "{amc:?}: {message}");
                    assert!(message.contains(says), "{amc:?}: {message}");
                }
                other => panic!("{amc:?}: {other:?}"),
            }
        }
        for (bad, says) in [
            (ASF.replace("length 0.45", "length -1"), "positive"),
            (
                ASF.replace("    thigh shin\r\n", ""),
                "'shin' has no parent",
            ),
            (ASF.replace("root thigh", "root thigh knee"), "'knee'"),
            (ASF.replace("name shin", "name thigh"), "twice"),
            (ASF.replace("dof rx\r\n", "dof rw\r\n"), "dof"),
            (ASF.replace("  end\r\n:hierarchy", ":hierarchy"), "no `end`"),
            (ASF.replace("axis 0 0 0 XYZ", "axis 0 0 0 XXZ"), "axis"),
            (ASF.replace(":root", ":rot"), "no :root"),
        ] {
            let e = parse_asf(&bad).unwrap_err();
            assert!(matches!(e, MotionError::Asf { .. }), "{e}");
            assert!(e.to_string().contains(says), "{says}: {e}");
        }
    }
}
