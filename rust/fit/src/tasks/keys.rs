//! Keys come back exactly: after the fit, the difference between each key
//! pose and the fitted pose at that frame is spread linearly over the frames
//! up to the neighbouring keys (root translation added, rotations composed on
//! the left through a slerp from the identity), and the key frames are then
//! copied bit for bit. Frames before the first key or after the last take
//! that key's whole correction.

use glam::{Quat, Vec3};
use phasemp_motion::Motion;

use crate::error::{FitError, Result};

/// Checks a key list against a motion of `frames` frames: at least two keys,
/// inside the motion, strictly increasing.
pub fn check_keys(keys: &[usize], frames: usize) -> Result<()> {
    if keys.len() < 2 {
        return Err(FitError::Input(format!(
            "in-betweening needs at least 2 keys, got {}",
            keys.len()
        )));
    }
    if let Some(k) = keys.iter().find(|k| **k >= frames) {
        return Err(FitError::Input(format!(
            "key frame {k} is outside the motion (frames 0–{})",
            frames - 1
        )));
    }
    if keys.windows(2).any(|w| w[1] <= w[0]) {
        return Err(FitError::Input(format!(
            "keys must be strictly increasing: {keys:?}"
        )));
    }
    Ok(())
}

/// Makes `fitted` agree exactly with `keyed` at `keys` (same skeleton and
/// frame count), spreading each key's correction over its neighbourhood.
pub fn enforce_keys(fitted: &mut Motion, keyed: &Motion, keys: &[usize]) -> Result<()> {
    check_keys(keys, keyed.frames())?;
    if fitted.frames() != keyed.frames() || fitted.joints() != keyed.joints() {
        return Err(FitError::Input(
            "the fitted motion and the keys differ in frames or joints".into(),
        ));
    }
    let n = keyed.joints();
    // Corrections at the keys.
    let corrections: Vec<(Vec3, Vec<Quat>)> = keys
        .iter()
        .map(|&k| {
            let dt = keyed.translations[k * n] - fitted.translations[k * n];
            let dq = (0..n)
                .map(|j| keyed.rotations[k * n + j] * fitted.rotations[k * n + j].inverse())
                .collect();
            (dt, dq)
        })
        .collect();
    let apply = |m: &mut Motion, t: usize, parts: &[(usize, f32)]| {
        for &(ki, w) in parts {
            let (dt, dq) = &corrections[ki];
            m.translations[t * n] += *dt * w;
            for (j, d) in dq.iter().enumerate() {
                let q = Quat::IDENTITY.slerp(*d, w);
                m.rotations[t * n + j] = (q * m.rotations[t * n + j]).normalize();
            }
        }
    };
    for t in 0..keyed.frames() {
        let parts: Vec<(usize, f32)> = match keys.iter().position(|&k| k >= t) {
            None => vec![(keys.len() - 1, 1.0)],
            Some(0) => vec![(0, 1.0)],
            Some(i) => {
                let (a, b) = (keys[i - 1], keys[i]);
                let wb = (t - a) as f32 / (b - a) as f32;
                vec![(i - 1, 1.0 - wb), (i, wb)]
            }
        };
        apply(fitted, t, &parts);
    }
    for &k in keys {
        for j in 0..n {
            fitted.translations[k * n + j] = keyed.translations[k * n + j];
            fitted.rotations[k * n + j] = keyed.rotations[k * n + j];
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use phasemp_motion::retarget::canonical;

    fn bent(frames: usize, angle: f32) -> Motion {
        let mut m = Motion::rest(canonical::skeleton(), 30.0, frames);
        let n = m.joints();
        for t in 0..frames {
            m.translations[t * n] = Vec3::new(0.01 * t as f32, 0.9, 0.0);
            for j in 1..n {
                m.rotations[t * n + j] = Quat::from_rotation_x(angle + 0.01 * t as f32);
            }
        }
        m
    }

    #[test]
    fn keys_come_back_exactly_and_corrections_fade_between_them() {
        let keyed = bent(31, 0.3);
        let mut fitted = bent(31, 0.1);
        for t in 0..31 {
            fitted.translations[t * 21].y += 0.05;
        }
        let keys = [0, 15, 30];
        enforce_keys(&mut fitted, &keyed, &keys).unwrap();
        for &k in &keys {
            for j in 0..21 {
                assert_eq!(fitted.rotations[k * 21 + j], keyed.rotations[k * 21 + j]);
                assert_eq!(
                    fitted.translations[k * 21 + j],
                    keyed.translations[k * 21 + j]
                );
            }
        }
        // Both neighbouring keys pull every in-between frame by the same 0.2 rad
        // and 5 cm, so those frames match the keyed motion too.
        let d = fitted.rotations[7 * 21 + 3].angle_between(keyed.rotations[7 * 21 + 3]);
        assert!(d < 1e-4, "{d}");
        assert!((fitted.translations[7 * 21].y - 0.9).abs() < 1e-5);
    }

    #[test]
    fn bad_key_lists_are_typed_errors() {
        assert!(matches!(check_keys(&[3], 10), Err(FitError::Input(_))));
        assert!(matches!(check_keys(&[0, 10], 10), Err(FitError::Input(_))));
        assert!(matches!(check_keys(&[5, 2], 10), Err(FitError::Input(_))));
        assert!(check_keys(&[0, 9], 10).is_ok());
    }
}
