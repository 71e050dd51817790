//! Seconds per training step of the completion network on this machine, and
//! what building a batch costs (with and without the PAE phase).
//!
//! `cargo run --release -p phasemp-completion --example step_speed -- [DATA] [BATCH] [WIDTH] [HIDDEN] [STEPS]`

use std::path::PathBuf;
use std::time::Instant;

use burn::optim::{AdamWConfig, GradientsParams};
use phasemp_completion::augment::Augmentation;
use phasemp_completion::config::{CompletionConfig, TrainingConfig};
use phasemp_completion::data::{host_batch, random_samples, ClipSet};
use phasemp_completion::fk::Kinematics;
use phasemp_completion::stats::InputStats;
use phasemp_completion::training::{batch_loss, training_device};
use phasemp_motion::dataset::{load_clips, LoadOptions};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let data = PathBuf::from(
        args.get(1)
            .cloned()
            .unwrap_or("../shared/data/bandai".into()),
    );
    let batch: usize = args.get(2).map_or(32, |s| s.parse().unwrap());
    let width: usize = args.get(3).map_or(192, |s| s.parse().unwrap());
    let hidden: usize = args.get(4).map_or(384, |s| s.parse().unwrap());
    let steps: usize = args.get(5).map_or(5, |s| s.parse().unwrap());
    let mut clips = load_clips(&data, &data.join("train.txt"), &LoadOptions::default()).unwrap();
    clips.truncate(200);
    let set = ClipSet::from_clips(&clips, 30.0, true).unwrap();
    let pae = phasemp_pae::embedded::default_model().unwrap();
    for phase in [false, true] {
        let t = Instant::now();
        let s = random_samples(
            &set,
            batch,
            121,
            1.25,
            &Augmentation::NONE,
            phase.then_some(&pae),
            false,
            1,
        )
        .unwrap();
        println!(
            "phase {phase}: {batch} samples of 121 frames in {:.3}s",
            t.elapsed().as_secs_f64()
        );
        drop(s);
    }
    let model = CompletionConfig::no_phase()
        .with_width(width)
        .with_hidden(hidden);
    let mut config = TrainingConfig::new(model.clone());
    config.batch_size = batch;
    let device = training_device();
    let mut net = model.init_seeded(&device, 0);
    let mut optim = AdamWConfig::new().init();
    let fk = Kinematics::canonical();
    let samples =
        random_samples(&set, batch, 121, 1.25, &Augmentation::NONE, None, false, 2).unwrap();
    let stats = InputStats::from_rows(
        samples
            .iter()
            .flat_map(|s| s.arrays.input.chunks(model.input())),
        model.input(),
    );
    let b = host_batch(&samples, &|r: &mut [f32]| stats.normalise(r));
    for i in 0..steps {
        let t = Instant::now();
        let l = batch_loss(&net, &b, &config, &fk, &device);
        let t_fwd = t.elapsed().as_secs_f64();
        let grads = GradientsParams::from_grads(l.total.backward(), &net);
        net = optim.step(1e-3, net, grads);
        println!(
            "step {i}: {:.3}s (forward {:.3}s) width {width} hidden {hidden} batch {batch}",
            t.elapsed().as_secs_f64(),
            t_fwd
        );
    }
}
