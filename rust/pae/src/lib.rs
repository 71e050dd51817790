//! The periodic autoencoder (PAE) of PhaseMP: the phase of real motion
//! (seed sections B, C.1 and D.2; DeepPhase, SIGGRAPH 2022).
//!
//! * [`config`] — [`PaeConfig`] (builds the module), [`TrainingConfig`],
//!   [`NormStats`]; why the window and the unpadded encoder.
//! * [`features`] — the input: joint velocities in the heading frame; padding.
//! * [`dft`] — the FFT layer as a fixed DFT matrix product.
//! * [`model`] — the module: encoder, DFT, phase shift, decoder.
//! * [`data`] — training windows from clips.
//! * [`training`] — [`train`]: AdamW, validation, checkpoints, resume.
//! * [`store`] — weights (burnpack) and metadata (JSON) on disk.
//! * [`card`] — [`ModelCard`], the `model_card.json` beside trained weights.
//! * [`groups`] — content groups of clips ([`select_group`]) for the phase table.
//! * [`extract`] — [`PhaseModel`]: per-frame `(s, f, A, b)` of whole motions.
//! * [`track`] — [`PhaseTrack`], the per-frame phase of a motion.
//! * [`smoothing`] — Eq. 10 and the stage-2 smoothing [`smooth_phase`].
//! * [`embedded`] — the shipped default model.
//! * [`style`] — k-NN style classification from phase features.
//! * [`pca`], [`plots`] — the seed's Figures 1–3 as PNG.
//! * [`synthetic`] — a Bandai-like skeleton and synthetic walks (tests, benchmarks).
//!
//! Training from the command line: `phasemp train pae` (crate `phasemp-cli`).
//!
//! The backend is a build feature: `flex` (default, pure-Rust CPU), `wgpu` or
//! `cuda` for training at scale.

pub mod card;
pub mod config;
pub mod data;
pub mod dft;
pub mod embedded;
pub mod error;
pub mod extract;
pub mod features;
pub mod groups;
pub mod model;
pub mod pca;
pub mod plots;
pub mod smoothing;
pub mod store;
pub mod style;
pub mod synthetic;
pub mod track;
pub mod training;

pub use card::ModelCard;
pub use config::{NormStats, PaeConfig, TrainingConfig};
pub use error::{PaeError, Result};
pub use extract::{default_device, extract_phase, PhaseModel};
pub use groups::{select_group, Group};
pub use model::Pae;
pub use smoothing::{advance_phase, smooth_phase, SMOOTH_BLEND, SMOOTH_PASSES};
pub use track::{ChannelPhase, PhaseTrack};
pub use training::{train, train_for, EpochReport, EvalStats, Progress, TrainingReport};
