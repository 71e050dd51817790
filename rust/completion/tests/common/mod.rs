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
