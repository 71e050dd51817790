//! The shipped default model (`rust/pae/model/`), embedded in the binary.
//!
//! Trained on Bandai Namco Research Motion datasets 1 and 2 (`train.txt`),
//! licence CC BY-NC 4.0: non-commercial use, attribution required. The model
//! card (`model/model_card.json`) records the command and validation figures.

use std::path::Path;

#[cfg(not(pae_embedded))]
use crate::error::PaeError;
use crate::error::Result;
use crate::extract::PhaseModel;

#[cfg(pae_embedded)]
const WEIGHTS: &[u8] = include_bytes!("../model/pae.bpk");
#[cfg(pae_embedded)]
const META: &str = include_str!("../model/pae.json");
#[cfg(pae_card)]
const CARD: Option<&str> = Some(include_str!("../model/model_card.json"));
#[cfg(not(pae_card))]
const CARD: Option<&str> = None;

/// Whether this build carries the default model.
pub fn has_default_model() -> bool {
    cfg!(pae_embedded)
}

/// The embedded default model, on [`crate::default_device`].
pub fn default_model() -> Result<PhaseModel> {
    #[cfg(pae_embedded)]
    {
        PhaseModel::from_bytes(META, WEIGHTS.to_vec(), Path::new("<embedded pae.bpk>"))
    }
    #[cfg(not(pae_embedded))]
    {
        Err(PaeError::Data(format!(
            "this build has no embedded PAE model ({} was missing at build time)",
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("model/pae.bpk")
                .display()
        )))
    }
}

/// The model card JSON of the embedded model.
pub fn model_card() -> Option<&'static str> {
    CARD
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synthetic::walking_motion;

    #[test]
    fn the_embedded_model_loads_and_gives_a_phase() {
        if !has_default_model() {
            assert!(default_model().is_err());
            return;
        }
        let model = default_model().unwrap();
        assert_eq!(model.config(), &crate::PaeConfig::new());
        let track = model
            .extract_phase(&walking_motion(150, 30.0, 1.0, 0.2))
            .unwrap();
        assert_eq!(track.frames(), 150);
        assert!(track
            .amplitude
            .iter()
            .chain(&track.frequency)
            .chain(&track.offset)
            .all(|v| v.is_finite()));
        assert!(model_card().is_some_and(|c| c.contains("CC BY-NC 4.0")));
    }
}
