//! Stage 3 of in-betweening from a given start (and, optionally, another
//! motion's phase), scored: the result's total energy and how far it lies
//! from the capture.

use phasemp_fit::control::Control;
use phasemp_fit::energy::Observations;
use phasemp_fit::models::Models;
use phasemp_fit::stage2;
use phasemp_fit::stage3::{self, Stage3Config};
use phasemp_fit::tasks::InbetweenConfig;

use crate::windows::joint_mm;

/// Stage 3 of in-betweening (the fit's config) on a window with keys at both
/// ends, started from `start`'s stage 2: the total energy of the result and
/// the mean joint distance (mm) of the positions it scored from the capture's.
pub fn fit_scored(
    models: &Models,
    window: &phasemp_motion::Motion,
    start: &phasemp_motion::Motion,
    obs: &Observations,
    cfg: &InbetweenConfig,
) -> Result<(f64, f64), Box<dyn std::error::Error>> {
    fit_phased(models, window, start, None, obs, cfg)
}

/// [`fit_scored`], with the phase (stage 2's track and features) taken from
/// `phase_of` instead of `start` when given.
pub fn fit_phased(
    models: &Models,
    window: &phasemp_motion::Motion,
    start: &phasemp_motion::Motion,
    phase_of: Option<&phasemp_motion::Motion>,
    obs: &Observations,
    cfg: &InbetweenConfig,
) -> Result<(f64, f64), Box<dyn std::error::Error>> {
    let mut init = stage2::initialise(&models.prior, models.pae.as_ref(), start)?;
    if let Some(m) = phase_of {
        let other = stage2::initialise(&models.prior, models.pae.as_ref(), m)?;
        init.track = other.track;
        init.phase = other.phase;
    }
    stage3_scored(models, &init, obs, &cfg.stage3, window)
}

/// Stage 3 from `init`: its total energy and how far (mm) its motion lies
/// from `window`.
fn stage3_scored(
    models: &Models,
    init: &stage2::Initialisation,
    obs: &Observations,
    cfg: &Stage3Config,
    window: &phasemp_motion::Motion,
) -> Result<(f64, f64), Box<dyn std::error::Error>> {
    let r = stage3::run(
        &models.net,
        models.prior.stats(),
        init,
        obs,
        cfg,
        &mut Control::none(),
    )?;
    let energy: f64 = r.clips.iter().map(|c| c.best.total()).sum();
    Ok((energy, joint_mm(&r.world, &window.global_positions())))
}
