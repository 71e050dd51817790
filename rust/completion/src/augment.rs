//! Augmentations of a clean training window that give styles the data lacks:
//! a new way of carrying the body (a turn held over the window) and a larger
//! or smaller swing of the same body (each joint's motion about its mean
//! scaled). Both touch only the spine, neck, head and arms: the legs keep the
//! feet on the ground.

use glam::Quat;
use phasemp_motion::Motion;
use rand::Rng;

use crate::masks::{random_turn, UPPER};

/// What is done to every clean training window.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Augmentation {
    /// σ (radians) of [`turn_posture`]; 0: none.
    pub posture_sigma: f32,
    /// Largest factor of [`scale_swing`] (factors in `[1/a, a]`); 1: none.
    pub swing_factor: f32,
}

impl Augmentation {
    pub const NONE: Augmentation = Augmentation {
        posture_sigma: 0.0,
        swing_factor: 1.0,
    };

    /// The augmentations, each drawn on its own, applied to `motion`.
    pub fn apply(&self, motion: &mut Motion, rng: &mut impl Rng) {
        turn_posture(motion, self.posture_sigma, rng);
        scale_swing(motion, self.swing_factor, rng);
    }
}

/// Half the time, every joint of [`UPPER`] turned by one random
/// rotation of N(0, `sigma`) radians held over the whole window.
pub fn turn_posture(motion: &mut Motion, sigma: f32, rng: &mut impl Rng) {
    if sigma <= 0.0 || rng.random_bool(0.5) {
        return;
    }
    let n = motion.joints();
    for j in UPPER {
        let turn = random_turn(rng, sigma);
        for f in 0..motion.frames() {
            let q = &mut motion.rotations[f * n + j];
            *q = (*q * turn).normalize();
        }
    }
}

/// Half the time, each joint of [`UPPER`] swings by a factor drawn
/// log-uniformly from `[1/max_factor, max_factor]` more about its mean
/// rotation over the window: every frame's turn away from the mean keeps its
/// axis and has its angle scaled (a stiffer or a looser arm swing, a stronger
/// or a weaker sway of the spine).
pub fn scale_swing(motion: &mut Motion, max_factor: f32, rng: &mut impl Rng) {
    if max_factor <= 1.0 || rng.random_bool(0.5) {
        return;
    }
    let n = motion.joints();
    let frames = motion.frames();
    let spread = max_factor.ln();
    for j in UPPER {
        let factor = (rng.random_range(-1.0..=1.0f32) * spread).exp();
        let mean = mean_rotation((0..frames).map(|f| motion.rotations[f * n + j]));
        for f in 0..frames {
            let q = &mut motion.rotations[f * n + j];
            let mut away = mean.inverse() * *q;
            if away.w < 0.0 {
                away = -away;
            }
            let (axis, angle) = away.to_axis_angle();
            *q = (mean * Quat::from_axis_angle(axis, angle * factor)).normalize();
        }
    }
}

/// The normalised sum of the rotations, each on the first one's side of the
/// double cover (close to the rotations' mean when they spread little).
fn mean_rotation(rotations: impl Iterator<Item = Quat>) -> Quat {
    let mut first = None;
    let mut sum = glam::Vec4::ZERO;
    for q in rotations {
        let r = *first.get_or_insert(q);
        let v = glam::Vec4::from(q);
        sum += if v.dot(glam::Vec4::from(r)) < 0.0 {
            -v
        } else {
            v
        };
    }
    if sum.length_squared() < 1e-12 {
        return Quat::IDENTITY;
    }
    Quat::from_vec4(sum.normalize())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observed::JOINTS;
    use phasemp_motion::retarget::canonical;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn posture_turns_hold_over_the_window_and_leave_hips_and_legs() {
        let m = Motion::rest(canonical::skeleton(), 30.0, 5);
        let mut turned_any = false;
        for seed in 0..8 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut w = m.clone();
            turn_posture(&mut w, 0.15, &mut rng);
            for f in 0..5 {
                for j in 0..JOINTS {
                    let (a, b) = (w.rotation(f, j), w.rotation(0, j));
                    assert!(a.abs_diff_eq(b, 1e-6), "one turn per window");
                    if !UPPER.contains(&j) {
                        assert_eq!(a, m.rotation(f, j), "joint {j} must not turn");
                    }
                }
            }
            turned_any |= w.rotations != m.rotations;
        }
        assert!(turned_any);
        let mut w = m.clone();
        turn_posture(&mut w, 0.0, &mut ChaCha8Rng::seed_from_u64(0));
        assert_eq!(w.rotations, m.rotations);
    }

    /// A window whose every joint swings about the x axis, `amplitude`
    /// radians at most, around a held bend of 0.3 rad about z.
    fn swinging(frames: usize, amplitude: f32) -> Motion {
        let mut m = Motion::rest(canonical::skeleton(), 30.0, frames);
        let n = m.joints();
        for f in 0..frames {
            let phase = f as f32 / frames as f32 * std::f32::consts::TAU;
            for j in 0..n {
                m.rotations[f * n + j] =
                    Quat::from_rotation_z(0.3) * Quat::from_rotation_x(amplitude * phase.sin());
            }
        }
        m
    }

    #[test]
    fn a_swing_keeps_its_mean_and_axis_and_scales_its_angle_per_joint() {
        let m = swinging(40, 0.4);
        let n = m.joints();
        let mut scaled_any = false;
        for seed in 0..8 {
            let mut w = m.clone();
            scale_swing(&mut w, 1.5, &mut ChaCha8Rng::seed_from_u64(seed));
            for j in 0..n {
                // The factor this joint got, read off one frame, holds at every frame.
                let angle = |m: &Motion, f: usize| {
                    (Quat::from_rotation_z(0.3).inverse() * m.rotation(f, j)).to_axis_angle()
                };
                let (_, a10) = angle(&m, 10);
                let (_, b10) = angle(&w, 10);
                let factor = b10 / a10;
                assert!(
                    (1.0 / 1.5 - 1e-4..=1.5 + 1e-4).contains(&factor),
                    "{factor}"
                );
                for f in 0..40 {
                    let expected = Quat::from_rotation_z(0.3)
                        * Quat::from_rotation_x(
                            0.4 * factor * (f as f32 / 40.0 * std::f32::consts::TAU).sin(),
                        );
                    assert!(
                        w.rotation(f, j).abs_diff_eq(expected, 2e-3)
                            || w.rotation(f, j).abs_diff_eq(-expected, 2e-3),
                        "joint {j} frame {f}"
                    );
                }
                if !UPPER.contains(&j) {
                    for f in 0..40 {
                        assert_eq!(
                            w.rotation(f, j),
                            m.rotation(f, j),
                            "joint {j} must not change"
                        );
                    }
                }
                scaled_any |= (factor - 1.0).abs() > 1e-3;
            }
        }
        assert!(scaled_any);
        let mut w = m.clone();
        scale_swing(&mut w, 1.0, &mut ChaCha8Rng::seed_from_u64(0));
        assert_eq!(w.rotations, m.rotations);
    }
}
