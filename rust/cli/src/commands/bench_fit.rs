//! `phasemp bench fit`: speed of the learned fit (BENCHMARKS.md "Speed"): a
//! 90-frame fit per task in each mode (median of N runs), one stage-3
//! iteration through the hand-written kernels against the same rollout and
//! backward pass through burn's autodiff, a 3,000-frame denoise per mode, and the
//! peak memory of the process.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use burn::prelude::*;
use phasemp_eval::camera::Camera;
use phasemp_fit::energy::{Keypoints, Observations};
use phasemp_fit::kernels::Unroll;
use phasemp_fit::learned::{self, Mode};
use phasemp_fit::stage3::Schedule;
use phasemp_fit::tasks::{ObservedConfig, ObservedTask};
use phasemp_fit::{inbetween, Control, DenoiseConfig, InbetweenConfig, Models};
use phasemp_motion::Motion;
use phasemp_prior::embedded::Shipped;
use phasemp_prior::state::STATE_DIM;

use crate::input::read_bvh;

pub(crate) fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

pub(crate) fn time<T>(runs: usize, mut f: impl FnMut() -> Result<T>) -> Result<f64> {
    let mut t = Vec::with_capacity(runs);
    for _ in 0..runs {
        let s = Instant::now();
        f()?;
        t.push(s.elapsed().as_secs_f64());
    }
    Ok(median(t))
}

/// Peak resident memory of this process (Linux), MiB.
pub(crate) fn peak_mib() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// `frames` frames of `clip`, played forwards and backwards as often as needed.
pub(crate) fn long_motion(clip: &Motion, frames: usize) -> Result<Motion> {
    let n = clip.joints();
    let mut out = Motion::rest(clip.skeleton.clone(), clip.fps, frames);
    for t in 0..frames {
        let period = 2 * (clip.frames() - 1);
        let k = t % period;
        let s = if k < clip.frames() { k } else { period - k };
        out.translations[t * n..(t + 1) * n]
            .copy_from_slice(&clip.translations[s * n..(s + 1) * n]);
        out.rotations[t * n..(t + 1) * n].copy_from_slice(&clip.rotations[s * n..(s + 1) * n]);
    }
    Ok(out)
}

pub fn run(
    clip: PathBuf,
    runs: usize,
    long_frames: usize,
    iterations: Option<usize>,
) -> Result<()> {
    super::fit_io::with_iterations(Schedule::default(), iterations)?;
    let schedule = |s: Schedule| iterations.map_or(s, |n| s.with_iterations(n));
    let (raw, _) = read_bvh(&clip, None)?;
    let motion = phasemp_motion::retarget::to_canonical(&raw)
        .context("mapping the clip onto the canonical skeleton")?;
    anyhow::ensure!(
        motion.frames() >= 91,
        "{} has {} frames; the benchmark needs 91",
        clip.display(),
        motion.frames()
    );
    let window = motion.slice(0, 91)?;
    let models = Models::embedded(Shipped::Phase)?;
    println!(
        "{} threads; clip {} (91-frame window); median of {runs} runs; {} stage-3 iterations per clip",
        rayon::current_num_threads(),
        clip.display(),
        schedule(Schedule::default()).iterations_per_clip()
    );

    let keys: Vec<usize> = (0..=90).step_by(30).collect();
    let mut cfg = InbetweenConfig::default();
    cfg.stage3.schedule = schedule(cfg.stage3.schedule);
    let mut dcfg = DenoiseConfig::default();
    dcfg.stage3.schedule = schedule(dcfg.stage3.schedule);
    let net = &models.network;
    for mode in [Mode::Fast, Mode::Quality] {
        let aim = match mode {
            Mode::Fast => "aim ≤ 0.05 s",
            Mode::Quality => "aim ≤ 1 s",
        };
        let s = time(runs, || {
            Ok(learned::inbetween(
                &models,
                net,
                &window,
                &keys,
                mode,
                &cfg,
                &mut Control::none(),
            )?)
        })?;
        println!("{mode}: in-betweening, 90 frames, keys every 30: {s:.3} s ({aim})");
        let s = time(runs, || {
            Ok(learned::denoise(
                &models,
                net,
                &window,
                mode,
                &dcfg,
                &mut Control::none(),
            )?)
        })?;
        println!("{mode}: denoising, 91 frames: {s:.3} s");
        for (task, name) in [
            (ObservedTask::Fill, "filling the occluded lower body"),
            (ObservedTask::Track, "fitting 6 sparse trackers"),
            (ObservedTask::Lift2d, "lifting 2D keypoints"),
        ] {
            let obs = observations(&window, task);
            let mut ocfg = ObservedConfig::for_task(task);
            ocfg.stage3.schedule = schedule(ocfg.stage3.schedule);
            let noisy = task != ObservedTask::Track;
            let s = time(runs, || {
                Ok(learned::fit_observed(
                    &models,
                    net,
                    &obs,
                    30.0,
                    noisy,
                    mode,
                    &ocfg,
                    &mut Control::none(),
                )?)
            })?;
            println!("{mode}: {name}, 91 frames: {s:.3} s");
        }
    }
    // The seed's fit from the classical start alone, for comparison.
    let s = time(runs, || {
        Ok(inbetween(
            &models,
            &window,
            &keys,
            &cfg,
            &mut Control::none(),
        )?)
    })?;
    println!(
        "the seed's fit from the key curve: in-betweening, 90 frames, keys every 30: {s:.3} s"
    );

    // One stage-3 iteration (rollout forward + backward) of 90 frames.
    let net = &models.net;
    let stats = models.prior.stats();
    let init = phasemp_fit::stage2::initialise(&models.prior, models.pae.as_ref(), &window)?;
    let (l, steps) = (net.latent(), 90);
    let mut x0 = init.states.frame(0).to_vec();
    stats.normalise_state(&mut x0);
    let z = init.latents[..steps * l].to_vec();
    let mut u = Unroll::new(net, steps);
    let mut g = u.gradients(net);
    g.clear();
    g.states.fill(1e-3);
    let (mut dx, mut dz) = (vec![0.0; STATE_DIM], vec![0.0; steps * l]);
    let mut dp = vec![0.0; (steps + 1) * net.phase_features()];
    let iters = 20;
    let s = time(runs, || {
        for _ in 0..iters {
            u.forward(
                net,
                stats,
                &x0,
                &z,
                &init.phase[..dp.len()],
                init.start,
                30.0,
            );
            u.backward(net, stats, &g, 30.0, 0.0, &mut dx, &mut dz, &mut dp);
        }
        Ok(())
    })? / iters as f64;
    println!(
        "stage-3 iteration, 90 frames, hand-written kernels, one step at a time (shooting): {:.2} ms",
        s * 1e3
    );
    // The default stage 3 (collocation): every state free, so the 90 steps
    // run as one batch of matrix products.
    let sd = net.state_dim();
    let mut states = init.states.values[..(steps + 1) * sd].to_vec();
    for frame in states.chunks_mut(sd) {
        stats.normalise_state(frame);
    }
    g.predicted.fill(1e-3);
    let mut d_states = vec![0.0; states.len()];
    let s = time(runs, || {
        for _ in 0..iters {
            u.forward_free(
                net,
                stats,
                &states,
                &z,
                &init.phase[..dp.len()],
                init.start,
                30.0,
            );
            u.backward_free(net, stats, &g, 30.0, 1.0, &mut d_states, &mut dz, &mut dp);
        }
        Ok(())
    })? / iters as f64;
    println!(
        "stage-3 iteration, 90 frames, hand-written kernels, every step at once (collocation): {:.2} ms",
        s * 1e3
    );
    let s = time(runs.min(3), || {
        burn_iteration(&models, &x0, &z, &init.phase, steps)
    })?;
    println!(
        "stage-3 iteration, 90 frames, burn autodiff (same rollout): {:.2} ms",
        s * 1e3
    );

    let long = long_motion(&motion, long_frames)?;
    for mode in [Mode::Fast, Mode::Quality] {
        let started = Instant::now();
        learned::denoise(
            &models,
            &models.network,
            &long,
            mode,
            &dcfg,
            &mut Control::none(),
        )?;
        let s = started.elapsed().as_secs_f64();
        println!(
            "{mode}: denoising {long_frames} frames: {s:.2} s ({:.0} frames/s)",
            long_frames as f64 / s
        );
    }
    if let Some(m) = peak_mib() {
        println!("peak memory: {m:.0} MiB");
    }
    Ok(())
}

/// What each observed task sees of `window` (canonical, 30 fps): every joint
/// but the legs (fill, BENCHMARKS.md's lower-body occlusion), Hips, Head,
/// hands and feet (track), or every joint through the benchmark camera (lift2d).
fn observations(window: &Motion, task: ObservedTask) -> Observations {
    let world = window.global_positions();
    let names: Vec<&str> = window.skeleton.names().collect();
    let n = names.len();
    let mut obs = Observations::empty(window.frames());
    let seen = |j: usize| match task {
        ObservedTask::Fill => !["UpperLeg", "LowerLeg", "Foot", "Toes"]
            .iter()
            .any(|p| names[j].starts_with(p)),
        ObservedTask::Track => {
            ["Hips", "Head", "Hand_L", "Hand_R", "Foot_L", "Foot_R"].contains(&names[j])
        }
        ObservedTask::Lift2d => false,
    };
    for (k, p) in world.iter().enumerate() {
        if seen(k % n) {
            obs.positions[k] = *p;
            obs.weights[k] = 1.0;
        }
    }
    if task == ObservedTask::Lift2d {
        let camera = Camera::benchmark();
        let points: Vec<glam::Vec2> = world
            .iter()
            .map(|p| camera.project(*p).unwrap_or(glam::Vec2::NAN))
            .collect();
        let confidence = points
            .iter()
            .map(|p| if p.is_finite() { 1.0 } else { 0.0 })
            .collect();
        obs.keypoints = Some(Keypoints {
            points: points
                .iter()
                .map(|p| if p.is_finite() { *p } else { glam::Vec2::ZERO })
                .collect(),
            confidence,
            camera,
        });
    }
    obs
}

/// The rollout of `steps` frames and its backward pass with burn's autodiff
/// (gradients with respect to `x_0` and the latents), as a reference.
fn burn_iteration(
    models: &Models,
    x0: &[f32],
    z: &[f32],
    phase: &[f32],
    steps: usize,
) -> Result<()> {
    let device = phasemp_prior::training::training_device();
    let module = models.prior.module().clone().to_device(&device);
    let (a, b) = models.prior.stats().delta_affine_tensors(&device);
    let l = models.net.latent();
    let p = models.net.phase_features();
    let t2 = |v: &[f32], cols: usize| {
        Tensor::<2>::from_data(TensorData::new(v.to_vec(), [v.len() / cols, cols]), &device)
    };
    let x = t2(x0, STATE_DIM).require_grad();
    let zt = t2(z, l).require_grad();
    let mut prev = x.clone();
    let mut energy = Tensor::<1>::zeros([1], &device);
    for t in 1..=steps {
        let zi = zt.clone().slice(s![t - 1..t, ..]);
        let ph = (p > 0).then(|| t2(&phase[t * p..(t + 1) * p], p));
        let (mean, log_var) = module.prior_dist(prev.clone(), &ph);
        let step = module.decode(prev, zi.clone(), &ph, &a, &b);
        let d = zi - mean;
        energy = energy
            + (d.clone() * d * log_var.clone().neg().exp() + log_var)
                .sum()
                .mul_scalar(5e-4)
            + step.next.clone().powi_scalar(2).sum().mul_scalar(1e-3);
        prev = step.next;
    }
    let grads = energy.backward();
    let _ = x.grad(&grads);
    let _ = zt.grad(&grads);
    Ok(())
}
