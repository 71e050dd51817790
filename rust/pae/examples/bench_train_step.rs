//! Times one training step (forward, backward, AdamW) at the default config,
//! to size an epoch before a long run.
//!
//! ```text
//! cargo run --release -p phasemp-pae --example bench_train_step -- [--batch 64] [--steps 5]
//! ```

use std::time::Instant;

use burn::optim::{AdamWConfig, GradientsParams};
use burn::prelude::*;
use phasemp_pae::training::training_device;
use phasemp_pae::PaeConfig;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let get = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let batch: usize = get("--batch").map(|v| v.parse().unwrap()).unwrap_or(64);
    let steps: usize = get("--steps").map(|v| v.parse().unwrap()).unwrap_or(5);
    let config = PaeConfig::new();
    let device = training_device();
    let mut model = config.init_seeded(&device, 0);
    let mut optim = AdamWConfig::new().init();
    let x = Tensor::<3>::random(
        [batch, 63, config.input_frames()],
        burn::tensor::Distribution::Normal(0.0, 1.0),
        &device,
    );
    let plain = device.clone().without_autodiff();
    let xv = x.clone().to_device(&plain).without_autodiff();
    for i in 0..steps {
        let t = Instant::now();
        let v = model.valid();
        let _ = v.loss(xv.clone()).into_scalar::<f32>();
        let fwd = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let loss = model.loss(x.clone());
        let _ = loss.clone().into_scalar::<f32>();
        let fwd_ad = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let grads = GradientsParams::from_grads(loss.backward(), &model);
        let bwd = t.elapsed().as_secs_f64();
        let t = Instant::now();
        model = optim.step(1e-3, model, grads);
        let st = t.elapsed().as_secs_f64();
        println!("step {i}: inference forward {fwd:.3}s, autodiff forward {fwd_ad:.3}s, backward {bwd:.3}s, optimiser {st:.3}s (batch {batch})");
    }
}
