//! `phasemp bench completion`: speed of the completion network on this
//! machine — one window through the network (121 frames with keys every 30,
//! 91 frames), a batch of 32 windows, a long denoise in overlapping windows,
//! one training step of the same network, and the peak memory.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use burn::optim::{AdamWConfig, GradientsParams};
use phasemp_completion::data::{host_batch, Sample};
use phasemp_completion::fk::Kinematics;
use phasemp_completion::masks::{observe, Family};
use phasemp_completion::training::{batch_loss, training_device};
use phasemp_completion::{Completer, Observed, TrainingConfig};
use phasemp_motion::resample::resample;
use phasemp_motion::retarget::to_canonical;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::bench_fit::{long_motion, peak_mib, time};
use crate::input::read_bvh;

pub fn run(clip: PathBuf, model: Option<PathBuf>, runs: usize, long_frames: usize) -> Result<()> {
    let completer = match &model {
        Some(dir) => Completer::load(dir).with_context(|| format!("loading {}", dir.display()))?,
        None => phasemp_completion::embedded::default_model()?,
    };
    let (motion, _) = read_bvh(&clip, None)?;
    let mut canon = to_canonical(&motion)?;
    if (canon.fps - 30.0).abs() > 1e-3 {
        canon = resample(&canon, 30.0)?;
    }
    if canon.frames() < 121 {
        anyhow::bail!(
            "{} has {} frames at 30 fps; the benchmark needs 121",
            clip.display(),
            canon.frames()
        );
    }
    let threads = rayon::current_num_threads();
    println!(
        "completion network: width {}, {} blocks, phase {}; {threads} threads; median of {runs}",
        completer.meta().config.width,
        completer.meta().config.dilations.len(),
        completer.uses_phase()
    );
    for frames in [121usize, 91] {
        let m = canon.slice(0, frames)?;
        let known: Vec<bool> = (0..frames)
            .map(|f| f % 30 == 0 || f + 1 == frames)
            .collect();
        let obs = Observed::keys(m, &known);
        let s = time(runs, || Ok(completer.complete(&obs)?))?;
        println!(
            "one {frames}-frame window (keys every 30): {:.1} ms",
            1000.0 * s
        );
    }
    let m = canon.slice(0, 121)?;
    let known: Vec<bool> = (0..121).map(|f| f % 30 == 0).collect();
    let batch: Vec<Observed> = (0..32).map(|_| Observed::keys(m.clone(), &known)).collect();
    let s = time(runs, || Ok(completer.complete_windows(&batch)?))?;
    println!(
        "32 windows of 121 frames in one call: {:.1} ms ({:.2} ms a window)",
        1000.0 * s,
        1000.0 * s / 32.0
    );
    let long = long_motion(&canon, long_frames)?;
    let obs = Observed::noisy(long);
    let s = time(runs.min(3), || Ok(completer.complete(&obs)?))?;
    println!(
        "{long_frames}-frame denoise: {:.2} s ({:.0} frames/s)",
        s,
        long_frames as f64 / s
    );

    // One training step of this network (batch 32 of 121 frames, every task family).
    let config = TrainingConfig::new(completer.meta().config.clone());
    let device = training_device();
    let mut net = config.model.init_seeded(&device, 0);
    let mut optim = AdamWConfig::new().init();
    let pae = if config.model.uses_phase() {
        Some(phasemp_pae::embedded::default_model()?)
    } else {
        None
    };
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let samples: Vec<Sample> = (0..config.batch_size)
        .map(|_| {
            let w = canon.slice(0, 121).expect("121 frames");
            let positions = config.model.observed_positions;
            let obs = observe(&w, Family::draw(&mut rng, positions), &mut rng);
            Sample::new(&w, obs, pae.as_ref(), positions)
        })
        .collect::<phasemp_completion::Result<_>>()?;
    let stats = &completer.meta().stats;
    let b = host_batch(&samples, &|r: &mut [f32]| stats.normalise(r));
    let fk = Kinematics::canonical();
    let mut steps = Vec::new();
    for _ in 0..runs + 1 {
        let t = Instant::now();
        let l = batch_loss(&net, &b, &config, &fk, &device);
        let grads = GradientsParams::from_grads(l.total.backward(), &net);
        net = optim.step(1e-4, net, grads);
        steps.push(t.elapsed().as_secs_f64());
    }
    steps.remove(0); // the first step allocates
    let s = super::bench_fit::median(steps);
    println!(
        "training step (batch {} × 121 frames, forward + backward + AdamW): {:.3} s ({:.2} steps/s)",
        config.batch_size,
        s,
        1.0 / s
    );
    if let Some(m) = peak_mib() {
        println!("peak memory: {m:.0} MiB");
    }
    Ok(())
}
