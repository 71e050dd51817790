//! The model card written beside trained weights (`model_card.json`): the
//! data, the command and config that made the weights, and their validation
//! figures. The shipped model's card is `rust/pae/model/model_card.json`
//! ([`crate::embedded::model_card`]).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::config::TrainingConfig;
use crate::data::TrainingData;
use crate::error::{PaeError, Result};
use crate::training::{EpochReport, EvalStats, TrainingReport};

/// File name of the model card in a training folder.
pub const CARD_FILE: &str = "model_card.json";

/// What the Bandai Namco data sets' licence asks of models trained on them.
pub const BANDAI_LICENCE: &str =
    "CC BY-NC 4.0 (inherited from the Bandai Namco Research Motion datasets; non-commercial use, attribution required)";

/// The training data of a card.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CardData {
    /// What the training split is.
    pub train: String,
    /// What the validation split is.
    pub val: String,
    pub train_clips: usize,
    pub train_frames: usize,
    pub val_clips: usize,
    pub val_frames: usize,
    /// The data folder the splits were read from, as given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dir: Option<String>,
    /// Content group of the training clips ([`crate::groups::Group`]), when not `all`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub train_group: Option<String>,
    /// Content group of the validation clips, when not `all`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub val_group: Option<String>,
    /// Clips kept of the training split (`--limit-clips`), when limited.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limit_clips: Option<usize>,
}

impl CardData {
    /// Clip and frame counts of `data`, with the Bandai descriptions of the
    /// `train.txt` and `val.txt` splits.
    pub fn bandai(data: &TrainingData) -> CardData {
        CardData {
            train: "Bandai Namco Research Motion datasets 1 and 2, train.txt".into(),
            val: "val.txt".into(),
            train_clips: data.train.clips.len(),
            train_frames: data.train.total_frames(),
            val_clips: data.val.clips.len(),
            val_frames: data.val.total_frames(),
            dir: None,
            train_group: None,
            val_group: None,
            limit_clips: None,
        }
    }
}

/// Validation figures of the best weights.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CardValidation {
    /// How the figures are computed.
    pub metric: String,
    /// Windows centred on every `val_stride`-th frame (as during training).
    pub val_stride: usize,
    /// 0-based epoch of the best weights.
    pub best_epoch: usize,
    pub mean: f64,
    pub max: f64,
    pub windows: usize,
    /// The best weights on the window of every validation frame (stride 1).
    pub all_frames: EvalStats,
}

/// The model card (see the module doc).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelCard {
    pub model: String,
    pub data: CardData,
    pub licence: String,
    /// The command line that trains these weights.
    pub command: String,
    pub config: TrainingConfig,
    pub validation: CardValidation,
    pub history: Vec<EpochReport>,
    /// Wall-clock seconds from the start of training to the end of the final validation.
    pub training_seconds: f64,
    /// What it ran on.
    pub machine: String,
    /// Any other fields (notes added by hand to a shipped card), kept as they are.
    #[serde(flatten)]
    pub extra: serde_json::Map<String, serde_json::Value>,
}

impl ModelCard {
    /// The card of a finished training run: `report` from [`crate::train`],
    /// `all_frames` the best weights' figures on every validation frame.
    pub fn new(
        command: String,
        config: &TrainingConfig,
        data: CardData,
        report: &TrainingReport,
        all_frames: EvalStats,
        training_seconds: f64,
    ) -> ModelCard {
        let threads = std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(0);
        let backend = if cfg!(feature = "flex") {
            "flex"
        } else {
            "default"
        };
        ModelCard {
            model: "PhaseMP periodic autoencoder (PAE, DeepPhase-style)".into(),
            data,
            licence: BANDAI_LICENCE.into(),
            command,
            config: config.clone(),
            validation: CardValidation {
                metric: "per-window mean squared reconstruction error in normalised input units; mean and max over windows"
                    .into(),
                val_stride: config.val_stride,
                best_epoch: report.best_epoch,
                mean: report.best_val.mean,
                max: report.best_val.max,
                windows: report.best_val.windows,
                all_frames,
            },
            history: report.history.clone(),
            training_seconds,
            machine: format!("{threads} CPU threads, burn {backend} backend"),
            extra: serde_json::Map::new(),
        }
    }

    /// Parses a card; `origin` names it in errors.
    pub fn from_json(text: &str, origin: &Path) -> Result<ModelCard> {
        serde_json::from_str(text).map_err(|e| PaeError::json(origin, e))
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a model card serialises")
    }

    /// Writes the card as pretty JSON to `path`.
    pub fn write(&self, path: &Path) -> Result<()> {
        std::fs::write(path, self.to_json()).map_err(|e| PaeError::io(path, e))
    }

    /// Reads a card from `path`.
    pub fn read(path: &Path) -> Result<ModelCard> {
        let text = std::fs::read_to_string(path).map_err(|e| PaeError::io(path, e))?;
        ModelCard::from_json(&text, path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::PaeConfig;

    const SHIPPED: &str = include_str!("../model/model_card.json");

    #[test]
    fn the_shipped_card_parses_and_names_its_config() {
        let card = ModelCard::from_json(SHIPPED, Path::new("model_card.json")).unwrap();
        let mut expected = TrainingConfig::new(PaeConfig::new());
        expected.epochs = 16;
        expected.windows_per_epoch = 6144;
        expected.val_stride = 20;
        assert_eq!(card.config, expected);
        assert_eq!(card.history.len(), 16);
        assert_eq!(card.validation.best_epoch, 15);
        assert!(
            card.command.starts_with("phasemp train pae "),
            "{}",
            card.command
        );
        assert_eq!(card.licence, BANDAI_LICENCE);
        // Hand-written notes survive a round trip.
        assert!(card.extra.contains_key("files"));
        let again = ModelCard::from_json(&card.to_json(), Path::new("again")).unwrap();
        assert_eq!(
            (&again.config, &again.command, &again.extra),
            (&card.config, &card.command, &card.extra)
        );
    }

    #[test]
    fn optional_data_fields_are_left_out_when_unset() {
        let card = ModelCard::from_json(SHIPPED, Path::new("model_card.json")).unwrap();
        let json = card.to_json();
        assert!(!json.contains("train_group") && !json.contains("limit_clips"));
        let mut data = card.data.clone();
        data.train_group = Some("A".into());
        data.limit_clips = Some(4);
        let v = serde_json::to_value(&data).unwrap();
        assert_eq!(v["train_group"], "A");
        assert_eq!(v["limit_clips"], 4);
        assert!(v.get("val_group").is_none());
    }

    #[test]
    fn a_broken_card_is_a_json_error_naming_the_file() {
        match ModelCard::from_json("{\"model\": 1}", Path::new("x/model_card.json")) {
            Err(e @ PaeError::Json { .. }) => {
                assert!(e.to_string().starts_with("x/model_card.json"))
            }
            other => panic!("expected a JSON error, got {other:?}"),
        }
    }
}
