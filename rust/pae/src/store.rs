//! Saving and loading a trained PAE: the weights in burn's burnpack format
//! (`pae.bpk`) and, beside them, the config and normalisation statistics as
//! JSON (`pae.json`).
//!
//! The weights carry their config's signature (see [`crate::model::Pae`]), so
//! weights loaded with a config they were not made for give
//! [`PaeError::ConfigMismatch`] — whether the shapes differ or not.

use std::path::Path;

use burn::module::Module;
use burn::prelude::*;
use burn::store::ModuleRecord;
use burn::tensor::Bytes;
use serde::{Deserialize, Serialize};

use crate::config::{NormStats, PaeConfig};
use crate::error::{PaeError, Result};
use crate::features::INPUT_JOINTS;
use crate::model::Pae;

/// File name of the weights inside a model folder.
pub const WEIGHTS_FILE: &str = "pae.bpk";
/// File name of the metadata (config, statistics) inside a model folder.
pub const META_FILE: &str = "pae.json";
/// Version of the metadata layout.
pub const META_FORMAT: u32 = 1;

/// What is saved beside the weights.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelMeta {
    pub format: u32,
    pub config: PaeConfig,
    pub stats: NormStats,
    /// The input joints in feature order (3 velocity components each).
    pub joints: Vec<String>,
    /// How the input features are made.
    pub features: String,
}

impl ModelMeta {
    pub fn new(config: PaeConfig, stats: NormStats) -> ModelMeta {
        ModelMeta {
            format: META_FORMAT,
            config,
            stats,
            joints: INPUT_JOINTS.iter().map(|s| s.to_string()).collect(),
            features:
                "joint velocities (m/s) in the heading frame of each frame, normalised by stats"
                    .into(),
        }
    }

    pub fn from_json(text: &str, origin: &Path) -> Result<ModelMeta> {
        let meta: ModelMeta = serde_json::from_str(text).map_err(|e| PaeError::json(origin, e))?;
        if meta.format != META_FORMAT {
            return Err(PaeError::ConfigMismatch(format!(
                "{}: metadata format {} (this build reads {META_FORMAT})",
                origin.display(),
                meta.format
            )));
        }
        meta.config.validate()?;
        meta.stats.validate(&meta.config)?;
        Ok(meta)
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("model metadata serialises")
    }
}

/// Writes `dir/pae.bpk` and `dir/pae.json` (creating `dir`).
pub fn save_model(dir: &Path, model: &Pae, meta: &ModelMeta) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| PaeError::io(dir, e))?;
    let weights = dir.join(WEIGHTS_FILE);
    save_weights(&weights, model)?;
    let meta_path = dir.join(META_FILE);
    write_atomic(&meta_path, meta.to_json().as_bytes())
}

/// Writes the weights alone (burnpack), through a temporary file.
pub fn save_weights(path: &Path, model: &Pae) -> Result<()> {
    let bytes = model
        .clone()
        .into_record()
        .into_bytes()
        .map_err(|e| PaeError::record(path, e))?;
    write_atomic(path, &bytes)
}

/// Writes a file through a temporary file and a rename.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    std::fs::write(&tmp, bytes).map_err(|e| PaeError::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| PaeError::io(path, e))
}

/// Reads `dir/pae.json` and `dir/pae.bpk`.
pub fn load_model(dir: &Path, device: &Device) -> Result<(Pae, ModelMeta)> {
    let meta_path = dir.join(META_FILE);
    let text = std::fs::read_to_string(&meta_path).map_err(|e| PaeError::io(&meta_path, e))?;
    let meta = ModelMeta::from_json(&text, &meta_path)?;
    let weights_path = dir.join(WEIGHTS_FILE);
    let bytes = std::fs::read(&weights_path).map_err(|e| PaeError::io(&weights_path, e))?;
    let model = load_weights_bytes(&meta.config, bytes, &weights_path, device)?;
    Ok((model, meta))
}

/// Builds the module of `config` and loads burnpack weights into it.
///
/// Errors: [`PaeError::ConfigMismatch`] when the weights were made for another
/// config (other shapes, or the same shapes with another signature);
/// [`PaeError::Record`] when the bytes are not a burnpack record.
pub fn load_weights_bytes(
    config: &PaeConfig,
    bytes: Vec<u8>,
    origin: &Path,
    device: &Device,
) -> Result<Pae> {
    config.validate()?;
    let record = ModuleRecord::from_bytes(Bytes::from_bytes_vec(bytes))
        .map_err(|e| PaeError::record(origin, e))?;
    let model = config
        .init(device)
        .try_load_record(record)
        .map_err(|e| match e {
            burn::store::RecordError::Validation(m) => PaeError::ConfigMismatch(format!(
                "{}: the weights do not fit the config ({m})",
                origin.display()
            )),
            other => PaeError::record(origin, other),
        })?;
    model.check_signature(config).map_err(|e| match e {
        PaeError::ConfigMismatch(m) => {
            PaeError::ConfigMismatch(format!("{}: {m}", origin.display()))
        }
        other => other,
    })?;
    Ok(model)
}

/// [`load_weights_bytes`] from a file.
pub fn load_weights(config: &PaeConfig, path: &Path, device: &Device) -> Result<Pae> {
    let bytes = std::fs::read(path).map_err(|e| PaeError::io(path, e))?;
    load_weights_bytes(config, bytes, path, device)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::extract::PhaseModel;
    use crate::synthetic::sine_velocities;

    fn temp_dir(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("phasemp-pae-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    fn tiny() -> PaeConfig {
        PaeConfig::new()
            .with_input_channels(6)
            .with_hidden_channels(4)
            .with_latent_channels(3)
            .with_kernel_size(7)
            .with_window(15)
    }

    #[test]
    fn save_then_load_gives_identical_outputs() {
        let device = Device::flex();
        let config = tiny();
        let mut stats = NormStats::identity(6);
        stats.mean[2] = 0.5;
        let model = PhaseModel::new(
            config.init_seeded(&device, 8),
            ModelMeta::new(config, stats),
            &device,
        )
        .unwrap();
        let dir = temp_dir("save-load");
        model.save(&dir).unwrap();
        let loaded = PhaseModel::load(&dir).unwrap();
        assert_eq!(loaded.meta(), model.meta());
        let v = sine_velocities(80, 6, 2);
        assert_eq!(
            model.extract_from_velocities(&v).unwrap(),
            loaded.extract_from_velocities(&v).unwrap()
        );
        // In memory too.
        let json = std::fs::read_to_string(dir.join(META_FILE)).unwrap();
        let bytes = std::fs::read(dir.join(WEIGHTS_FILE)).unwrap();
        let from_bytes = PhaseModel::from_bytes(&json, bytes, &dir).unwrap();
        assert_eq!(
            model.extract_from_velocities(&v).unwrap(),
            from_bytes.extract_from_velocities(&v).unwrap()
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn weights_made_for_another_config_are_a_typed_error() {
        let device = Device::flex();
        let dir = temp_dir("mismatch");
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(WEIGHTS_FILE);
        save_weights(&path, &tiny().init_seeded(&device, 1)).unwrap();
        assert!(load_weights(&tiny(), &path, &device).is_ok());
        // Other shapes.
        for other in [
            tiny().with_latent_channels(4),
            tiny().with_window(17),
            tiny().with_kernel_size(5),
        ] {
            match load_weights(&other, &path, &device) {
                Err(PaeError::ConfigMismatch(m)) => assert!(m.contains("pae.bpk"), "{m}"),
                other => panic!("expected ConfigMismatch, got {other:?}"),
            }
        }
        // Same shapes, another meaning (frame rate): the stored signature tells.
        match load_weights(&tiny().with_fps(60.0), &path, &device) {
            Err(PaeError::ConfigMismatch(m)) => {
                assert!(m.contains("fps=30") && m.contains("fps=60"), "{m}")
            }
            other => panic!("expected ConfigMismatch, got {other:?}"),
        }
        // Not a record at all.
        std::fs::write(&path, b"not burnpack").unwrap();
        assert!(matches!(
            load_weights(&tiny(), &path, &device),
            Err(PaeError::Record { .. })
        ));
        // Statistics that do not fit the config.
        let meta = ModelMeta::new(tiny(), NormStats::identity(5));
        assert!(matches!(
            ModelMeta::from_json(&meta.to_json(), &dir),
            Err(PaeError::ConfigMismatch(_))
        ));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
