//! Motion between key frames: held poses and the classical in-betweening
//! curve (root LERP, local rotation SLERP). The `interp` baseline of the
//! harness and stage 1 of the fit's in-betweening use it, and so does the
//! prior's training when it learns to pull such a curve back to motion.

use crate::{rotation, Motion};

/// For frame `f`, the index (into the sorted `keys`) of the last key at or
/// before `f`, or `None` when `f` lies before the first key.
pub fn key_before(keys: &[usize], f: usize) -> Option<usize> {
    match keys.binary_search(&f) {
        Ok(i) => Some(i),
        Err(0) => None,
        Err(i) => Some(i - 1),
    }
}

/// Copies the key frames of `src` into a new motion and gives every other
/// frame the pose of the nearest key before it (after it, before the first
/// key). `keys`: sorted, non-empty, inside the motion.
pub fn hold_known(src: &Motion, keys: &[usize]) -> Motion {
    let n = src.joints();
    let mut out = src.clone();
    for f in 0..src.frames() {
        let k = keys[key_before(keys, f).unwrap_or(0)];
        if k != f {
            out.translations[f * n..(f + 1) * n].copy_from_slice(src.frame_translations(k));
            out.rotations[f * n..(f + 1) * n].copy_from_slice(src.frame_rotations(k));
        }
    }
    out
}

/// Between consecutive keys `a < f < b`, with `t = (f − a) / (b − a)`: root
/// translation `lerp(a, b, t)`, every local rotation
/// [`rotation::slerp`]`(a, b, t)` (shorter arc). Non-root translations
/// (offsets) are those of frame `a`. Frames before the first or after the
/// last key hold that key's pose; the keys come back bit for bit.
/// `keys`: sorted, non-empty, inside the motion.
pub fn interpolate(m: &Motion, keys: &[usize]) -> Motion {
    let mut out = hold_known(m, keys);
    let n = m.joints();
    for f in 0..m.frames() {
        let Some(i) = key_before(keys, f) else {
            continue;
        };
        let a = keys[i];
        let Some(&b) = keys.get(i + 1) else { continue };
        if a == f {
            continue;
        }
        let t = (f - a) as f32 / (b - a) as f32;
        out.translations[f * n] = rotation::lerp(m.translation(a, 0), m.translation(b, 0), t);
        for j in 0..n {
            out.rotations[f * n + j] = rotation::slerp(m.rotation(a, j), m.rotation(b, j), t);
        }
    }
    out
}

/// Motion warping (displacement mapping, Witkin & Popović 1995): `m` bent
/// so that it passes through `target`'s poses at `keys` and keeps its own
/// motion between them. At each key the displacement is the root
/// translation's offset `target − m` and, per joint, the local rotation
/// `Δ = q_target · q_m⁻¹`; between consecutive keys the displacement is
/// interpolated (LERP, shorter-arc SLERP) and applied (`t + d`, `Δ · q`);
/// before the first and after the last key it is that key's. Key frames are
/// `target`'s bit for bit. `m` and `target`: the same skeleton and frames;
/// `keys`: sorted, non-empty, inside the motion.
pub fn warp_to_keys(m: &Motion, target: &Motion, keys: &[usize]) -> Motion {
    let n = m.joints();
    let offsets: Vec<(glam::Vec3, Vec<glam::Quat>)> = keys
        .iter()
        .map(|&k| {
            let d = target.translation(k, 0) - m.translation(k, 0);
            let r = (0..n)
                .map(|j| (target.rotation(k, j) * m.rotation(k, j).inverse()).normalize())
                .collect();
            (d, r)
        })
        .collect();
    let mut out = m.clone();
    for f in 0..m.frames() {
        if keys.binary_search(&f).is_ok() {
            out.translations[f * n..(f + 1) * n].copy_from_slice(target.frame_translations(f));
            out.rotations[f * n..(f + 1) * n].copy_from_slice(target.frame_rotations(f));
            continue;
        }
        let (i, j, t) = match key_before(keys, f) {
            None => (0, 0, 0.0),
            Some(i) if i + 1 == keys.len() => (i, i, 0.0),
            Some(i) => (
                i,
                i + 1,
                (f - keys[i]) as f32 / (keys[i + 1] - keys[i]) as f32,
            ),
        };
        let (da, ra) = &offsets[i];
        let (db, rb) = &offsets[j];
        out.translations[f * n] += rotation::lerp(*da, *db, t);
        for k in 0..n {
            let delta = rotation::slerp(ra[k], rb[k], t);
            out.rotations[f * n + k] = (delta * m.rotation(f, k)).normalize();
        }
    }
    out
}

/// Keys every `every` frames from `first` (`first`, `first + every`, … up to
/// the last frame).
pub fn regular_keys(frames: usize, first: usize, every: usize) -> Vec<usize> {
    (first..frames).step_by(every.max(1)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::retarget::canonical;
    use crate::{Quat, Vec3};

    fn moving(frames: usize) -> Motion {
        let mut m = Motion::rest(canonical::skeleton(), 30.0, frames);
        let n = m.joints();
        for f in 0..frames {
            m.translations[f * n] = Vec3::new(f as f32 * 0.1, 1.0 + (f as f32).sin(), 0.0);
            m.rotations[f * n + 1] = Quat::from_rotation_z(0.2 * f as f32);
        }
        m
    }

    #[test]
    fn the_curve_keeps_its_keys_and_runs_straight_between_them() {
        let m = moving(21);
        let keys = regular_keys(21, 2, 8);
        assert_eq!(keys, vec![2, 10, 18]);
        let c = interpolate(&m, &keys);
        for &k in &keys {
            assert_eq!(c.translation(k, 0), m.translation(k, 0));
            assert_eq!(c.rotation(k, 1), m.rotation(k, 1));
        }
        // Halfway between keys 2 and 10: the mean root, the half-way rotation.
        let mid = (m.translation(2, 0) + m.translation(10, 0)) * 0.5;
        assert!((c.translation(6, 0) - mid).length() < 1e-5);
        let half = Quat::from_rotation_z(0.2 * 6.0);
        assert!(c.rotation(6, 1).dot(half).abs() > 1.0 - 1e-5);
        // Outside the keys the nearest key's pose is held.
        assert_eq!(c.translation(0, 0), m.translation(2, 0));
        assert_eq!(c.translation(20, 0), m.translation(18, 0));
        assert_ne!(c.translation(13, 0), m.translation(13, 0));
    }

    #[test]
    fn a_warped_motion_meets_the_keys_and_keeps_its_own_motion_between_them() {
        let m = moving(21);
        // A target: the same motion shifted and turned by amounts that differ per key.
        let mut target = m.clone();
        let n = m.joints();
        for f in 0..21 {
            target.translations[f * n] += Vec3::new(0.0, 0.0, 0.05 * f as f32);
            target.rotations[f * n + 1] = Quat::from_rotation_x(0.01 * f as f32) * m.rotation(f, 1);
        }
        let keys = vec![0, 10, 20];
        let w = warp_to_keys(&m, &target, &keys);
        for &k in &keys {
            assert_eq!(w.frame_translations(k), target.frame_translations(k));
            assert_eq!(w.frame_rotations(k), target.frame_rotations(k));
        }
        // The displacement here is linear in time, so the warp recovers the target.
        for f in 0..21 {
            assert!(
                (w.translation(f, 0) - target.translation(f, 0)).length() < 1e-5,
                "frame {f}"
            );
            assert!(
                w.rotation(f, 1).dot(target.rotation(f, 1)).abs() > 1.0 - 1e-5,
                "frame {f}"
            );
        }
        // The motion's own wobble (the root's sine) survives between the keys,
        // where the key curve would have run straight.
        let c = interpolate(&target, &keys);
        assert!((w.translation(5, 0) - c.translation(5, 0)).length() > 0.1);
    }
}
