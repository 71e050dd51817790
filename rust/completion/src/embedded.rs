//! The shipped model (`rust/completion/model`), embedded in the binary.
//!
//! Trained on Bandai Namco Research Motion datasets 1 and 2 (`train.txt`),
//! licence CC BY-NC 4.0: non-commercial use, attribution required. The
//! folder's `model_card.json` records the command and validation figures.

use std::path::Path;

use crate::error::{CompletionError, Result};
use crate::infer::Completer;

#[cfg(completion_shipped)]
const FILES: Option<(&str, &[u8], &str)> = Some((
    include_str!("../model/completion.json"),
    include_bytes!("../model/completion.bpk"),
    include_str!("../model/model_card.json"),
));
#[cfg(not(completion_shipped))]
const FILES: Option<(&str, &[u8], &str)> = None;

/// Whether this build carries the shipped model.
pub fn is_embedded() -> bool {
    FILES.is_some()
}

/// The shipped model.
pub fn default_model() -> Result<Completer> {
    match FILES {
        Some((meta, weights, _)) => Completer::from_bytes(meta, weights.to_vec(), Path::new("<embedded completion network>")),
        None => Err(CompletionError::Invalid(
            "this build carries no completion network (rust/completion/model is empty); pass a model folder from `phasemp train completion`".into(),
        )),
    }
}

/// The shipped model's card (JSON).
pub fn model_card() -> Option<&'static str> {
    FILES.map(|(_, _, card)| card)
}
