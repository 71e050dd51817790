//! The hand-written kernels against burn's autodiff on a small network:
//! outputs and gradients with respect to `x_{t−1}`, `z_t` and `P_t` agree to 1e-3
//! relative; the rollout's world-position gradients against finite
//! differences.

use burn::module::Param;
use burn::prelude::*;
use glam::{Vec2, Vec3};
use phasemp_eval::camera::Camera;
use phasemp_fit::kernels::{FrozenPrior, Unroll};
use phasemp_prior::config::PriorConfig;
use phasemp_prior::model::Prior;
use phasemp_prior::state::{Placement, JOINTS, STATE_DIM};
use phasemp_prior::stats::NormStats;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn small(phase: bool) -> PriorConfig {
    PriorConfig::new()
        .with_hidden(32)
        .with_groups(4)
        .with_latent(8)
        .with_phase_features(if phase { 24 } else { 0 })
}

fn random(n: usize, scale: f32, rng: &mut ChaCha8Rng) -> Vec<f32> {
    (0..n).map(|_| rng.random_range(-scale..scale)).collect()
}

/// A seeded network whose GroupNorm affines are random too (trained ones are not 1 and 0).
fn network(config: &PriorConfig, device: &Device, rng: &mut ChaCha8Rng) -> Prior {
    let mut m = config.init_seeded(device, 7);
    for n in m.prior.norms.iter_mut() {
        let c = n.num_channels;
        n.gamma = Some(Param::from_data(
            TensorData::new(
                random(c, 1.0, rng)
                    .iter()
                    .map(|v| 1.0 + 0.5 * v)
                    .collect::<Vec<f32>>(),
                [c],
            ),
            device,
        ));
        n.beta = Some(Param::from_data(
            TensorData::new(random(c, 0.3, rng), [c]),
            device,
        ));
    }
    m
}

fn t2(v: &[f32], cols: usize, device: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(v.to_vec(), [v.len() / cols, cols]), device)
}

fn close(a: &[f32], b: &[f32], what: &str) {
    let scale = b.iter().map(|v| v.abs()).fold(0.0f32, f32::max).max(1e-6);
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= 1e-3 * scale,
            "{what}[{i}]: kernel {x} vs burn {y} (scale {scale})"
        );
    }
}

fn step_parity(phase: bool) {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let config = small(phase);
    let ad = phasemp_prior::training::training_device();
    let module = network(&config, &ad, &mut rng);
    let (sd, l, p, c) = (
        STATE_DIM,
        config.latent,
        config.phase_features,
        config.contacts,
    );
    let a = random(sd, 0.05, &mut rng);
    let b: Vec<f32> = random(sd, 1.0, &mut rng)
        .iter()
        .map(|v| 0.5 + 0.4 * v)
        .collect();
    let x = random(sd, 1.5, &mut rng);
    let z = random(l, 1.5, &mut rng);
    let ph = random(p, 1.0, &mut rng);
    // A scalar of every output with fixed random weights.
    let (w_next, w_logit, w_mean, w_var) = (
        random(sd, 1.0, &mut rng),
        random(c, 1.0, &mut rng),
        random(l, 1.0, &mut rng),
        random(l, 1.0, &mut rng),
    );

    let xt = t2(&x, sd, &ad).require_grad();
    let zt = t2(&z, l, &ad).require_grad();
    let pt = (p > 0).then(|| t2(&ph, p, &ad).require_grad());
    let step = module.decode(
        xt.clone(),
        zt.clone(),
        &pt,
        &t2(&a, sd, &ad),
        &t2(&b, sd, &ad),
    );
    let (mean, log_var) = module.prior_dist(xt.clone(), &pt);
    let read = |t: Tensor<2>| -> Vec<f32> {
        t.into_data()
            .convert::<f32>()
            .try_into_vec::<f32>()
            .unwrap()
    };
    let (bn, bl, bm, bv) = (
        read(step.next.clone()),
        read(step.contact_logits.clone()),
        read(mean.clone()),
        read(log_var.clone()),
    );
    let energy = (step.next * t2(&w_next, sd, &ad)).sum()
        + (step.contact_logits * t2(&w_logit, c, &ad)).sum()
        + (mean * t2(&w_mean, l, &ad)).sum()
        + (log_var * t2(&w_var, l, &ad)).sum();
    let grads = energy.backward();
    let gx: Vec<f32> = xt
        .grad(&grads)
        .unwrap()
        .into_data()
        .convert::<f32>()
        .try_into_vec::<f32>()
        .unwrap();
    let gz: Vec<f32> = zt
        .grad(&grads)
        .unwrap()
        .into_data()
        .convert::<f32>()
        .try_into_vec::<f32>()
        .unwrap();
    let gp: Vec<f32> = match &pt {
        Some(t) => t
            .grad(&grads)
            .unwrap()
            .into_data()
            .convert::<f32>()
            .try_into_vec::<f32>()
            .unwrap(),
        None => Vec::new(),
    };

    let net = FrozenPrior::from_module(&module, config.clone(), a, b);
    let mut cache = net.cache();
    let mut scratch = net.scratch();
    net.forward(&x, &z, &ph, &mut cache, &mut scratch);
    close(&cache.decoder.next, &bn, "next");
    close(&cache.decoder.logits, &bl, "logits");
    close(&cache.prior.mean, &bm, "mean");
    close(&cache.prior.log_var, &bv, "log_var");
    let (mut dx, mut dz, mut dp) = (vec![0.0; sd], vec![0.0; l], vec![0.0; p]);
    net.backward(
        &cache,
        1.0,
        &w_next,
        &w_logit,
        &w_mean,
        &w_var,
        &mut scratch,
        &mut dx,
        &mut dz,
        &mut dp,
    );
    close(&dx, &gx, "d x_prev");
    close(&dz, &gz, "d z");
    close(&dp, &gp, "d phase");
}

#[test]
fn one_step_matches_burn_autodiff_with_phase() {
    step_parity(true);
}

#[test]
fn one_step_matches_burn_autodiff_without_phase() {
    step_parity(false);
}

#[test]
fn rollout_gradients_match_finite_differences() {
    rollout_gradients_match(6);
}

/// The exact gradient through a rollout as long as a stretch between keys
/// K = 30 apart.
#[test]
fn rollout_gradients_match_finite_differences_over_30_steps() {
    rollout_gradients_match(30);
}

/// The kernels' gradient of an energy of a `steps`-step rollout with respect
/// to `x_0`, the latents and the phase features, against central finite
/// differences.
fn rollout_gradients_match(steps: usize) {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let config = small(true);
    let device = phasemp_pae::default_device();
    let module = network(&config, &device, &mut rng);
    let (sd, l, p) = (STATE_DIM, config.latent, config.phase_features);
    // Small steps so that the rollout stays in a sensible range.
    let a = random(sd, 0.01, &mut rng);
    let b: Vec<f32> = vec![0.05; sd];
    let net = FrozenPrior::from_module(&module, config.clone(), a, b);
    let mut stats = NormStats::identity(&config);
    for (i, s) in stats.state_std.iter_mut().enumerate() {
        *s = 0.2 + 0.01 * (i % 7) as f32;
    }
    let x0 = random(sd, 1.0, &mut rng);
    let z = random(steps * l, 1.0, &mut rng);
    let phase = random((steps + 1) * p, 1.0, &mut rng);
    let start = Placement {
        ground: Vec3::new(0.3, 0.0, -0.2),
        heading: 0.7,
    };
    let fps = 30.0;
    let targets: Vec<Vec3> = (0..(steps + 1) * JOINTS)
        .map(|i| Vec3::new((i as f32).sin(), 1.0, (i as f32 * 0.3).cos()))
        .collect();
    let mut unroll = Unroll::new(&net, steps);
    // E = ½ Σ |p − target|² over world positions + ½ Σ x² over states + Σ μ (prior mean).
    let energy = |u: &mut Unroll, x0: &[f32], z: &[f32], phase: &[f32]| -> f64 {
        u.forward(&net, &stats, x0, z, phase, start, fps);
        let pos: f64 = u
            .world
            .iter()
            .zip(&targets)
            .map(|(p, q)| 0.5 * (*p - *q).length_squared() as f64)
            .sum();
        let st: f64 = u
            .states
            .iter()
            .map(|v| 0.5 * (*v as f64) * (*v as f64))
            .sum();
        let mu: f64 = (1..=steps)
            .map(|t| u.prior(t).0.iter().map(|v| *v as f64).sum::<f64>())
            .sum();
        pos + st + mu
    };
    energy(&mut unroll, &x0, &z, &phase);
    let mut g = unroll.gradients(&net);
    g.clear();
    for (i, p) in unroll.world.iter().enumerate() {
        g.world[i] = *p - targets[i];
    }
    g.states.copy_from_slice(&unroll.states);
    g.mean.fill(1.0);
    let (mut dx0, mut dz, mut dp) = (vec![0.0; sd], vec![0.0; steps * l], vec![0.0; phase.len()]);
    unroll.backward(&net, &stats, &g, fps, 1.0, &mut dx0, &mut dz, &mut dp);
    let h = 1e-2f32;
    let check = |analytic: f32, plus: f64, minus: f64, what: String| {
        let fd = (plus - minus) / (2.0 * h as f64);
        assert!(
            (fd - analytic as f64).abs() <= 2e-2 * (1.0 + fd.abs()),
            "{what}: finite difference {fd} vs kernel {analytic}"
        );
    };
    for i in [0usize, 2, 4, 7, 20, 131, 140, 200, 256] {
        let (mut up, mut down) = (x0.clone(), x0.clone());
        up[i] += h;
        down[i] -= h;
        let (e1, e2) = (
            energy(&mut unroll, &up, &z, &phase),
            energy(&mut unroll, &down, &z, &phase),
        );
        check(dx0[i], e1, e2, format!("d x0[{i}]"));
    }
    for i in [0usize, 5, l + 3, 3 * l + 1, steps * l - 1] {
        let (mut up, mut down) = (z.clone(), z.clone());
        up[i] += h;
        down[i] -= h;
        let (e1, e2) = (
            energy(&mut unroll, &x0, &up, &phase),
            energy(&mut unroll, &x0, &down, &phase),
        );
        check(dz[i], e1, e2, format!("d z[{i}]"));
    }
    for i in [p + 1, 2 * p + 5, steps * p + 23] {
        let (mut up, mut down) = (phase.clone(), phase.clone());
        up[i] += h;
        down[i] -= h;
        let (e1, e2) = (
            energy(&mut unroll, &x0, &z, &up),
            energy(&mut unroll, &x0, &z, &down),
        );
        check(dp[i], e1, e2, format!("d phase[{i}]"));
    }
    assert!(
        dp[..p].iter().all(|v| *v == 0.0),
        "frame 0's phase is not read"
    );
}

/// Every energy term's gradient (but the contact term's, whose contact
/// probability is held fixed by design) against finite differences of the
/// total energy, through a short rollout with the exact gradient.
#[test]
fn energy_gradients_match_finite_differences() {
    use phasemp_fit::energy::{evaluate, Keypoints, Observations, Weights, ROTATIONS};
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let config = small(true);
    let device = phasemp_pae::default_device();
    let module = network(&config, &device, &mut rng);
    let (sd, l, p) = (STATE_DIM, config.latent, config.phase_features);
    let net = FrozenPrior::from_module(
        &module,
        config.clone(),
        random(sd, 0.01, &mut rng),
        vec![0.05; sd],
    );
    let mut stats = NormStats::identity(&config);
    for (i, s) in stats.state_std.iter_mut().enumerate() {
        *s = 0.05 + 0.01 * (i % 5) as f32;
    }
    let steps = 5;
    let frames = steps + 1;
    let n = ROTATIONS.len();
    let obs = Observations {
        positions: (0..frames * JOINTS)
            .map(|_| {
                Vec3::new(
                    rng.random_range(-0.1..0.1),
                    rng.random_range(0.0..0.3),
                    rng.random_range(-0.1..0.1),
                )
            })
            .collect(),
        weights: (0..frames * JOINTS)
            .map(|i| if i % 3 == 0 { 0.0 } else { 1.0 })
            .collect(),
        rotations: random(frames * n, 0.5, &mut rng),
        rotation_weights: (0..frames)
            .map(|t| if t % 2 == 0 { 1.0 } else { 0.0 })
            .collect(),
        keypoints: Some(Keypoints {
            points: (0..frames * JOINTS)
                .map(|_| {
                    Vec2::new(
                        rng.random_range(900.0..1020.0),
                        rng.random_range(480.0..600.0),
                    )
                })
                .collect(),
            confidence: (0..frames * JOINTS)
                .map(|i| if i % 4 == 0 { 0.0 } else { 0.8 })
                .collect(),
            camera: Camera::benchmark(),
        }),
    };
    let w = Weights {
        obs: 1.0,
        rotation: 2.0,
        prior: 0.5,
        smooth: 0.3,
        contact: 0.0,
        ground: 0.7,
        phase: 0.4,
        keypoints: 0.01,
    };
    let x0 = random(sd, 1.0, &mut rng);
    let z = random(steps * l, 1.0, &mut rng);
    let phase = random(frames * p, 1.0, &mut rng);
    let target = random(frames * p, 1.0, &mut rng);
    let start = Placement {
        ground: Vec3::ZERO,
        heading: 0.2,
    };
    let mut u = Unroll::new(&net, steps);
    let mut g = u.gradients(&net);
    let energy = |x0: &[f32],
                  z: &[f32],
                  ph: &[f32],
                  g: &mut phasemp_fit::kernels::Gradients,
                  u: &mut Unroll|
     -> f64 {
        u.forward(&net, &stats, x0, z, ph, start, 30.0);
        evaluate(u, &net, &stats, &obs, 0, z, ph, &target, &w, g).total()
    };
    let e0 = energy(&x0, &z, &phase, &mut g, &mut u);
    assert!(e0.is_finite() && e0 > 0.0);
    let (mut dx, mut dz, mut dp) = (vec![0.0; sd], vec![0.0; steps * l], vec![0.0; frames * p]);
    u.backward(&net, &stats, &g, 30.0, 1.0, &mut dx, &mut dz, &mut dp);
    // The energy is summed from f32 terms of size ~1e4, so a finite difference
    // carries noise of a few hundredths here: the tolerance adds 1e-4 of the
    // largest gradient (about 0.24; the obs gradients are ~100).
    let h = 1e-2f32;
    let mut scratch = u.gradients(&net);
    let largest = dx
        .iter()
        .chain(&dz)
        .chain(&dp)
        .fold(0.0f32, |m, v| m.max(v.abs())) as f64;
    let check = |analytic: f32, plus: f64, minus: f64, what: String| {
        let fd = (plus - minus) / (2.0 * h as f64);
        assert!(
            (fd - analytic as f64).abs() <= 2e-2 * fd.abs() + 1e-4 * largest,
            "{what}: finite difference {fd} vs kernel {analytic} (largest gradient {largest})"
        );
    };
    for i in [1usize, 3, 6, 12, 60, 131, 133, 150, 200, 250] {
        let (mut a, mut b) = (x0.clone(), x0.clone());
        a[i] += h;
        b[i] -= h;
        let (ea, eb) = (
            energy(&a, &z, &phase, &mut scratch, &mut u),
            energy(&b, &z, &phase, &mut scratch, &mut u),
        );
        check(dx[i], ea, eb, format!("d x0[{i}]"));
    }
    for i in [0usize, 7, l + 2, 4 * l + 5] {
        let (mut a, mut b) = (z.clone(), z.clone());
        a[i] += h;
        b[i] -= h;
        let (ea, eb) = (
            energy(&x0, &a, &phase, &mut scratch, &mut u),
            energy(&x0, &b, &phase, &mut scratch, &mut u),
        );
        check(dz[i], ea, eb, format!("d z[{i}]"));
    }
    for i in [p + 3, 3 * p + 10, 5 * p + 23] {
        let (mut a, mut b) = (phase.clone(), phase.clone());
        a[i] += h;
        b[i] -= h;
        let (ea, eb) = (
            energy(&x0, &z, &a, &mut scratch, &mut u),
            energy(&x0, &z, &b, &mut scratch, &mut u),
        );
        check(dp[i], ea, eb, format!("d phase[{i}]"));
    }

    // Collocation: every state free, plus the dynamics term, through the
    // exact one-step Jacobians.
    let xs = random(frames * sd, 1.0, &mut rng);
    let rho = 0.7;
    let free_energy = |xs: &[f32],
                       z: &[f32],
                       ph: &[f32],
                       g: &mut phasemp_fit::kernels::Gradients,
                       u: &mut Unroll|
     -> f64 {
        u.forward_free(&net, &stats, xs, z, ph, start, 30.0);
        let mut terms = evaluate(u, &net, &stats, &obs, 0, z, ph, &target, &w, g);
        phasemp_fit::stage3::collocation::dynamics_term(u, sd, rho, &mut terms, g);
        terms.total()
    };
    let e0 = free_energy(&xs, &z, &phase, &mut g, &mut u);
    assert!(e0.is_finite() && e0 > 0.0);
    let mut dxs = vec![0.0; frames * sd];
    u.backward_free(&net, &stats, &g, 30.0, 1.0, &mut dxs, &mut dz, &mut dp);
    let largest = dxs
        .iter()
        .chain(&dz)
        .chain(&dp)
        .fold(0.0f32, |m, v| m.max(v.abs())) as f64;
    let check = |analytic: f32, plus: f64, minus: f64, what: String| {
        let fd = (plus - minus) / (2.0 * h as f64);
        assert!(
            (fd - analytic as f64).abs() <= 2e-2 * fd.abs() + 1e-4 * largest,
            "{what}: finite difference {fd} vs kernel {analytic} (largest gradient {largest})"
        );
    };
    for i in [
        1usize,
        6,
        133,
        sd + 2,
        sd + 140,
        3 * sd + 4,
        3 * sd + 200,
        steps * sd + 9,
        steps * sd + 131,
    ] {
        let (mut a, mut b) = (xs.clone(), xs.clone());
        a[i] += h;
        b[i] -= h;
        let (ea, eb) = (
            free_energy(&a, &z, &phase, &mut scratch, &mut u),
            free_energy(&b, &z, &phase, &mut scratch, &mut u),
        );
        check(dxs[i], ea, eb, format!("collocation d x[{i}]"));
    }
    for i in [0usize, 2 * l + 7, 4 * l + 5] {
        let (mut a, mut b) = (z.clone(), z.clone());
        a[i] += h;
        b[i] -= h;
        let (ea, eb) = (
            free_energy(&xs, &a, &phase, &mut scratch, &mut u),
            free_energy(&xs, &b, &phase, &mut scratch, &mut u),
        );
        check(dz[i], ea, eb, format!("collocation d z[{i}]"));
    }
    for i in [p + 3, 5 * p + 23] {
        let (mut a, mut b) = (phase.clone(), phase.clone());
        a[i] += h;
        b[i] -= h;
        let (ea, eb) = (
            free_energy(&xs, &z, &a, &mut scratch, &mut u),
            free_energy(&xs, &z, &b, &mut scratch, &mut u),
        );
        check(dp[i], ea, eb, format!("collocation d phase[{i}]"));
    }
}

/// Collocation runs every step of a clip as one batch of matrix products;
/// it must give what the one-step kernels give, step by step, forward and
/// backward.
fn batch_parity(phase: bool, through: f32) {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let config = small(phase);
    let device = phasemp_pae::default_device();
    let module = network(&config, &device, &mut rng);
    let (sd, l, p, c) = (
        STATE_DIM,
        config.latent,
        config.phase_features,
        config.contacts,
    );
    let b: Vec<f32> = random(sd, 1.0, &mut rng)
        .iter()
        .map(|v| 0.5 + 0.4 * v)
        .collect();
    let net = FrozenPrior::from_module(&module, config.clone(), random(sd, 0.05, &mut rng), b);
    let stats = NormStats::identity(&config);
    let steps = 7;
    let states = random((steps + 1) * sd, 1.5, &mut rng);
    let z = random(steps * l, 1.5, &mut rng);
    let ph = random((steps + 1) * p, 1.0, &mut rng);
    let start = Placement {
        ground: Vec3::ZERO,
        heading: 0.4,
    };
    let mut u = Unroll::new(&net, steps);
    u.forward_free(&net, &stats, &states, &z, &ph, start, 30.0);
    let mut g = u.gradients(&net);
    g.clear();
    g.predicted
        .copy_from_slice(&random(steps * sd, 1.0, &mut rng));
    g.logits.copy_from_slice(&random(steps * c, 1.0, &mut rng));
    g.mean.copy_from_slice(&random(steps * l, 1.0, &mut rng));
    g.log_var.copy_from_slice(&random(steps * l, 1.0, &mut rng));
    g.z.copy_from_slice(&random(steps * l, 1.0, &mut rng));
    let (mut dx, mut dz, mut dp) = (
        vec![0.0; (steps + 1) * sd],
        vec![0.0; steps * l],
        vec![0.0; (steps + 1) * p],
    );
    u.backward_free(&net, &stats, &g, 30.0, through, &mut dx, &mut dz, &mut dp);

    let (mut ex, mut ez, mut ep) = (vec![0.0; dx.len()], g.z.clone(), vec![0.0; dp.len()]);
    let mut scratch = net.scratch();
    for t in 1..=steps {
        let mut cache = net.cache();
        net.forward(
            &states[(t - 1) * sd..t * sd],
            &z[(t - 1) * l..t * l],
            &ph[t * p..(t + 1) * p],
            &mut cache,
            &mut scratch,
        );
        close(u.predicted(t), &cache.decoder.next, &format!("x̂_{t}"));
        close(u.logits(t), &cache.decoder.logits, &format!("logits_{t}"));
        close(u.prior(t).0, &cache.prior.mean, &format!("μ_{t}"));
        close(u.prior(t).1, &cache.prior.log_var, &format!("log σ²_{t}"));
        let (before, _) = ex.split_at_mut(t * sd);
        net.backward(
            &cache,
            through,
            &g.predicted[(t - 1) * sd..t * sd],
            &g.logits[(t - 1) * c..t * c],
            &g.mean[(t - 1) * l..t * l],
            &g.log_var[(t - 1) * l..t * l],
            &mut scratch,
            &mut before[(t - 1) * sd..],
            &mut ez[(t - 1) * l..t * l],
            &mut ep[t * p..(t + 1) * p],
        );
    }
    close(&dx, &ex, "d states");
    close(&dz, &ez, "d z");
    close(&dp, &ep, "d phase");
    assert!(dx[..sd].iter().any(|v| *v != 0.0), "frame 0 feeds step 1");
    assert!(
        dx[steps * sd..].iter().all(|v| *v == 0.0),
        "the last frame feeds no step"
    );
}

#[test]
fn batched_free_steps_match_one_step_at_a_time_with_phase() {
    batch_parity(true, 0.7);
}

#[test]
fn batched_free_steps_match_one_step_at_a_time_without_phase() {
    batch_parity(false, 0.7);
}

/// Stage 3's default passes nothing through the networks with respect to
/// `x_{t−1}`; the batch then skips those columns (and, without phase, the
/// prior MLP's backward pass) and must still agree.
#[test]
fn batched_free_steps_match_without_the_state_jacobian() {
    batch_parity(true, 0.0);
    batch_parity(false, 0.0);
}
