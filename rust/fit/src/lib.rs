//! PhaseMP's test-time optimisation (seed section D): three stages that fit
//! motion to what is observed through the phase-conditioned prior.
//!
//! * [`kernels`] — hand-written forward/backward passes over the frozen prior
//!   (the hot loop), checked against burn's autodiff in `tests/parity.rs`.
//! * [`energy`] — the energies of Eq. 1 and their gradients.
//! * [`optim`] — the optimisers: Adam, and L-BFGS with a strong-Wolfe line
//!   search (HuMoR's stage 3), for shooting.
//! * [`stage1`] — alignment to positions or keypoints plus smoothness, no prior (the `stage1` baseline).
//! * [`stage2`] — phase (PAE + Eq. 10 smoothing) and latents (encoder) of the stage-1 motion.
//! * [`stage3`] — the clip-by-clip optimisation with the seed's schedule, in
//!   two formulations: shooting (the seed's) and collocation (every state
//!   free, the default).
//! * [`learned`] — the learned fit: the completion network alone (fast) or
//!   as the start of stages 2 and 3, the lowest energy kept (quality).
//! * [`tasks`] — one function per task (in-betweening with exact keys, denoising, fitting to 3D positions or 2D keypoints).
//! * [`method`] — the fit as `phasemp` / `nophase` methods of the benchmark harness.
//! * [`formats`] — the JSON files of 3D positions and 2D keypoints (COCO-17 too).
//! * [`models`] — the networks a fit needs; [`control`] — cancel and progress.
//! * [`batch`] — one take of a library, BVH file in, BVH file out (`phasemp batch`).
//!
//! All motions are on the canonical skeleton at the prior's frame rate (30 fps).

pub mod batch;
pub mod completion_method;
pub mod control;
pub mod energy;
pub mod error;
pub mod formats;
pub mod kernels;
pub mod learned;
pub mod method;
pub mod models;
pub mod optim;
pub mod stage1;
pub mod stage2;
pub mod stage3;
pub mod tasks;

pub use control::{CancelToken, Control};
pub use error::{FitError, Result};
pub use models::Models;
pub use tasks::{denoise, inbetween, DenoiseConfig, FitOutput, InbetweenConfig};
