//! Saving and loading a trained network: the weights in burn's burnpack
//! format (`completion.bpk`) and, beside them, the config, the input
//! statistics and the feature layout as JSON (`completion.json`).

use std::path::Path;

use burn::module::Module;
use burn::prelude::*;
use burn::store::ModuleRecord;
use burn::tensor::Bytes;
use serde::{Deserialize, Serialize};

use crate::config::CompletionConfig;
use crate::error::{CompletionError, Result};
use crate::features::{INPUT, OUTPUT};
use crate::model::CompletionNet;
use crate::stats::InputStats;

pub const WEIGHTS_FILE: &str = "completion.bpk";
pub const META_FILE: &str = "completion.json";
pub const META_FORMAT: u32 = 1;

/// The feature layout of this build ([`crate::features`]).
pub fn layout_signature() -> String {
    format!("completion-v1 input {INPUT} output {OUTPUT}: fill root pos/vel, 6D, positions, velocities, masks, time to observed; residual root + 6D")
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelMeta {
    pub format: u32,
    pub config: CompletionConfig,
    pub stats: InputStats,
    pub layout: String,
}

impl ModelMeta {
    pub fn new(config: CompletionConfig, stats: InputStats) -> ModelMeta {
        ModelMeta {
            format: META_FORMAT,
            config,
            stats,
            layout: layout_signature(),
        }
    }

    pub fn from_json(text: &str, origin: &Path) -> Result<ModelMeta> {
        let mut value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| CompletionError::json(origin, e))?;
        if let Some(model) = value.get_mut("config") {
            crate::config::with_added_fields(model);
        }
        let meta: ModelMeta =
            serde_json::from_value(value).map_err(|e| CompletionError::json(origin, e))?;
        if meta.format != META_FORMAT {
            return Err(CompletionError::ConfigMismatch(format!(
                "{}: metadata format {} (this build reads {META_FORMAT})",
                origin.display(),
                meta.format
            )));
        }
        if meta.layout != layout_signature() {
            return Err(CompletionError::ConfigMismatch(format!(
                "{}: the model was trained on another feature layout\n  its layout:  {}\n  this build: {}",
                origin.display(),
                meta.layout,
                layout_signature()
            )));
        }
        meta.config.validate()?;
        meta.stats.validate(meta.config.input())?;
        Ok(meta)
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("model metadata serialises")
    }
}

/// Writes `dir/completion.bpk` and `dir/completion.json` (creating `dir`).
pub fn save_model(dir: &Path, model: &CompletionNet, meta: &ModelMeta) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| CompletionError::io(dir, e))?;
    save_weights(&dir.join(WEIGHTS_FILE), model)?;
    write_atomic(&dir.join(META_FILE), meta.to_json().as_bytes())
}

pub fn save_weights(path: &Path, model: &CompletionNet) -> Result<()> {
    let bytes = model
        .clone()
        .into_record()
        .into_bytes()
        .map_err(|e| CompletionError::record(path, e))?;
    write_atomic(path, &bytes)
}

/// Writes a file through a temporary file and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    std::fs::write(&tmp, bytes).map_err(|e| CompletionError::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| CompletionError::io(path, e))
}

pub fn load_model(dir: &Path, device: &Device) -> Result<(CompletionNet, ModelMeta)> {
    let meta_path = dir.join(META_FILE);
    let text =
        std::fs::read_to_string(&meta_path).map_err(|e| CompletionError::io(&meta_path, e))?;
    let meta = ModelMeta::from_json(&text, &meta_path)?;
    let weights_path = dir.join(WEIGHTS_FILE);
    let bytes = std::fs::read(&weights_path).map_err(|e| CompletionError::io(&weights_path, e))?;
    let model = load_weights_bytes(&meta.config, bytes, &weights_path, device)?;
    Ok((model, meta))
}

pub fn load_weights_bytes(
    config: &CompletionConfig,
    bytes: Vec<u8>,
    origin: &Path,
    device: &Device,
) -> Result<CompletionNet> {
    config.validate()?;
    let record = ModuleRecord::from_bytes(Bytes::from_bytes_vec(bytes))
        .map_err(|e| CompletionError::record(origin, e))?;
    let model = config
        .init(device)
        .try_load_record(record)
        .map_err(|e| match e {
            burn::store::RecordError::Validation(m) => CompletionError::ConfigMismatch(format!(
                "{}: the weights do not fit the config ({m})",
                origin.display()
            )),
            other => CompletionError::record(origin, other),
        })?;
    model.check_signature(config).map_err(|e| match e {
        CompletionError::ConfigMismatch(m) => {
            CompletionError::ConfigMismatch(format!("{}: {m}", origin.display()))
        }
        other => other,
    })?;
    Ok(model)
}

pub fn load_weights(
    config: &CompletionConfig,
    path: &Path,
    device: &Device,
) -> Result<CompletionNet> {
    let bytes = std::fs::read(path).map_err(|e| CompletionError::io(path, e))?;
    load_weights_bytes(config, bytes, path, device)
}
