//! Stage 3 (seed D.3, D.5): the energies of Eq. 1 ([`crate::energy`])
//! minimised over the motion, clip by clip, through the frozen prior.
//!
//! * [`config`] — the schedule, weights and step sizes, and which
//!   formulation and optimiser run;
//! * [`clips`] — the clips a motion is fitted in and what stage 3 gives back;
//! * [`shooting`] — the seed's formulation: `x_0` and the latents through the
//!   whole rollout (Adam, or L-BFGS from [`crate::optim::lbfgs`]);
//! * [`collocation`] — every frame's state free, the prior's one-step
//!   prediction as a penalty (the default).
//!
//! The formulations import the shared parts, never each other or this module.

pub mod clips;
pub mod collocation;
pub mod config;
pub mod shooting;

pub use clips::{clip_spans, ClipReport, Stage3Result};
pub use config::{Formulation, Optimiser, Schedule, Stage3Config};

use phasemp_prior::stats::NormStats;

use crate::control::Control;
use crate::energy::Observations;
use crate::error::Result;
use crate::kernels::FrozenPrior;
use crate::stage2::Initialisation;

/// Runs stage 3 over the whole motion of `init` with the formulation `cfg`
/// names; `obs` covers the same frames.
pub fn run(
    net: &FrozenPrior,
    stats: &NormStats,
    init: &Initialisation,
    obs: &Observations,
    cfg: &Stage3Config,
    control: &mut Control,
) -> Result<Stage3Result> {
    match cfg.formulation {
        Formulation::Shooting => shooting::run(net, stats, init, obs, cfg, control),
        Formulation::Collocation { dynamics } => {
            collocation::run(net, stats, init, obs, cfg, dynamics, control)
        }
    }
}
