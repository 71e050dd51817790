//! The learned fit: the completion network's answer, alone or as the start of
//! PhaseMP's stages 2 and 3 with the energy choosing among starts.
//!
//! * [`Mode::Fast`] — the completion network alone ([`network::Network`]):
//!   one pass, planted feet, keys exact, refined towards observed positions.
//! * [`Mode::Quality`] — [`quality`]: stages 2 and 3 from each candidate start
//!   (the network's answer, the classical start the seed's fit uses), the
//!   result of lowest energy kept; which start won is reported.
//!
//! All motions are on the canonical skeleton at the prior's frame rate (30 fps).

pub mod network;
pub mod quality;

use std::fmt;
use std::str::FromStr;

use crate::error::FitError;

pub use network::{Network, NetworkConfig};
pub use quality::{denoise, fit_observed, inbetween, Candidate};

/// How much work a learned fit does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Mode {
    /// The completion network alone: interactive.
    #[default]
    Fast,
    /// The network's answer and the classical start, each refined by stage 3,
    /// the lower-energy result kept.
    Quality,
}

impl Mode {
    pub fn name(self) -> &'static str {
        match self {
            Mode::Fast => "fast",
            Mode::Quality => "quality",
        }
    }
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Mode {
    type Err = FitError;

    fn from_str(s: &str) -> Result<Mode, FitError> {
        match s {
            "fast" => Ok(Mode::Fast),
            "quality" => Ok(Mode::Quality),
            other => Err(FitError::Input(format!(
                "unknown mode '{other}': 'fast' (the network alone) or 'quality' (network, candidates and stage 3)"
            ))),
        }
    }
}

/// Where a fit started.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Start {
    /// The completion network's answer.
    Network,
    /// The classical start of the seed's fit (the key curve, the low-passed
    /// noisy input, stage 1's fit to the observations).
    Classical,
}

impl Start {
    pub fn name(self) -> &'static str {
        match self {
            Start::Network => "network",
            Start::Classical => "classical",
        }
    }
}
