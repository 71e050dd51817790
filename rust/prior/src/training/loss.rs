//! The loss of one batch of subsequences: the model rolled over the
//! predicted frames (the data's previous state or its own, detached), with
//! the reconstruction, KL and contact terms averaged over those frames.

use burn::prelude::*;

use crate::data::HostBatch;
use crate::model::{bce_with_logits, gaussian_kl, Prior};

fn tensor(values: &[f32], rows: usize, device: &Device) -> Tensor<2> {
    let cols = values.len() / rows.max(1);
    Tensor::from_data(TensorData::new(values.to_vec(), [rows, cols]), device)
}

/// The loss terms of one batch of subsequences, each averaged over the
/// predicted frames.
pub struct SequenceLoss {
    /// Mean squared error of the predicted states.
    pub recon: Tensor<1>,
    /// Mean over the batch of `KL(q ‖ p)`.
    pub kl: Tensor<1>,
    pub contact: Tensor<1>,
    /// Per predicted frame, `[B, CONTACTS]`.
    pub contact_logits: Vec<Tensor<2>>,
}

/// Runs the model over a batch of subsequences: frame `t ≥ 1` is predicted
/// from frame `t − 1` — the ground truth, or the model's own prediction where
/// `own[t − 1]` (`own[0]` is ignored: the first step always starts from the
/// data). `noise[t − 1]` (`[B * latent]`) draws `z_t = μ_q + σ_q·ε`; `None`
/// takes the posterior means. `input_noise[t − 1]` (`[B * STATE_DIM]`,
/// normalised units), when given, is added to the previous state the model
/// reads for frame `t` (the target stays the data's `x_t`).
pub fn sequence_loss(
    model: &Prior,
    batch: &HostBatch,
    affine: (&Tensor<2>, &Tensor<2>),
    own: &[bool],
    noise: Option<&[Vec<f32>]>,
    input_noise: Option<&[Vec<f32>]>,
    device: &Device,
) -> SequenceLoss {
    let b = batch.batch;
    let frames = batch.states.len();
    let predicted = frames - 1;
    let mut prev = tensor(&batch.states[0], b, device);
    let mut recon = Vec::with_capacity(predicted);
    let mut kl = Vec::with_capacity(predicted);
    let mut contact = Vec::with_capacity(predicted);
    let mut logits = Vec::with_capacity(predicted);
    let mut last: Option<Tensor<2>> = None;
    for t in 1..frames {
        if t > 1 && own[t - 1] {
            // Detached: the loss does not differentiate through the fed-back
            // prediction (see the module documentation).
            prev = last.take().expect("a previous prediction").detach();
        } else if t > 1 {
            prev = tensor(&batch.states[t - 1], b, device);
        }
        if let Some(n) = input_noise {
            prev = prev + tensor(&n[t - 1], b, device);
        }
        let target = tensor(&batch.states[t], b, device);
        let phase = (batch.phase_features > 0).then(|| tensor(&batch.phase[t], b, device));
        let (mq, lq) = model.posterior(prev.clone(), target.clone(), &phase, affine);
        let (mp, lp) = model.prior_dist(prev.clone(), &phase);
        let z = match noise {
            Some(n) => {
                let eps = tensor(&n[t - 1], b, device);
                mq.clone() + lq.clone().mul_scalar(0.5).exp() * eps
            }
            None => mq.clone(),
        };
        let step = model.decode(prev.clone(), z, &phase, affine.0, affine.1);
        recon.push((step.next.clone() - target).powi_scalar(2).mean());
        kl.push(gaussian_kl(mq, lq, mp, lp).mean());
        let labels = tensor(&batch.contacts[t], b, device);
        contact.push(bce_with_logits(step.contact_logits.clone(), labels));
        logits.push(step.contact_logits);
        last = Some(step.next);
    }
    let n = predicted as f32;
    SequenceLoss {
        recon: Tensor::cat(recon, 0).sum().div_scalar(n),
        kl: Tensor::cat(kl, 0).sum().div_scalar(n),
        contact: Tensor::cat(contact, 0).sum().div_scalar(n),
        contact_logits: logits,
    }
}

/// A one-value tensor as `f64`.
pub(super) fn scalar(t: Tensor<1>) -> f64 {
    t.into_scalar::<f32>() as f64
}
