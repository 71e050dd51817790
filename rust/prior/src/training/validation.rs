//! Validation after every epoch: the figures of the model on the val split
//! (its own predictions fed back, latents at the posterior means; and the
//! one-step error), and what "best epoch" means.

use burn::module::Module;
use burn::prelude::*;
use serde::{Deserialize, Serialize};

use super::loss::{scalar, sequence_loss};
use crate::data::Split;
use crate::error::{PriorError, Result};
use crate::model::Prior;
use crate::stats::NormStats;

/// Validation figures (normalised state units).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalStats {
    /// Mean squared error of the predicted states, feeding back the model's
    /// own predictions, latents at the posterior means.
    pub recon: f64,
    /// The same, feeding the ground-truth previous state (one-step).
    pub recon_teacher: f64,
    /// Mean `KL(q ‖ p)` per frame, nats.
    pub kl: f64,
    /// Share of contact labels predicted right (logit > 0 ⇔ contact).
    pub contact_accuracy: f64,
    pub sequences: usize,
}

impl EvalStats {
    /// What "best" means: `recon + β·KL` at the full KL weight.
    pub fn score(&self, kl_weight: f64) -> f64 {
        self.recon + kl_weight * self.kl
    }
}

/// Validation figures of `model` on subsequences of `split` (no autodiff).
pub fn evaluate(
    model: &Prior,
    split: &Split,
    starts: &[(u32, u32)],
    frames: usize,
    stats: &NormStats,
    device: &Device,
) -> Result<EvalStats> {
    let device = device.clone().without_autodiff();
    let model = model.valid().to_device(&device);
    let (a, b) = stats.delta_affine_tensors(&device);
    let (mut recon, mut teacher, mut kl, mut right, mut labels, mut n) =
        (0.0, 0.0, 0.0, 0usize, 0usize, 0usize);
    for chunk in starts.chunks(512) {
        let batch = split.batch(chunk, frames + 1);
        let own = vec![true; frames];
        let l = sequence_loss(&model, &batch, (&a, &b), &own, None, None, &device);
        let w = chunk.len() as f64;
        recon += scalar(l.recon) * w;
        kl += scalar(l.kl) * w;
        for (t, logits) in l.contact_logits.into_iter().enumerate() {
            let v: Vec<f32> = logits
                .into_data()
                .try_into_vec()
                .map_err(|e| PriorError::Invalid(format!("reading logits: {e:?}")))?;
            for (p, y) in v.iter().zip(&batch.contacts[t + 1]) {
                right += usize::from((*p > 0.0) == (*y > 0.5));
                labels += 1;
            }
        }
        let l = sequence_loss(
            &model,
            &batch,
            (&a, &b),
            &vec![false; frames],
            None,
            None,
            &device,
        );
        teacher += scalar(l.recon) * w;
        n += chunk.len();
    }
    let d = n.max(1) as f64;
    Ok(EvalStats {
        recon: recon / d,
        recon_teacher: teacher / d,
        kl: kl / d,
        contact_accuracy: right as f64 / labels.max(1) as f64,
        sequences: n,
    })
}
