//! From a batch's host arrays to predicted poses: the network's residual
//! added to the fill, Gram–Schmidt, FK.

use burn::prelude::*;
use glam::{Quat, Vec3};
use phasemp_motion::rotation::from_6d;
use phasemp_motion::Motion;

use crate::data::HostBatch;
use crate::features::OUTPUT;
use crate::model::CompletionNet;
use crate::observed::JOINTS;

/// The batch's input and fill as tensors.
///
/// # Shapes
/// → (input `[B, F, width]`, base `[B, F, OUTPUT]`).
pub fn batch_tensors(b: &HostBatch, device: &Device) -> (Tensor<3>, Tensor<3>) {
    let width = b.input.len() / (b.batch * b.frames);
    let input = Tensor::<3>::from_data(
        TensorData::new(b.input.clone(), [b.batch, b.frames, width]),
        device,
    );
    let base = Tensor::<3>::from_data(
        TensorData::new(b.base.clone(), [b.batch, b.frames, OUTPUT]),
        device,
    );
    (input, base)
}

/// Predicted pose values: fill plus residual.
///
/// # Shapes
/// `input` `[B, F, width]`, `base` `[B, F, OUTPUT]` → `[B, F, OUTPUT]`.
pub fn predicted_pose(net: &CompletionNet, input: Tensor<3>, base: Tensor<3>) -> Tensor<3> {
    base + net.forward(input)
}

/// One window's pose values `[frames * OUTPUT]` as a motion on `like`'s
/// skeleton and rate (root translation and every rotation replaced).
pub fn motion_from_pose(values: &[f32], like: &Motion) -> Motion {
    let mut m = like.clone();
    let frames = values.len() / OUTPUT;
    for f in 0..frames {
        let v = &values[f * OUTPUT..(f + 1) * OUTPUT];
        m.translations[f * JOINTS] = Vec3::new(v[0], v[1], v[2]);
        for j in 0..JOINTS {
            let s = &v[3 + 6 * j..3 + 6 * j + 6];
            let q = from_6d([s[0], s[1], s[2], s[3], s[4], s[5]]);
            m.rotations[f * JOINTS + j] = if q.is_finite() { q } else { Quat::IDENTITY };
        }
    }
    m
}
