//! Frame-rate resampling: root and joint translations by linear interpolation,
//! rotations by spherical interpolation.

use crate::error::{MotionError, Result};
use crate::motion::Motion;
use crate::rotation::{lerp, slerp};

/// Resamples `motion` to `fps` frames per second.
///
/// The first frame is kept; the new clip covers the same time span
/// (`(frames − 1) / fps_in` seconds), so its frame count is
/// `floor((frames − 1) · fps / fps_in) + 1`. Resampling to the same rate returns
/// an exact copy.
pub fn resample(motion: &Motion, fps: f32) -> Result<Motion> {
    if !(fps.is_finite() && fps > 0.0) {
        return Err(MotionError::Invalid(format!(
            "target frame rate must be positive, got {fps}"
        )));
    }
    if (fps - motion.fps).abs() < 1e-4 * fps {
        return Ok(motion.clone());
    }
    let n_in = motion.frames();
    let j = motion.joints();
    let span = (n_in - 1) as f64 / motion.fps as f64;
    let n_out = (span * fps as f64 + 1e-6).floor() as usize + 1;
    let mut translations = Vec::with_capacity(n_out * j);
    let mut rotations = Vec::with_capacity(n_out * j);
    for k in 0..n_out {
        let src = k as f64 * motion.fps as f64 / fps as f64;
        let f0 = (src.floor() as usize).min(n_in - 1);
        let f1 = (f0 + 1).min(n_in - 1);
        let t = (src - f0 as f64) as f32;
        for joint in 0..j {
            translations.push(lerp(
                motion.translation(f0, joint),
                motion.translation(f1, joint),
                t,
            ));
            rotations.push(slerp(
                motion.rotation(f0, joint),
                motion.rotation(f1, joint),
                t,
            ));
        }
    }
    Motion::new(motion.skeleton.clone(), fps, translations, rotations)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::{Joint, Skeleton};
    use glam::{Quat, Vec3};
    use std::sync::Arc;

    fn clip(frames: usize, fps: f32) -> Motion {
        let s = Arc::new(
            Skeleton::new(vec![Joint {
                name: "root".into(),
                parent: None,
                offset: Vec3::ZERO,
                channels: vec![],
                end_site: None,
            }])
            .unwrap(),
        );
        let translations = (0..frames)
            .map(|f| Vec3::new(f as f32 / fps, 0.0, 0.0))
            .collect();
        let rotations = (0..frames)
            .map(|f| Quat::from_rotation_y(f as f32 / fps))
            .collect();
        Motion::new(s, fps, translations, rotations).unwrap()
    }

    #[test]
    fn downsample_120_to_30_keeps_every_fourth_frame() {
        let m = clip(121, 120.0);
        let r = resample(&m, 30.0).unwrap();
        assert_eq!(r.frames(), 31);
        for k in 0..31 {
            assert!((r.translation(k, 0) - m.translation(4 * k, 0)).length() < 1e-5);
            assert!(r.rotation(k, 0).dot(m.rotation(4 * k, 0)).abs() > 1.0 - 1e-6);
        }
    }

    #[test]
    fn upsample_interpolates_linearly_in_time() {
        let m = clip(31, 30.0);
        let r = resample(&m, 60.0).unwrap();
        assert_eq!(r.frames(), 61);
        // x = time, so every output frame has x = k / 60.
        for k in 0..61 {
            assert!((r.translation(k, 0).x - k as f32 / 60.0).abs() < 1e-5);
            let angle = 2.0 * r.rotation(k, 0).w.clamp(-1.0, 1.0).acos();
            assert!((angle - k as f32 / 60.0).abs() < 1e-3);
        }
    }

    #[test]
    fn bad_rate_is_an_error() {
        assert!(resample(&clip(3, 30.0), 0.0).is_err());
        assert!(resample(&clip(3, 30.0), f32::NAN).is_err());
    }
}
