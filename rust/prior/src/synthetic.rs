//! Synthetic canonical-skeleton motions and arrays (tests, benchmarks).

use glam::{EulerRot, Quat, Vec3};
use phasemp_motion::retarget::canonical;
use phasemp_motion::Motion;

use crate::config::PriorConfig;
use crate::data::{motion_arrays, ClipArrays};
use crate::state::JOINTS;

/// A canonical-skeleton motion at 30 fps that walks a curve while every joint
/// swings; `seed` changes speeds and amplitudes.
pub fn synthetic_motion(frames: usize, seed: u64) -> Motion {
    let k = 1.0 + 0.13 * (seed % 7) as f32;
    let mut m = Motion::rest(canonical::skeleton(), 30.0, frames);
    for t in 0..frames {
        let s = t as f32 / 30.0;
        let heading = 0.4 * k * s + 0.2 * seed as f32;
        m.translations[t * JOINTS] = Vec3::new(
            1.1 * (k * s).sin(),
            0.93 + 0.02 * (6.0 * k * s).sin(),
            0.9 * k * s,
        );
        m.rotations[t * JOINTS] =
            Quat::from_rotation_y(heading) * Quat::from_rotation_x(0.1 * (3.0 * s).sin());
        for j in 1..JOINTS {
            m.rotations[t * JOINTS + j] = Quat::from_euler(
                EulerRot::XYZ,
                0.3 * k * (2.0 * k * s + j as f32).sin(),
                0.2 * (1.5 * s).cos(),
                0.05 * j as f32 * (k * s).sin(),
            );
        }
    }
    m
}

/// Raw arrays of [`synthetic_motion`] with `phase_features` sinusoidal phase
/// features per frame (no PAE needed).
pub fn synthetic_arrays(frames: usize, phase_features: usize, seed: u64) -> ClipArrays {
    let config = PriorConfig::new().with_phase_features(0);
    let mut a = motion_arrays(
        &format!("synthetic-{seed}"),
        &synthetic_motion(frames, seed),
        &config,
        None,
    )
    .expect("synthetic motions are valid");
    a.phase = (0..frames)
        .flat_map(|t| {
            (0..phase_features)
                .map(move |c| ((t as f32) * 0.2 * (1 + c % 3) as f32 + c as f32).sin())
        })
        .collect();
    a
}
