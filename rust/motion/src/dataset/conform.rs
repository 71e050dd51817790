//! Bringing a clip of any rig and frame rate to what the models read: the
//! canonical joints, metres, 30 fps.
//!
//! A data folder may say how its clips map in `phasemp-data.json`
//! ([`DataManifest`], written by `phasemp data`); without one each clip's
//! bone-map preset is detected from its joint names.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{MotionError, Result};
use crate::motion::Motion;
use crate::resample::resample;
use crate::retarget::{self, canonical, BoneMap, Preset};

/// The file in a data folder that describes its clips.
pub const MANIFEST_FILE: &str = "phasemp-data.json";

/// The frame rate the shipped models work at.
pub const MODEL_FPS: f32 = 30.0;

/// How the clips of a data folder reach the canonical skeleton
/// (`DATA/phasemp-data.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DataManifest {
    /// Bone-map preset of every clip (`bandai`, `cmu`, `mixamo`…); `None`: detected per clip.
    #[serde(default)]
    pub preset: Option<String>,
    /// A bone map of the folder's rig onto the canonical joints (takes precedence over `preset`).
    #[serde(default)]
    pub bone_map: Option<BoneMap>,
    /// Metres per length unit of the files; `None`: the preset's unit.
    #[serde(default)]
    pub scale: Option<f32>,
    /// Frame rate every clip is resampled to.
    #[serde(default = "model_fps")]
    pub fps: f32,
    /// The ASF skeleton of `.amc` takes that have none beside them (relative
    /// to the data folder unless absolute).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub skeleton: Option<std::path::PathBuf>,
}

fn model_fps() -> f32 {
    MODEL_FPS
}

impl Default for DataManifest {
    fn default() -> Self {
        DataManifest {
            preset: None,
            bone_map: None,
            scale: None,
            fps: MODEL_FPS,
            skeleton: None,
        }
    }
}

impl DataManifest {
    /// The skeleton for `.amc` takes of the folder `dir`, as a path.
    pub fn skeleton_in(&self, dir: &Path) -> Option<std::path::PathBuf> {
        self.skeleton.as_ref().map(|s| {
            if s.is_absolute() {
                s.clone()
            } else {
                dir.join(s)
            }
        })
    }

    /// Reads `dir/phasemp-data.json`; `Ok(None)` when the folder has none.
    pub fn read(dir: &Path) -> Result<Option<DataManifest>> {
        let path = dir.join(MANIFEST_FILE);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(MotionError::io(&path, e)),
        };
        let m: DataManifest = serde_json::from_str(&text)
            .map_err(|e| MotionError::Dataset(format!("{}: {e}", path.display())))?;
        m.conform()
            .map_err(|e| MotionError::Dataset(format!("{}: {e}", path.display())))?;
        Ok(Some(m))
    }

    /// The conversion this manifest describes.
    pub fn conform(&self) -> Result<Conform> {
        let preset = match &self.preset {
            None => None,
            Some(name) => Some(Preset::parse(name).ok_or_else(|| {
                MotionError::Dataset(format!(
                    "unknown preset '{name}' (bandai, lafan1, cmu, mixamo, rigify, smpl)"
                ))
            })?),
        };
        if let Some(s) = self.scale {
            if !(s.is_finite() && s > 0.0) {
                return Err(MotionError::Dataset(format!(
                    "scale must be a positive number of metres per unit, got {s}"
                )));
            }
        }
        if !(self.fps.is_finite() && self.fps > 0.0) {
            return Err(MotionError::Dataset(format!(
                "fps must be positive, got {}",
                self.fps
            )));
        }
        Ok(Conform {
            preset,
            bone_map: self.bone_map.clone(),
            scale: self.scale,
            fps: self.fps,
        })
    }
}

/// How one clip is brought onto the canonical joints, in metres, at `fps`.
#[derive(Clone, Debug, PartialEq)]
pub struct Conform {
    pub preset: Option<Preset>,
    pub bone_map: Option<BoneMap>,
    pub scale: Option<f32>,
    pub fps: f32,
}

impl Default for Conform {
    /// Detect each clip's preset, use its unit, resample to 30 fps.
    fn default() -> Self {
        Conform {
            preset: None,
            bone_map: None,
            scale: None,
            fps: MODEL_FPS,
        }
    }
}

impl Conform {
    /// `motion`, read with `read_scale` metres per file unit, on canonical joints
    /// in metres at `self.fps`.
    ///
    /// A clip whose skeleton already has every canonical joint name (Bandai's,
    /// or one `phasemp convert` wrote) keeps its skeleton; any other is
    /// retargeted onto [`canonical::skeleton`] by the bone map, the preset, or the
    /// preset detected from its names, in that order. Errors name what is
    /// missing: no preset fits, a required joint unmapped.
    pub fn apply(&self, motion: Motion, read_scale: f32) -> Result<Motion> {
        self.apply_declared(motion, read_scale, None)
    }

    /// [`Conform::apply`] for a file that declares its own unit (`declared`
    /// metres per file unit: an ASF's `:units`), which then stands in for the
    /// preset's guess (`self.scale` still decides when set).
    pub fn apply_declared(
        &self,
        motion: Motion,
        read_scale: f32,
        declared: Option<f32>,
    ) -> Result<Motion> {
        let scale = self.scale.or(declared);
        let named_canonically = canonical::JOINT_NAMES
            .iter()
            .all(|n| motion.skeleton.index_of(n).is_some());
        let keep_skeleton = named_canonically
            && self.bone_map.is_none()
            && matches!(self.preset, None | Some(Preset::Bandai));
        let motion = if keep_skeleton {
            match scale {
                Some(s) => motion.scaled(s / read_scale),
                None => motion,
            }
        } else {
            let preset = match self.preset {
                Some(p) => Some(p),
                None => Preset::detect(&motion.skeleton),
            };
            let unit = scale
                .or(preset.map(|p| p.default_scale()))
                .unwrap_or(read_scale);
            let motion = if unit == read_scale {
                motion
            } else {
                motion.scaled(unit / read_scale)
            };
            let map = match (&self.bone_map, preset) {
                (Some(m), _) => m.clone(),
                (None, Some(p)) => p.bone_map_for(&motion.skeleton),
                (None, None) => return retarget::to_canonical(&motion),
            };
            retarget::retarget(&motion, &map, canonical::skeleton())?
        };
        if motion.frames() < 2 {
            return Ok(motion);
        }
        resample(&motion, self.fps)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn manifest_round_trips_and_rejects_bad_values() {
        let m = DataManifest {
            preset: Some("cmu".into()),
            scale: Some(0.05),
            ..DataManifest::default()
        };
        let back: DataManifest = serde_json::from_str(&serde_json::to_string(&m).unwrap()).unwrap();
        assert_eq!(back, m);
        assert_eq!(back.conform().unwrap().preset, Some(Preset::Cmu));
        // Defaults: detect per clip, 30 fps.
        let empty: DataManifest = serde_json::from_str("{}").unwrap();
        assert_eq!(empty.conform().unwrap(), Conform::default());
        let bad = DataManifest {
            preset: Some("maya".into()),
            ..DataManifest::default()
        };
        assert!(bad.conform().unwrap_err().to_string().contains("maya"));
        let bad = DataManifest {
            scale: Some(-1.0),
            ..DataManifest::default()
        };
        assert!(bad.conform().unwrap_err().to_string().contains("scale"));
    }
}
