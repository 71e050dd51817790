//! Shooting's view (`--shooting`): L-BFGS on `x_0` and the latents
//! reproducing every frame of the capture and of the curve; the observation
//! energy left and the nats per frame of the latents found.

use phasemp_fit::control::Control;
use phasemp_fit::energy::Weights;
use phasemp_fit::models::Models;
use phasemp_fit::stage2;
use phasemp_fit::stage3::{self, Formulation, Optimiser, Stage3Config};
use phasemp_fit::tasks::full_poses;
use phasemp_motion::dataset::Clip;

use crate::windows::keyed_windows;

/// Shooting's view: L-BFGS on `x_0` and the latents (exact gradients) to
/// reproduce every frame of `motion` (positions and rotations, nothing
/// else scored but the prior at `prior` per nat); returns the observation
/// energy (cm² over the window) and the prior's nats per frame of the
/// latents found.
fn shooting_fit(
    models: &Models,
    motion: &phasemp_motion::Motion,
    evaluations: usize,
    prior: f32,
) -> Result<(f64, f64), Box<dyn std::error::Error>> {
    let init = stage2::initialise(&models.prior, models.pae.as_ref(), motion)?;
    let obs = full_poses(motion, &vec![1.0; motion.frames()])?;
    let mut cfg = Stage3Config::with_weights(Weights {
        obs: 1.0,
        rotation: 10.0,
        prior,
        smooth: 0.0,
        contact: 0.0,
        phase: 0.0,
        ground: 0.0,
        keypoints: 0.0,
    });
    cfg.formulation = Formulation::Shooting;
    cfg.optimiser = Optimiser::Lbfgs { evaluations };
    cfg.through_network = 1.0;
    cfg.phase_rate = 0.0;
    cfg.schedule.clip_frames = motion.frames() - 1;
    let r = stage3::run(
        &models.net,
        models.prior.stats(),
        &init,
        &obs,
        &cfg,
        &mut Control::none(),
    )?;
    let best = r.clips[0].best;
    let steps = (motion.frames() - 1) as f64;
    Ok((best.obs, best.prior / prior as f64 / steps))
}

/// `--shooting N --shooting-windows W`: shooting with `evaluations` L-BFGS
/// evaluations on the first `windows` windows, the capture against the
/// curve.
pub fn capture_against_curve(
    models: &Models,
    clips: &[Clip],
    span: usize,
    evaluations: usize,
    windows: usize,
) -> Result<(), Box<dyn std::error::Error>> {
    let (mut m, mut lower) = (0usize, 0usize);
    let (mut o_t, mut o_i, mut p_t, mut p_i) = (0.0, 0.0, 0.0, 0.0);
    for kw in keyed_windows(clips, span, windows)? {
        let (window, curve) = (&kw.capture, &kw.curve);
        let (ot, pt) = shooting_fit(models, window, evaluations, 1e-3)?;
        let (oi, pi) = shooting_fit(models, curve, evaluations, 1e-3)?;
        o_t += ot;
        o_i += oi;
        p_t += pt;
        p_i += pi;
        lower += usize::from(pt < pi);
        m += 1;
    }
    let q = m.max(1) as f64;
    println!("shooting, L-BFGS {evaluations} evaluations, every frame observed, prior 1e-3/nat, {m} windows:");
    println!(
        "  capture: observation energy {:.1} cm2 per window, prior {:.2} nats/frame",
        o_t / q,
        p_t / q
    );
    println!(
        "  interp:  observation energy {:.1} cm2 per window, prior {:.2} nats/frame",
        o_i / q,
        p_i / q
    );
    println!("  the capture's latents score lower in {lower} of {m} windows");
    Ok(())
}
