//! What the completion tests share.

use std::path::Path;

use glam::{Quat, Vec3};
use phasemp_completion::JOINTS;
use phasemp_motion::bvh::{self, ReadOptions};
use phasemp_motion::dataset::fold_root_into_child;
use phasemp_motion::resample::resample;
use phasemp_motion::retarget::{canonical, to_canonical};
use phasemp_motion::Motion;

/// A smooth walk-like motion on the canonical skeleton, 30 fps.
#[allow(dead_code)]
pub fn walk(frames: usize) -> Motion {
    let mut m = Motion::rest(canonical::skeleton(), 30.0, frames);
    for f in 0..frames {
        let t = f as f32 / 30.0;
        m.translations[f * JOINTS] = Vec3::new(0.1 * t, 0.95 + 0.02 * (6.0 * t).sin(), 1.2 * t);
        for j in 0..JOINTS {
            m.rotations[f * JOINTS + j] = Quat::from_rotation_x(0.3 * (4.0 * t + j as f32).sin());
        }
    }
    m
}

/// The two sample clips of `samples/bandai` (both of val's dataset-1 part,
/// the unseen style) on the canonical skeleton at 30 fps.
#[allow(dead_code)]
pub fn sample_clips() -> Vec<Motion> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../samples/bandai");
    [
        "dataset-1_walk_proud_001.bvh.gz",
        "dataset-1_run_proud_001.bvh.gz",
    ]
    .iter()
    .map(|f| {
        let m = bvh::read_file(&dir.join(f), &ReadOptions::default()).unwrap();
        let m = to_canonical(&fold_root_into_child(&m).unwrap()).unwrap();
        resample(&m, 30.0).unwrap()
    })
    .collect()
}

/// Mean joint position error over `frames`, mm.
#[allow(dead_code)]
pub fn mpjpe(a: &Motion, b: &Motion, frames: &[usize]) -> f64 {
    let (pa, pb) = (a.global_positions(), b.global_positions());
    let mut sum = 0.0;
    for &f in frames {
        for j in 0..JOINTS {
            sum += (pa[f * JOINTS + j] - pb[f * JOINTS + j]).length() as f64;
        }
    }
    1000.0 * sum / (frames.len() * JOINTS) as f64
}

/// A small network of `config`, seeded, with a non-zero output layer (a
/// fresh one outputs zero), so that comparing its outputs means something.
#[allow(dead_code)]
pub fn live_net(
    config: &phasemp_completion::CompletionConfig,
    seed: u64,
) -> phasemp_completion::CompletionNet {
    use burn::prelude::*;
    let device = phasemp_pae::default_device();
    let mut net = config.init_seeded(&device, seed);
    let [i, o] = net.output.weight.dims();
    let w: Vec<f32> = (0..i * o).map(|k| ((k % 5) as f32 - 2.0) * 0.02).collect();
    net.output.weight = burn::module::Param::from_data(TensorData::new(w, [i, o]), &device);
    net
}

/// The network input of a keys window: [`walk`] of `frames` frames keyed
/// every 16, with observed-position features.
#[allow(dead_code)]
pub fn keys_input(frames: usize) -> Vec<f32> {
    let m = walk(frames);
    let known: Vec<bool> = (0..frames).map(|f| f % 16 == 0).collect();
    phasemp_completion::features::window_arrays(
        &phasemp_completion::Observed::keys(m, &known),
        None,
        true,
    )
    .unwrap()
    .input
}

/// The network's raw output for one window of `input` (`[frames, width]`,
/// row-major), flattened.
#[allow(dead_code)]
pub fn raw_output(
    net: &phasemp_completion::CompletionNet,
    input: &[f32],
    frames: usize,
    width: usize,
) -> Vec<f32> {
    use burn::prelude::*;
    let device = phasemp_pae::default_device();
    net.forward(Tensor::<3>::from_data(
        TensorData::new(input.to_vec(), [1, frames, width]),
        &device,
    ))
    .into_data()
    .try_into_vec::<f32>()
    .unwrap()
}

/// The largest elementwise difference of two outputs.
#[allow(dead_code)]
pub fn max_abs_diff(a: &[f32], b: &[f32]) -> f32 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0f32, f32::max)
}

/// The two outputs are equal (≤ 1e-5) and not trivially zero.
#[allow(dead_code)]
pub fn assert_same_output(before: &[f32], after: &[f32]) {
    assert!(before.iter().any(|&x| x.abs() > 1e-4));
    let diff = max_abs_diff(before, after);
    assert!(diff < 1e-5, "{diff}");
}
