//! What the completion tests share.

use glam::{Quat, Vec3};
use phasemp_completion::JOINTS;
use phasemp_motion::retarget::canonical;
use phasemp_motion::Motion;

/// A smooth walk-like motion on the canonical skeleton, 30 fps.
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
