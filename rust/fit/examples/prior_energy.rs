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

use std::path::PathBuf;

use phasemp_eval::baselines::interp::interp_motion;
use phasemp_fit::control::Control;
use phasemp_fit::energy::Weights;
use phasemp_fit::energy::{evaluate, Observations, Terms};
use phasemp_fit::kernels::Unroll;
use phasemp_fit::models::Models;
use phasemp_fit::stage2;
use phasemp_fit::stage3::collocation::dynamics_term;
use phasemp_fit::stage3::{self, Formulation, Optimiser, Stage3Config};
use phasemp_fit::tasks::{full_poses, InbetweenConfig};
use phasemp_motion::dataset::{load_clips, LoadOptions};
use phasemp_motion::retarget;
use phasemp_prior::embedded::Shipped;

struct Score {
    nll: f64,
    /// The part of `nll` from `½·log σ²_p` alone.
    log_var: f64,
    residual: f64,
    /// The in-betweening energy's terms (the fit's weights, collocation's dynamics weight).
    terms: Terms,
}

fn score(
    models: &Models,
    motion: &phasemp_motion::Motion,
    phase_from: &phasemp_motion::Motion,
    obs: &Observations,
    cfg: &InbetweenConfig,
) -> Result<Score, Box<dyn std::error::Error>> {
    let init = stage2::initialise(&models.prior, models.pae.as_ref(), motion)?;
    let phase_init = stage2::initialise(&models.prior, models.pae.as_ref(), phase_from)?;
    let phase = phase_init.phase;
    // Latents of this motion under the phase the fit reads.
    let raw_phase: Vec<f32> = match &phase_init.track {
        Some(track) => (0..init.states.frames())
            .flat_map(|t| track.network_features(t))
            .collect(),
        None => Vec::new(),
    };
    let z = models.prior.posterior_latents(&init.states, &raw_phase)?;
    let stats = models.prior.stats();
    let mut x = init.states.values.clone();
    let sd = models.net.state_dim();
    for f in x.chunks_mut(sd) {
        stats.normalise_state(f);
    }
    let steps = init.states.frames() - 1;
    let mut u = Unroll::new(&models.net, steps);
    u.forward_free(
        &models.net,
        stats,
        &x,
        &z,
        &phase,
        init.start,
        init.states.fps,
    );
    let l = models.net.latent();
    let (mut nll, mut residual, mut log_var) = (0.0f64, 0.0f64, 0.0f64);
    for t in 1..=steps {
        let (mu, lv) = u.prior(t);
        for k in 0..l {
            let d = (z[(t - 1) * l + k] - mu[k]) as f64;
            nll += 0.5 * (d * d / (lv[k] as f64).exp() + lv[k] as f64);
            log_var += 0.5 * lv[k] as f64;
        }
        let pred = u.predicted(t);
        residual += pred
            .iter()
            .zip(&x[t * sd..(t + 1) * sd])
            .map(|(a, b)| ((a - b) as f64).powi(2))
            .sum::<f64>();
    }
    let mut g = u.gradients(&models.net);
    let mut terms = evaluate(
        &u,
        &models.net,
        stats,
        obs,
        0,
        &z,
        &phase,
        &phase,
        &cfg.stage3.weights,
        &mut g,
    );
    if let Formulation::Collocation { dynamics } = cfg.stage3.formulation {
        dynamics_term(&u, sd, dynamics, &mut terms, &mut g);
    }
    Ok(Score {
        terms,
        nll: nll / steps as f64,
        log_var: log_var / steps as f64,
        residual: residual / steps as f64,
    })
}

fn add(a: &mut Terms, b: &Terms) {
    a.obs += b.obs;
    a.rotation += b.rotation;
    a.prior += b.prior;
    a.smooth += b.smooth;
    a.contact += b.contact;
    a.ground += b.ground;
    a.phase += b.phase;
    a.keypoints += b.keypoints;
    a.dynamics += b.dynamics;
}

fn total_at(t: &Terms, prior_scale: f64) -> f64 {
    t.total() + (prior_scale - 1.0) * t.prior
}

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

/// Foot skating with contacts read from the toes' height: `Σ_t Σ_toes
/// w(h)·|v_xz|²` (cm² per frame) with `w = 1` at the planted height, falling
/// linearly to 0 four cm above it.
fn height_skating(motion: &phasemp_motion::Motion) -> f64 {
    use phasemp_motion::retarget::canonical;
    use phasemp_prior::state::{CONTACT_JOINTS, PLANTED_TOE_HEIGHT};
    let p = motion.global_positions();
    let n = motion.joints();
    let mut e = 0.0;
    for toe in CONTACT_JOINTS.map(|t| canonical::index_of(t).unwrap()) {
        for t in 1..motion.frames() {
            let (a, b) = (p[(t - 1) * n + toe], p[t * n + toe]);
            let h = 0.5 * (a.y + b.y) - PLANTED_TOE_HEIGHT;
            let w = (1.0 - h / 0.04).clamp(0.0, 1.0);
            let v = (b - a) * 100.0;
            e += (w * (v.x * v.x + v.z * v.z)) as f64;
        }
    }
    e / (motion.frames() - 1) as f64
}

/// Stage 3 of in-betweening (the fit's config) on a window with keys at both
/// ends, started from `start`'s stage 2: the total energy of the result and
/// the mean joint distance (mm) of the positions it scored from the capture's.
fn fit_scored(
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
fn fit_phased(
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

/// The raw (not normalised) phase features stage 2 gives `motion`.
fn raw_phase_of(
    models: &Models,
    motion: &phasemp_motion::Motion,
) -> Result<Vec<f32>, Box<dyn std::error::Error>> {
    let init = stage2::initialise(&models.prior, models.pae.as_ref(), motion)?;
    Ok(match &init.track {
        Some(track) => (0..motion.frames())
            .flat_map(|t| track.network_features(t))
            .collect(),
        None => Vec::new(),
    })
}

/// Motions the prior itself makes from the first frame of `state_from`
/// (its state, velocities included) under `raw_phase` (raw features per
/// frame): its mean rollout, then `samples − 1` draws at `temperature`.
fn prior_starts(
    models: &Models,
    state_from: &phasemp_motion::Motion,
    raw_phase: &[f32],
    samples: usize,
    temperature: f32,
    seed: u64,
) -> Result<Vec<phasemp_motion::Motion>, Box<dyn std::error::Error>> {
    use rand::SeedableRng;
    let (states, start) = phasemp_prior::state::encode(state_from)?;
    let frames = state_from.frames();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(samples);
    for k in 0..samples {
        let t = if k == 0 { 0.0 } else { temperature };
        let r = models
            .prior
            .sample(states.frame(0), raw_phase, frames, t, &mut rng)?;
        out.push(phasemp_prior::state::decode(
            &r.states,
            start,
            state_from.skeleton.clone(),
        )?);
    }
    Ok(out)
}

fn joint_mm(a: &[glam::Vec3], b: &[glam::Vec3]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (*p - *q).length() as f64)
        .sum::<f64>()
        * 1000.0
        / a.len() as f64
}

/// A val window with keys at both ends: the capture, its `interp` curve
/// (stage 1 of in-betweening) and the keys as observations.
struct KeyedWindow {
    capture: phasemp_motion::Motion,
    curve: phasemp_motion::Motion,
    keys: Observations,
}

/// The first `limit` windows of `span + 1` frames of `clips` (canonical
/// skeleton), one every `span` frames of each clip.
fn keyed_windows(
    clips: &[phasemp_motion::dataset::Clip],
    span: usize,
    limit: usize,
) -> Result<Vec<KeyedWindow>, Box<dyn std::error::Error>> {
    let mut known = vec![false; span + 1];
    known[0] = true;
    known[span] = true;
    let weight: Vec<f32> = known.iter().map(|k| f32::from(u8::from(*k))).collect();
    let mut out = Vec::new();
    for clip in clips {
        let motion = retarget::to_canonical(&clip.motion)?;
        let mut s = 0;
        while s + span < motion.frames() {
            if out.len() == limit {
                return Ok(out);
            }
            let capture = motion.slice(s, s + span + 1)?;
            out.push(KeyedWindow {
                curve: interp_motion(&capture, &known)?,
                keys: full_poses(&capture, &weight)?,
                capture,
            });
            s += span;
        }
    }
    Ok(out)
}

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
        let cfg = InbetweenConfig::default();
        let (mut e_curve, mut e_from_curve, mut e_from_capture, mut done) = (0.0, 0.0, 0.0, 0usize);
        let (mut e_lower, mut capture_lower) = (0.0, 0usize);
        for kw in keyed_windows(&clips, span, m)? {
            let (window, curve, obs) = (&kw.capture, &kw.curve, &kw.keys);
            e_curve += joint_mm(&curve.global_positions(), &window.global_positions());
            let from_curve = fit_scored(&models, window, curve, obs, &cfg)?;
            let from_capture = fit_scored(&models, window, window, obs, &cfg)?;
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
        println!("  the curve itself {:.2}; stage 3 from the curve {:.2}; stage 3 from the capture {:.2}", e_curve / q, e_from_curve / q, e_from_capture / q);
        println!("  the lower-energy of the two results {:.2} (the one from the capture in {capture_lower} windows)", e_lower / q);
    }
    if let Some(m) = get("--oracle-phase")
        .map(|v| v.parse::<usize>())
        .transpose()?
    {
        let cfg = InbetweenConfig::default();
        let (mut curve_phase, mut true_phase, mut done) = (0.0, 0.0, 0usize);
        for kw in keyed_windows(&clips, span, m)? {
            let (window, curve, obs) = (&kw.capture, &kw.curve, &kw.keys);
            curve_phase += fit_phased(&models, window, curve, None, obs, &cfg)?.1;
            true_phase += fit_phased(&models, window, curve, Some(window), obs, &cfg)?.1;
            done += 1;
        }
        let q = done.max(1) as f64;
        println!("stage 3 of in-betweening from the curve, {done} windows, mm from the capture:");
        println!(
            "  with the curve's phase (stage 2) {:.2}; with the capture's phase (an oracle) {:.2}",
            curve_phase / q,
            true_phase / q
        );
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
        let warp = args.iter().any(|a| a == "--warp");
        let cfg = InbetweenConfig::default();
        let (mut from_curve, mut picked, mut oracle, mut chose_prior, mut done) =
            (0.0, 0.0, 0.0, 0usize, 0usize);
        let mut starts_mm = 0.0;
        let oracle_too = args.iter().any(|a| a == "--with-capture");
        let phase_source = args.iter().any(|a| a == "--capture-phase");
        let state_source = args.iter().any(|a| a == "--capture-state");
        let mut capture_lowest = 0usize;
        for kw in keyed_windows(&clips, span, m)? {
            let (window, curve, obs) = (&kw.capture, &kw.curve, &kw.keys);
            let base = fit_scored(&models, window, curve, obs, &cfg)?;
            let mut best = base;
            let mut closest = base.1;
            let state_from = if state_source { window } else { curve };
            let raw = raw_phase_of(&models, if phase_source { window } else { curve })?;
            let starts = prior_starts(&models, state_from, &raw, samples, temperature, done as u64)?;
            for start in starts {
                let start = if warp {
                    phasemp_motion::keyed::warp_to_keys(&start, curve, &[0, span])
                } else {
                    start
                };
                starts_mm += joint_mm(&start.global_positions(), &window.global_positions());
                let r = fit_scored(&models, window, &start, obs, &cfg)?;
                closest = closest.min(r.1);
                if r.0 < best.0 {
                    best = r;
                }
            }
            if oracle_too {
                let own = fit_scored(&models, window, window, obs, &cfg)?;
                capture_lowest += usize::from(own.0 < best.0);
            }
            chose_prior += usize::from(best.0 < base.0);
            from_curve += base.1;
            picked += best.1;
            oracle += closest;
            done += 1;
        }
        let q = done.max(1) as f64;
        println!("stage 3 of in-betweening from the curve and from {samples} of the prior's own rollouts (mean, then temperature {temperature}), {done} windows, mm from the capture:");
        let how = format!(
            "{}{}{}",
            if warp {
                "warped to both keys"
            } else {
                "as rolled out"
            },
            if phase_source {
                ", the capture's phase"
            } else {
                ""
            },
            if state_source {
                ", from the capture's first state"
            } else {
                ""
            },
        );
        println!(
            "  the starts ({how}) themselves {:.2}",
            starts_mm / (q * samples as f64)
        );
        println!("  from the curve {:.2}; the lowest-energy result {:.2} (a rollout's in {chose_prior}); the closest result {:.2}", from_curve / q, picked / q, oracle / q);
        if oracle_too {
            println!("  stage 3 from the capture ends lower than every one of these in {capture_lowest} windows");
        }
    }
    if let Some(evaluations) = get("--shooting").map(|v| v.parse::<usize>()).transpose()? {
        let shoot_windows: usize = get("--shooting-windows")
            .map(|v| v.parse())
            .transpose()?
            .unwrap_or(20);
        let (mut m, mut lower) = (0usize, 0usize);
        let (mut o_t, mut o_i, mut p_t, mut p_i) = (0.0, 0.0, 0.0, 0.0);
        for kw in keyed_windows(&clips, span, shoot_windows)? {
            let (window, curve) = (&kw.capture, &kw.curve);
            let (ot, pt) = shooting_fit(&models, window, evaluations, 1e-3)?;
            let (oi, pi) = shooting_fit(&models, curve, evaluations, 1e-3)?;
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
