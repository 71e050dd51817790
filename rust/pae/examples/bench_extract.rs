//! Phase-extraction speed, frames per second.
//!
//! ```text
//! cargo run --release -p phasemp-pae --example bench_extract -- [--model DIR] [--frames 30000] [--runs 5]
//! ```
//! Without `--model`, the embedded default model is used (or a freshly
//! initialised one of the default config when none is embedded: the speed is
//! the same). Reports the median of `--runs` runs, from joint velocities and
//! from a `Motion` (forward kinematics and velocities included).

use std::path::PathBuf;
use std::time::Instant;

use phasemp_pae::features::joint_velocities;
use phasemp_pae::store::ModelMeta;
use phasemp_pae::synthetic::walking_motion;
use phasemp_pae::{default_device, NormStats, PaeConfig, PhaseModel};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let get = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let frames: usize = get("--frames")
        .map(|v| v.parse().unwrap())
        .unwrap_or(30_000);
    let runs: usize = get("--runs").map(|v| v.parse().unwrap()).unwrap_or(5);
    let model = match get("--model") {
        Some(dir) => PhaseModel::load(&PathBuf::from(dir)).expect("load model"),
        None => phasemp_pae::embedded::default_model().unwrap_or_else(|_| {
            let device = default_device();
            let c = PaeConfig::new();
            PhaseModel::new(
                c.init_seeded(&device, 0),
                ModelMeta::new(c, NormStats::identity(63)),
                &device,
            )
            .unwrap()
        }),
    };
    let motion = walking_motion(frames, 30.0, 1.0, 0.2);
    let v = joint_velocities(&motion).unwrap();
    let _ = model.extract_from_velocities(&v[..3000 * 63]).unwrap(); // warm-up
    let threads = rayon::current_num_threads();
    let time = |f: &dyn Fn()| -> f64 {
        median(
            (0..runs)
                .map(|_| {
                    let t = Instant::now();
                    f();
                    t.elapsed().as_secs_f64()
                })
                .collect(),
        )
    };
    let from_velocities = time(&|| {
        model.extract_from_velocities(&v).unwrap();
    });
    let from_motion = time(&|| {
        model.extract_phase(&motion).unwrap();
    });
    println!(
        "PAE phase extraction, {frames} frames, {threads} threads, median of {runs}: \
         {:.0} frames/s from velocities ({:.1} ms), {:.0} frames/s from a Motion ({:.1} ms)",
        frames as f64 / from_velocities,
        from_velocities * 1e3,
        frames as f64 / from_motion,
        from_motion * 1e3
    );
}
