//! The oracle studies: stage 3 of in-betweening from the curve against stage
//! 3 from the capture (`--oracle-start`), and with stage 2's phase against
//! the capture's (`--oracle-phase`).

use phasemp_fit::models::Models;
use phasemp_fit::tasks::InbetweenConfig;
use phasemp_motion::dataset::Clip;

use crate::stage3_fits::{fit_phased, fit_scored};
use crate::windows::{joint_mm, keyed_windows};

/// `--oracle-start M`: on the first `m` windows, stage 3 started from the
/// curve and, as an oracle, from the capture; prints how far each result
/// lies from the capture and which has the lower energy.
pub fn start_from_capture(
    models: &Models,
    clips: &[Clip],
    span: usize,
    m: usize,
) -> Result<(), Box<dyn std::error::Error>> {
    let cfg = InbetweenConfig::default();
    let (mut e_curve, mut e_from_curve, mut e_from_capture, mut done) = (0.0, 0.0, 0.0, 0usize);
    let (mut e_lower, mut capture_lower) = (0.0, 0usize);
    for kw in keyed_windows(clips, span, m)? {
        let (window, curve, obs) = (&kw.capture, &kw.curve, &kw.keys);
        e_curve += joint_mm(&curve.global_positions(), &window.global_positions());
        let from_curve = fit_scored(models, window, curve, obs, &cfg)?;
        let from_capture = fit_scored(models, window, window, obs, &cfg)?;
        e_from_curve += from_curve.1;
        e_from_capture += from_capture.1;
        let capture_wins = from_capture.0 < from_curve.0;
        capture_lower += usize::from(capture_wins);
        e_lower += if capture_wins {
            from_capture.1
        } else {
            from_curve.1
        };
        done += 1;
    }
    let q = done.max(1) as f64;
    println!("stage 3 of in-betweening (keys at both ends), {done} windows, mean joint distance from the capture (mm):");
    println!(
        "  the curve itself {:.2}; stage 3 from the curve {:.2}; stage 3 from the capture {:.2}",
        e_curve / q,
        e_from_curve / q,
        e_from_capture / q
    );
    println!("  the lower-energy of the two results {:.2} (the one from the capture in {capture_lower} windows)", e_lower / q);
    Ok(())
}

/// `--oracle-phase M`: on the first `m` windows, stage 3 from the curve with
/// stage 2's phase and, as an oracle, with the capture's; prints mm from the
/// capture.
pub fn capture_phase(
    models: &Models,
    clips: &[Clip],
    span: usize,
    m: usize,
) -> Result<(), Box<dyn std::error::Error>> {
    let cfg = InbetweenConfig::default();
    let (mut curve_phase, mut true_phase, mut done) = (0.0, 0.0, 0usize);
    for kw in keyed_windows(clips, span, m)? {
        let (window, curve, obs) = (&kw.capture, &kw.curve, &kw.keys);
        curve_phase += fit_phased(models, window, curve, None, obs, &cfg)?.1;
        true_phase += fit_phased(models, window, curve, Some(window), obs, &cfg)?.1;
        done += 1;
    }
    let q = done.max(1) as f64;
    println!("stage 3 of in-betweening from the curve, {done} windows, mm from the capture:");
    println!(
        "  with the curve's phase (stage 2) {:.2}; with the capture's phase (an oracle) {:.2}",
        curve_phase / q,
        true_phase / q
    );
    Ok(())
}
