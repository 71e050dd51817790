//! Window normalisation on real Bandai clips: after normalising, a walking
//! character moves towards +Z (walking back: towards −Z). Skipped when the data
//! are not there.

use std::path::Path;

use phasemp_eval::window::{heading, normalise};
use phasemp_motion::dataset::fold_root_into_child;
use phasemp_motion::{bvh, Motion};

const DATA: &str = "../../../shared/data/bandai/dataset-1";

fn load(name: &str) -> Option<Motion> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(DATA).join(name);
    if !path.exists() {
        eprintln!("skipping: {} not found", path.display());
        return None;
    }
    let m = bvh::read_file(&path, &Default::default()).unwrap();
    let m = fold_root_into_child(&m).unwrap();
    assert_eq!(m.joints(), 21);
    assert_eq!(m.skeleton.joints[0].name, "Hips");
    Some(m)
}

/// Direction (radians from +Z) and length of the Hips' horizontal displacement
/// over `frames` frames after normalising each 40-frame step's first frame.
fn walk_directions(m: &Motion, frames: usize) -> Vec<(f32, f32)> {
    let hips = m.skeleton.index_of("Hips").unwrap();
    let mut out = Vec::new();
    let mut start = 0;
    while start + frames <= m.frames() {
        let w = normalise(&m.slice(start, start + frames).unwrap(), 0);
        let d = w.translation(frames - 1, hips) - w.translation(0, hips);
        out.push((d.x.atan2(d.z), d.x.hypot(d.z)));
        // And the reference pose faces +Z.
        assert!(heading(&w.global_pose(0).positions, &w.skeleton).abs() < 1e-4);
        start += 40;
    }
    out
}

fn check(name: &str, forward: bool) {
    let Some(m) = load(name) else { return };
    let dirs = walk_directions(&m, 30);
    let moving: Vec<f32> = dirs
        .iter()
        .filter(|(_, len)| *len > 0.3)
        .map(|(a, _)| *a)
        .collect();
    assert!(
        moving.len() >= 2,
        "{name}: too few moving windows: {dirs:?}"
    );
    let target = if forward { 0.0 } else { std::f32::consts::PI };
    let off = |a: f32| {
        let d = (a - target).rem_euclid(std::f32::consts::TAU);
        d.min(std::f32::consts::TAU - d).to_degrees()
    };
    let mean_off = moving.iter().map(|a| off(*a)).sum::<f32>() / moving.len() as f32;
    let max_off = moving.iter().map(|a| off(*a)).fold(0.0f32, f32::max);
    println!(
        "{name}: {} windows, mean {mean_off:.1}°, max {max_off:.1}° off",
        moving.len()
    );
    assert!(mean_off < 15.0 && max_off < 35.0, "{name}: {dirs:?}");
}

#[test]
fn walk_moves_towards_plus_z() {
    check("dataset-1_walk_normal_001.bvh.gz", true);
    check("dataset-1_walk_old_001.bvh.gz", true);
    check("dataset-1_run_happy_001.bvh.gz", true);
}

#[test]
fn walk_back_moves_towards_minus_z() {
    // (dataset-1_walk-back_normal_001 carries its motion on a moving joint_Root
    // and does not collapse to 21 joints; see the dataset code.)
    check("dataset-1_walk-back_happy_001.bvh.gz", false);
    check("dataset-1_walk-back_old_001.bvh.gz", false);
}
