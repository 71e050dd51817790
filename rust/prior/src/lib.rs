//! The phase-conditioned motion prior of PhaseMP (seed section C.2, after
//! HuMoR): a conditional VAE over the per-frame state `x_t`, with the PAE's
//! phase `P_t` as condition and a SIREN decoder.
//!
//! * [`state`] — the state layout `x_t` (257 values), [`state::encode`] and
//!   [`state::decode`] between motions and states; contact labels.
//! * [`config`] — [`PriorConfig`] (builds the module; `phase_features = 0` is
//!   the no-phase ablation) and [`TrainingConfig`].
//! * [`model`] — prior `p(z_t | x_{t−1}, P_t)`, encoder `q(z_t | x_{t−1}, x_t, P_t)`,
//!   SIREN decoder; the KL and contact losses.
//! * [`stats`] — normalisation statistics saved beside the weights.
//! * [`data`] — training data from clips (the seed's data processing).
//! * [`driver`] — end-to-end training from a data folder (`phasemp train prior`).
//! * [`training`] — scheduled sampling, KL annealing, checkpoints, resume.
//! * [`store`] — weights (burnpack) and metadata (JSON) on disk.
//! * [`embedded`] — the shipped models (phase and no-phase).
//! * [`rollout`] — [`PriorModel`]: sampling, reconstruction, posterior latents.
//! * [`strip`] — a picture strip of a motion (PNG).
//! * [`synthetic`] — synthetic canonical motions for tests.
//!
//! The backend is a build feature, as in `phasemp-pae`: `flex` (default),
//! `wgpu`, `cuda`.

pub mod config;
pub mod data;
pub mod driver;
pub mod embedded;
pub mod error;
pub mod model;
pub mod rollout;
pub mod state;
pub mod stats;
pub mod store;
pub mod strip;
pub mod synthetic;
pub mod training;

pub use config::{PriorConfig, TrainingConfig, PHASE_FEATURES};
pub use error::{PriorError, Result};
pub use model::Prior;
pub use rollout::{advancing_track, track_features, PriorModel, Rollout};
pub use state::{decode, encode, Placement, States, STATE_DIM};
pub use stats::NormStats;
pub use training::{train, EpochReport, EvalStats, Progress, TrainingReport};
