//! A rig's map as a user names it (`--map` on the command line, `bone_map=`
//! in Python): a preset's name, or the path of a bone-map JSON file.

use std::path::Path;

use crate::error::{MotionError, Result};

use super::{BoneMap, Preset};

/// What a `--map` argument names.
#[derive(Clone, Debug, PartialEq)]
pub enum RigMap {
    Preset(Preset),
    Map(BoneMap),
}

impl RigMap {
    /// A preset name (any case, `Preset::parse`'s spellings) or else a
    /// bone-map JSON file ([`BoneMap::from_json`]); neither is a
    /// [`MotionError::BoneMap`] that names the argument and the presets.
    pub fn from_arg(arg: &str) -> Result<RigMap> {
        if let Some(p) = Preset::parse(arg) {
            return Ok(RigMap::Preset(p));
        }
        let text = std::fs::read_to_string(Path::new(arg)).map_err(|e| {
            let names: Vec<&str> = Preset::ALL.iter().map(|p| p.name()).collect();
            MotionError::BoneMap(format!(
                "'{arg}' is neither a preset ({}) nor a readable bone-map file: {e}",
                names.join(", ")
            ))
        })?;
        BoneMap::from_json(&text)
            .map(RigMap::Map)
            .map_err(|e| MotionError::BoneMap(format!("{arg}: {e}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_preset_name_or_a_bone_map_file() {
        assert_eq!(
            RigMap::from_arg("CMU").unwrap(),
            RigMap::Preset(Preset::Cmu)
        );
        let dir = std::env::temp_dir().join(format!("phasemp-rigmap-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("map.json");
        let map = BoneMap::new([("pelvis", "Hips")]);
        std::fs::write(&file, map.to_json()).unwrap();
        assert_eq!(
            RigMap::from_arg(file.to_str().unwrap()).unwrap(),
            RigMap::Map(map)
        );
        std::fs::write(&file, "{").unwrap();
        let err = RigMap::from_arg(file.to_str().unwrap())
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("map.json") && err.contains("invalid bone map JSON"),
            "{err}"
        );
        let err = RigMap::from_arg("no-such-rig").unwrap_err().to_string();
        assert!(
            err.contains("neither a preset") && err.contains("mixamo"),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
