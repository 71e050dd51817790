//! How a prior sees one motion, the way collocation does: the prior term at
//! the encoder's latents, the decoder's one-step residual, every term of the
//! in-betweening energy; and foot skating read from the toes' height.

use phasemp_fit::energy::{evaluate, Observations, Terms};
use phasemp_fit::kernels::Unroll;
use phasemp_fit::models::Models;
use phasemp_fit::stage2;
use phasemp_fit::stage3::collocation::dynamics_term;
use phasemp_fit::stage3::Formulation;
use phasemp_fit::tasks::InbetweenConfig;

pub struct Score {
    pub nll: f64,
    /// The part of `nll` from `½·log σ²_p` alone.
    pub log_var: f64,
    pub residual: f64,
    /// The in-betweening energy's terms (the fit's weights, collocation's dynamics weight).
    pub terms: Terms,
}

pub fn score(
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

pub fn add(a: &mut Terms, b: &Terms) {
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

pub fn total_at(t: &Terms, prior_scale: f64) -> f64 {
    t.total() + (prior_scale - 1.0) * t.prior
}

/// Foot skating with contacts read from the toes' height: `Σ_t Σ_toes
/// w(h)·|v_xz|²` (cm² per frame) with `w = 1` at the planted height, falling
/// linearly to 0 four cm above it.
pub fn height_skating(motion: &phasemp_motion::Motion) -> f64 {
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
