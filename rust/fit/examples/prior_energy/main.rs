//! Does the prior prefer the captured motion to the curve stage 3 starts
//! from? A diagnostic for the issue "Stage 3 that lets the prior decide".
//!
//! For windows of `--span` + 1 frames of the val clips (canonical skeleton,
//! 30 fps, one every `--span` frames), the captured motion and its `interp`
//! curve (root LERP, rotation SLERP between the window's end frames: stage 1
//! of keys K = span) are scored by a prior (`--model DIR`, default the
//! shipped phase prior) the way collocation sees a motion, with the
//! encoder's latents `z_t = μ_q(x_{t−1}, x_t, P_t)` and the phase the fit
//! reads (stage 2's, of the curve):
//! * the prior term `−log p(z_t | x_{t−1}, P_t)` (nats per frame, without
//!   the constant `½·log 2π` per dimension), and its `½·log σ²_p` part;
//! * the decoder's one-step residual `|x̂_t − x_t|²` (normalised state units
//!   per frame) at those latents;
//! * foot skating with contacts read from the toes' height (cm² per frame);
//! * every term of the in-betweening energy (the fit's weights and
//!   collocation's dynamics weight, keys at both ends), and in how many
//!   windows the capture's total is the lower one at the prior weight ×1,
//!   ×100 and ×20,000 (the last is HuMoR's scale, see the fit's energies);
//! * with `--shooting N`: shooting's view on the first `--shooting-windows`
//!   windows: L-BFGS (`N` evaluations, exact gradient) on `x_0` and the
//!   latents reproducing every frame of each motion, prior 1e-3 per nat; the
//!   observation energy left (cm²) and the nats per frame of the latents found;
//! * with `--oracle-start M`: on the first `M` windows, stage 3 of
//!   in-betweening (the fit's config, keys at both ends) started from the
//!   curve and, as an oracle, from the capture; how far each result lies from
//!   the capture (mean joint distance, mm), and the lower-energy of the two;
//! * with `--oracle-phase M`: stage 3 from the curve with stage 2's phase
//!   and, as an oracle, with the capture's phase: mm from the capture;
//! * with `--prior-starts M [--samples 4] [--temperature 0.5]`: stage 3 also
//!   from the prior's own rollouts from the curve's first frame (its mean,
//!   then samples), keeping the lowest-energy result: how far that and the
//!   closest of the results lie from the capture. With `--warp` each
//!   rollout is first warped to pass through both keys
//!   (`phasemp_motion::keyed::warp_to_keys`). With `--capture-phase` the rollouts read the
//!   capture's phase, with `--capture-state` they start from the capture's
//!   first state (its velocities: what a transition's context gives). With `--with-capture`: in
//!   how many windows stage 3 from the capture (an oracle) ends lower still.
//!
//! The goal prior's parts (`--goal-model DIR`, `--goal-fit M`: a prior
//! trained with `phasemp train prior --goal-every`, an experiment that was
//! not shipped) left with that option; they are in git history at commit
//! 655e497 (`rust/fit/examples/prior_energy.rs`), their figures in
//! `rust/prior/README.md` and `docs/fit.md`.
//!
//! ```text
//! cargo run --release -p phasemp-fit --example prior_energy -- \
//!     [--span 30] [--windows 200] [--model DIR] [--data ../shared/data/bandai] \
//!     [--shooting 200 --shooting-windows 100] [--oracle-start 100] [--oracle-phase 100] [--prior-starts 100 [--warp] [--capture-phase] [--capture-state] [--with-capture]]
//! ```
//!
//! The parts: `windows` (the keyed val windows), `scoring` (a prior's view
//! on one motion), `stage3_fits` (stage 3 from a start, scored), and the
//! studies `oracles`, `rollout_starts`, `shooting`; here the arguments and
//! the capture-against-curve summary.

mod oracles;
mod rollout_starts;
mod scoring;
mod shooting;
mod stage3_fits;
mod windows;

use std::path::PathBuf;

use phasemp_fit::energy::Terms;
use phasemp_fit::models::Models;
use phasemp_fit::tasks::InbetweenConfig;
use phasemp_motion::dataset::{load_clips, LoadOptions};
use phasemp_prior::embedded::Shipped;

use rollout_starts::StartOptions;
use scoring::{add, height_skating, score, total_at};
use windows::keyed_windows;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let get = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let span: usize = get("--span").map(|v| v.parse()).transpose()?.unwrap_or(30);
    let limit: usize = get("--windows")
        .map(|v| v.parse())
        .transpose()?
        .unwrap_or(200);
    let data = PathBuf::from(get("--data").unwrap_or_else(|| "../shared/data/bandai".into()));
    let models = match get("--model") {
        Some(dir) => Models::load(&PathBuf::from(dir), None)?,
        None => Models::embedded(Shipped::Phase)?,
    };
    let clips = load_clips(&data, &data.join("val.txt"), &LoadOptions::default())?;
    let (mut n, mut wins) = (0usize, 0usize);
    let (mut nll_true, mut nll_interp, mut res_true, mut res_interp) = (0.0, 0.0, 0.0, 0.0);
    let mut nll_true_own = 0.0;
    let (mut skate_true, mut skate_interp, mut skate_wins) = (0.0, 0.0, 0usize);
    let (mut lv_true, mut lv_interp) = (0.0, 0.0);
    let cfg = InbetweenConfig::default();
    let (mut terms_true, mut terms_interp) = (Terms::default(), Terms::default());
    let scales = [1.0, 100.0, 20000.0];
    let mut wins_at = [0usize; 3];
    let mut wins_unsmoothed = 0usize;
    for kw in keyed_windows(&clips, span, limit)? {
        let (window, curve, obs) = (&kw.capture, &kw.curve, &kw.keys);
        let t = score(&models, window, curve, obs, &cfg)?;
        let own = score(&models, window, window, obs, &cfg)?;
        let i = score(&models, curve, curve, obs, &cfg)?;
        add(&mut terms_true, &t.terms);
        add(&mut terms_interp, &i.terms);
        for (s, w) in scales.iter().zip(wins_at.iter_mut()) {
            *w += usize::from(total_at(&t.terms, *s) < total_at(&i.terms, *s));
        }
        wins_unsmoothed +=
            usize::from(t.terms.total() - t.terms.smooth < i.terms.total() - i.terms.smooth);
        nll_true += t.nll;
        lv_true += t.log_var;
        lv_interp += i.log_var;
        nll_true_own += own.nll;
        nll_interp += i.nll;
        res_true += t.residual;
        res_interp += i.residual;
        wins += usize::from(t.nll < i.nll);
        let (hs_t, hs_i) = (height_skating(window), height_skating(curve));
        skate_true += hs_t;
        skate_interp += hs_i;
        skate_wins += usize::from(hs_t < hs_i);
        n += 1;
    }
    let k = n.max(1) as f64;
    if let Some(m) = get("--oracle-start")
        .map(|v| v.parse::<usize>())
        .transpose()?
    {
        oracles::start_from_capture(&models, &clips, span, m)?;
    }
    if let Some(m) = get("--oracle-phase")
        .map(|v| v.parse::<usize>())
        .transpose()?
    {
        oracles::capture_phase(&models, &clips, span, m)?;
    }
    if let Some(m) = get("--prior-starts")
        .map(|v| v.parse::<usize>())
        .transpose()?
    {
        let samples: usize = get("--samples")
            .map(|v| v.parse())
            .transpose()?
            .unwrap_or(4);
        let temperature: f32 = get("--temperature")
            .map(|v| v.parse())
            .transpose()?
            .unwrap_or(0.5);
        let options = StartOptions {
            samples,
            temperature,
            warp: args.iter().any(|a| a == "--warp"),
            oracle_too: args.iter().any(|a| a == "--with-capture"),
            phase_source: args.iter().any(|a| a == "--capture-phase"),
            state_source: args.iter().any(|a| a == "--capture-state"),
        };
        rollout_starts::stage3_from_rollouts(&models, &clips, span, m, &options)?;
    }
    if let Some(evaluations) = get("--shooting").map(|v| v.parse::<usize>()).transpose()? {
        let shoot_windows: usize = get("--shooting-windows")
            .map(|v| v.parse())
            .transpose()?
            .unwrap_or(20);
        shooting::capture_against_curve(&models, &clips, span, evaluations, shoot_windows)?;
    }
    println!(
        "{n} windows of {} frames (val), prior {}",
        span + 1,
        if models.uses_phase() {
            "phase"
        } else {
            "nophase"
        }
    );
    println!("                      prior nats/frame   one-step residual/frame");
    println!(
        "capture (curve phase)    {:10.2}         {:10.4}",
        nll_true / k,
        res_true / k
    );
    println!("capture (own phase)      {:10.2}", nll_true_own / k);
    println!(
        "interp curve             {:10.2}         {:10.4}",
        nll_interp / k,
        res_interp / k
    );
    println!("capture scores lower in {wins} of {n} windows");
    println!(
        "of which ½·log σ²_p: capture {:.2}, interp {:.2} nats/frame",
        lv_true / k,
        lv_interp / k
    );
    println!(
        "height-contact foot skating, cm²/frame: capture {:.2}, interp {:.2}; capture lower in {skate_wins} of {n}",
        skate_true / k,
        skate_interp / k
    );
    println!("in-betweening energy (fit's weights, per window): term  capture  interp");
    let rows = [
        ("obs", terms_true.obs, terms_interp.obs),
        ("rotation", terms_true.rotation, terms_interp.rotation),
        ("prior", terms_true.prior, terms_interp.prior),
        ("smooth", terms_true.smooth, terms_interp.smooth),
        ("contact", terms_true.contact, terms_interp.contact),
        ("ground", terms_true.ground, terms_interp.ground),
        ("phase", terms_true.phase, terms_interp.phase),
        ("dynamics", terms_true.dynamics, terms_interp.dynamics),
    ];
    for (name, a, b) in rows {
        println!("  {name:10} {:12.3} {:12.3}", a / k, b / k);
    }
    for (s, w) in scales.iter().zip(wins_at) {
        println!("prior weight x{s}: the capture's total energy is lower in {w} of {n} windows");
    }
    println!(
        "without the smoothness term (HuMoR's stage 3): lower in {wins_unsmoothed} of {n} windows"
    );
    Ok(())
}
