//! The completion network: one model, told what is observed of a window of
//! motion (keys, transition context and target, visible joints, noisy
//! frames), that predicts every frame — root trajectory and every local
//! rotation, positions by FK — as a residual over the classical fill of the
//! window. Keys come back exactly (motion warping through them).
//!
//! * [`observed`] — [`Observed`]: a window and its masks; input checks.
//! * [`fill`] — the classical fill (SLERP/LERP through what is observed).
//! * [`features`] — the heading frame, the network's per-frame input and output layout.
//! * [`config`] — [`CompletionConfig`] (builds the module), [`TrainingConfig`].
//! * [`model`] — the network: residual dilated temporal blocks.
//! * [`fk`] — forward kinematics and 6D rotations on tensors.
//! * [`masks`] — observations drawn from every task family, noise.
//! * [`contact`] — planted feet held still (two-bone IK), keys untouched.
//! * [`matching`] — database matching: the nearest library window, warped to the keys.
//! * [`augment`] — new ways of carrying the body and swinging it, for styles the data lacks.
//! * [`data`] — clips, random windows (time warp, mirroring), batches.
//! * [`stats`] — input normalisation.
//! * [`validation`] — the val figures per part (dataset-1, dataset-2) and task.
//! * [`training`] — [`train`]: AdamW, checkpoints, resume, best by the unseen style.
//! * [`store`] — weights (burnpack) and metadata (JSON).
//! * [`predict`] — residual plus fill, back to motions.
//! * [`infer`] — [`Completer`]: complete windows and whole motions.
//! * [`mirror_average`] — a completion averaged with its mirror image's.
//! * [`embedded`] — the shipped model.
//! * [`driver`] — `phasemp train completion` end to end.
//!
//! The backend is a build feature, as in `phasemp-pae`: `flex` (default), `wgpu`, `cuda`.

pub mod augment;
pub mod confidence;
pub mod config;
pub mod contact;
pub mod curves;
pub mod data;
pub mod driver;
pub mod embedded;
pub mod ensemble;
pub mod error;
pub mod features;
pub mod fill;
pub mod fk;
pub mod ik;
pub mod infer;
#[cfg(feature = "flex")]
pub mod kernels;
pub mod masks;
pub mod matching;
pub mod mirror_average;
pub mod model;
pub mod observed;
pub mod predict;
pub mod stats;
pub mod store;
pub mod training;
pub mod validation;

pub use config::{CompletionConfig, TrainingConfig, PHASE_FEATURES};
pub use error::{CompletionError, Result};
pub use infer::Completer;
pub use model::CompletionNet;
pub use observed::{Observed, JOINTS};
pub use training::{train, EpochReport, Progress, TrainingReport};
