//! Saving and loading a trained prior: the weights in burn's burnpack format
//! (`prior.bpk`) and, beside them, the config, normalisation statistics and
//! state layout as JSON (`prior.json`).
//!
//! Weights loaded with another config, or metadata written for another state
//! layout, give [`PriorError::ConfigMismatch`].

use std::path::Path;

use burn::module::Module;
use burn::prelude::*;
use burn::store::ModuleRecord;
use burn::tensor::Bytes;
use serde::{Deserialize, Serialize};

use crate::config::PriorConfig;
use crate::error::{PriorError, Result};
use crate::model::Prior;
use crate::state::layout_signature;
use crate::stats::NormStats;

pub const WEIGHTS_FILE: &str = "prior.bpk";
pub const META_FILE: &str = "prior.json";
/// Version of the metadata layout.
pub const META_FORMAT: u32 = 1;

/// What is saved beside the weights.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelMeta {
    pub format: u32,
    pub config: PriorConfig,
    pub stats: NormStats,
    /// [`layout_signature`] of the build that trained it.
    pub layout: String,
}

impl ModelMeta {
    pub fn new(config: PriorConfig, stats: NormStats) -> ModelMeta {
        ModelMeta {
            format: META_FORMAT,
            config,
            stats,
            layout: layout_signature(),
        }
    }

    pub fn from_json(text: &str, origin: &Path) -> Result<ModelMeta> {
        let meta: ModelMeta =
            serde_json::from_str(text).map_err(|e| PriorError::json(origin, e))?;
        if meta.format != META_FORMAT {
            return Err(PriorError::ConfigMismatch(format!(
                "{}: metadata format {} (this build reads {META_FORMAT})",
                origin.display(),
                meta.format
            )));
        }
        if meta.layout != layout_signature() {
            return Err(PriorError::ConfigMismatch(format!(
                "{}: the model was trained on another state layout\n  its layout:  {}\n  this build: {}",
                origin.display(),
                meta.layout,
                layout_signature()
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

/// Writes `dir/prior.bpk` and `dir/prior.json` (creating `dir`).
pub fn save_model(dir: &Path, model: &Prior, meta: &ModelMeta) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| PriorError::io(dir, e))?;
    save_weights(&dir.join(WEIGHTS_FILE), model)?;
    write_atomic(&dir.join(META_FILE), meta.to_json().as_bytes())
}

/// Writes the weights alone (burnpack), through a temporary file.
pub fn save_weights(path: &Path, model: &Prior) -> Result<()> {
    let bytes = model
        .clone()
        .into_record()
        .into_bytes()
        .map_err(|e| PriorError::record(path, e))?;
    write_atomic(path, &bytes)
}

/// Writes a file through a temporary file and a rename.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    std::fs::write(&tmp, bytes).map_err(|e| PriorError::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| PriorError::io(path, e))
}

/// Reads `dir/prior.json` and `dir/prior.bpk`.
pub fn load_model(dir: &Path, device: &Device) -> Result<(Prior, ModelMeta)> {
    let meta_path = dir.join(META_FILE);
    let text = std::fs::read_to_string(&meta_path).map_err(|e| PriorError::io(&meta_path, e))?;
    let meta = ModelMeta::from_json(&text, &meta_path)?;
    let weights_path = dir.join(WEIGHTS_FILE);
    let bytes = std::fs::read(&weights_path).map_err(|e| PriorError::io(&weights_path, e))?;
    let model = load_weights_bytes(&meta.config, bytes, &weights_path, device)?;
    Ok((model, meta))
}

/// Builds the module of `config` and loads burnpack weights into it.
pub fn load_weights_bytes(
    config: &PriorConfig,
    bytes: Vec<u8>,
    origin: &Path,
    device: &Device,
) -> Result<Prior> {
    config.validate()?;
    let record = ModuleRecord::from_bytes(Bytes::from_bytes_vec(bytes))
        .map_err(|e| PriorError::record(origin, e))?;
    let model = config
        .init(device)
        .try_load_record(record)
        .map_err(|e| match e {
            burn::store::RecordError::Validation(m) => PriorError::ConfigMismatch(format!(
                "{}: the weights do not fit the config ({m})",
                origin.display()
            )),
            other => PriorError::record(origin, other),
        })?;
    model.check_signature(config).map_err(|e| match e {
        PriorError::ConfigMismatch(m) => {
            PriorError::ConfigMismatch(format!("{}: {m}", origin.display()))
        }
        other => other,
    })?;
    Ok(model)
}

/// [`load_weights_bytes`] from a file.
pub fn load_weights(config: &PriorConfig, path: &Path, device: &Device) -> Result<Prior> {
    let bytes = std::fs::read(path).map_err(|e| PriorError::io(path, e))?;
    load_weights_bytes(config, bytes, path, device)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("phasemp-prior-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    fn small() -> PriorConfig {
        PriorConfig::new()
            .with_hidden(16)
            .with_groups(4)
            .with_latent(4)
    }

    #[test]
    fn weights_of_another_config_or_layout_are_a_typed_error() {
        let device = Device::flex();
        let dir = temp_dir("mismatch");
        let c = small();
        let meta = ModelMeta::new(c.clone(), NormStats::identity(&c));
        save_model(&dir, &c.init_seeded(&device, 1), &meta).unwrap();
        assert!(load_model(&dir, &device).is_ok());
        let path = dir.join(WEIGHTS_FILE);
        for other in [
            c.clone().with_hidden(32),
            c.clone().with_phase_features(0),
            c.clone().with_latent(8),
        ] {
            match load_weights(&other, &path, &device) {
                Err(PriorError::ConfigMismatch(m)) => assert!(m.contains("prior.bpk"), "{m}"),
                other => panic!("expected ConfigMismatch, got {other:?}"),
            }
        }
        // Same shapes, other meaning: the signature tells.
        match load_weights(&c.clone().with_siren_omega(30.0), &path, &device) {
            Err(PriorError::ConfigMismatch(m)) => assert!(m.contains("signature"), "{m}"),
            other => panic!("expected ConfigMismatch, got {other:?}"),
        }
        // The encoder reading the change instead of the state: a config the
        // weights were not made for.
        assert!(matches!(
            load_weights(
                &c.clone().with_encoder_reads_change(Some(true)),
                &path,
                &device
            ),
            Err(PriorError::ConfigMismatch(_))
        ));
        // Another state layout in the metadata.
        let mut other = meta.clone();
        other.layout = "state v0".into();
        std::fs::write(dir.join(META_FILE), other.to_json()).unwrap();
        match load_model(&dir, &device) {
            Err(PriorError::ConfigMismatch(m)) => {
                assert!(m.contains("another state layout"), "{m}")
            }
            other => panic!("expected ConfigMismatch, got {other:?}"),
        }
        std::fs::write(&path, b"not burnpack").unwrap();
        assert!(matches!(
            load_weights(&c, &path, &device),
            Err(PriorError::Record { .. })
        ));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
