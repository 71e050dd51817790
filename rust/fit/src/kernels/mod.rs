//! The hot loop of stage 3: the frozen prior's forward and backward passes
//! written by hand on `f32` slices (gradients with respect to inputs only),
//! with every buffer allocated once per fit.
//!
//! * [`dense`] — a frozen linear layer.
//! * [`network`] — one step of the prior MLP and the SIREN decoder.
//! * [`sine`] — the decoder's sine activation, eight channels at a time.
//! * [`batch`] — every step of a clip at once, when the states are free (collocation).
//! * [`unroll`] — the rollout over a clip, world positions, and its backward pass.

pub mod batch;
pub mod dense;
pub mod network;
pub mod sine;
pub mod unroll;

pub use network::FrozenPrior;
pub use unroll::{Gradients, Unroll};
