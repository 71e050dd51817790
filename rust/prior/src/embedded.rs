//! The shipped models (`rust/prior/model/phase` and `rust/prior/model/nophase`),
//! embedded in the binary.
//!
//! Trained on Bandai Namco Research Motion datasets 1 and 2 (`train.txt`),
//! licence CC BY-NC 4.0: non-commercial use, attribution required. Each
//! folder's `model_card.json` records the command and validation figures.

use std::path::Path;

use crate::error::{PriorError, Result};
use crate::rollout::PriorModel;

/// Which shipped prior.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shipped {
    /// The phase-conditioned default.
    Phase,
    /// The same network trained without phase (the ablation).
    NoPhase,
}

impl Shipped {
    pub fn name(self) -> &'static str {
        match self {
            Shipped::Phase => "phase",
            Shipped::NoPhase => "nophase",
        }
    }

    fn files(self) -> Option<(&'static str, &'static [u8], &'static str)> {
        match self {
            #[cfg(prior_phase)]
            Shipped::Phase => Some((
                include_str!("../model/phase/prior.json"),
                include_bytes!("../model/phase/prior.bpk"),
                include_str!("../model/phase/model_card.json"),
            )),
            #[cfg(prior_nophase)]
            Shipped::NoPhase => Some((
                include_str!("../model/nophase/prior.json"),
                include_bytes!("../model/nophase/prior.bpk"),
                include_str!("../model/nophase/model_card.json"),
            )),
            #[allow(unreachable_patterns)]
            _ => None,
        }
    }

    /// Whether this build carries the model.
    pub fn is_embedded(self) -> bool {
        self.files().is_some()
    }

    /// The embedded model on the default device.
    pub fn load(self) -> Result<PriorModel> {
        match self.files() {
            Some((meta, weights, _)) => PriorModel::from_bytes(
                meta,
                weights.to_vec(),
                Path::new(&format!("<embedded {} prior>", self.name())),
            ),
            None => Err(PriorError::Data(format!(
                "this build has no embedded {} prior ({} was missing at build time)",
                self.name(),
                Path::new(env!("CARGO_MANIFEST_DIR"))
                    .join("model")
                    .join(self.name())
                    .display()
            ))),
        }
    }

    /// The model card JSON.
    pub fn model_card(self) -> Option<&'static str> {
        self.files().map(|f| f.2)
    }
}

/// The default (phase-conditioned) prior.
pub fn default_model() -> Result<PriorModel> {
    Shipped::Phase.load()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::encode;
    use crate::synthetic::synthetic_motion;

    #[test]
    fn the_embedded_models_load_and_reconstruct() {
        for which in [Shipped::Phase, Shipped::NoPhase] {
            if !which.is_embedded() {
                assert!(which.load().is_err());
                continue;
            }
            let model = which.load().unwrap();
            assert_eq!(model.config().uses_phase(), which == Shipped::Phase);
            let (states, _) = encode(&synthetic_motion(20, 1)).unwrap();
            let phase = vec![0.1f32; 20 * model.config().phase_features];
            let r = model.reconstruct(&[&states], &[&phase]).unwrap();
            assert!(r[0].states.values.iter().all(|v| v.is_finite()));
            assert!(which
                .model_card()
                .is_some_and(|c| c.contains("CC BY-NC 4.0")));
        }
    }
}
