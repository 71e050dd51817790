//! Fused kernels of the network's element-wise and row-wise operations on
//! the CPU backend (flex), each a burn backend extension with a hand-written
//! backward pass, so that autodiff records one node where burn's own
//! composition records many:
//!
//! * [`gelu`] — GELU, where flex calls libm's scalar `erff`/`expf`;
//! * [`layer_norm`] — LayerNorm over the last axis, which autodiff records as
//!   nine operations.
//!
//! Other backends (wgpu, cuda) take burn's own operations.

pub mod gelu;
pub mod layer_norm;

use burn::backend::flex::FlexTensor;
use burn::backend::DispatchDevice;
use burn::prelude::*;

/// Elements per parallel chunk (below it one thread does the whole tensor).
pub(crate) const CHUNK: usize = 1 << 15;

/// Whether `device` is flex's (with or without autodiff).
pub(crate) fn on_flex(device: &Device) -> bool {
    matches!(
        device.clone().inner().as_dispatch(),
        DispatchDevice::Flex(_)
    )
}

/// Contiguous `f32` copies of flex tensors, `None` if any is of another dtype.
pub(crate) fn contiguous_f32<const N: usize>(tensors: [&FlexTensor; N]) -> Option<[FlexTensor; N]> {
    let out = tensors.map(|t| t.to_contiguous());
    out.iter()
        .all(|t| t.as_slice::<f32>().is_some())
        .then_some(out)
}

/// The values of a tensor from [`contiguous_f32`].
pub(crate) fn values(t: &FlexTensor) -> &[f32] {
    t.as_slice::<f32>().expect("a contiguous f32 tensor")
}
