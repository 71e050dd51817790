//! The networks a fit needs: the prior (for stage 2's encoder and its
//! statistics), its frozen copy for the kernels, the PAE when the prior
//! reads phase, and the completion network of the learned fit.

use std::path::Path;

use phasemp_pae::PhaseModel;
use phasemp_prior::embedded::Shipped;
use phasemp_prior::rollout::PriorModel;

use crate::error::Result;
use crate::kernels::FrozenPrior;
use crate::learned::Network;

pub struct Models {
    pub prior: PriorModel,
    pub net: FrozenPrior,
    /// `None` for the no-phase prior.
    pub pae: Option<PhaseModel>,
    /// The completion network ([`crate::learned`]): the embedded one unless
    /// [`Models::with_network`] gave another.
    pub network: Network,
}

impl Models {
    pub fn new(prior: PriorModel, pae: Option<PhaseModel>) -> Result<Models> {
        let pae = if prior.config().uses_phase() {
            Some(match pae {
                Some(p) => p,
                None => phasemp_pae::embedded::default_model()?,
            })
        } else {
            None
        };
        Ok(Models {
            net: FrozenPrior::new(&prior),
            prior,
            pae,
            network: Network::embedded()?,
        })
    }

    /// These models with `network` as the learned fit's completion network.
    pub fn with_network(mut self, network: Network) -> Models {
        self.network = network;
        self
    }

    /// A shipped prior (`phase` or `nophase`) with the embedded PAE.
    pub fn embedded(which: Shipped) -> Result<Models> {
        Models::new(which.load()?, None)
    }

    /// A prior saved by `phasemp train prior` (`DIR/prior.bpk`, `DIR/prior.json`).
    pub fn load(dir: &Path, pae: Option<PhaseModel>) -> Result<Models> {
        Models::new(PriorModel::load(dir)?, pae)
    }

    pub fn uses_phase(&self) -> bool {
        self.prior.config().uses_phase()
    }
}
