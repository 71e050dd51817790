//! A blend of two motions of the same skeleton and length.

use glam::Quat;

use crate::error::{MotionError, Result};
use crate::rotation::{lerp, slerp};
use crate::Motion;

/// `a` moved the share `t` (0: `a`, 1: `b`) of the way to `b`: root
/// positions by LERP, every joint's *global* rotation by SLERP, turned back
/// into local ones on `a`'s side of the sphere (other joints' offsets are
/// `a`'s). Global, not local: where two motions twist a bone and untwist its
/// child in opposite ways, a local blend bends the chain; a global one keeps
/// every bone between the two motions' directions, so joint positions land
/// between theirs.
///
/// Fails when the two differ in joints or frames.
pub fn blend_global(a: &Motion, b: &Motion, t: f32) -> Result<Motion> {
    if a.joints() != b.joints() || a.frames() != b.frames() {
        return Err(MotionError::Invalid(format!(
            "blend of motions of {} and {} joints, {} and {} frames",
            a.joints(),
            b.joints(),
            a.frames(),
            b.frames()
        )));
    }
    let mut out = a.clone();
    let n = a.joints();
    let (ga, gb) = (a.global_rotations(), b.global_rotations());
    for f in 0..a.frames() {
        let mean: Vec<Quat> = (0..n)
            .map(|j| slerp(ga[f * n + j], gb[f * n + j], t))
            .collect();
        for (j, joint) in a.skeleton.joints.iter().enumerate() {
            let i = f * n + j;
            let local = match joint.parent {
                None => {
                    out.translations[i] = lerp(a.translations[i], b.translations[i], t);
                    mean[j]
                }
                Some(p) => (mean[p].inverse() * mean[j]).normalize(),
            };
            // `a`'s sign: a fit that optimises rotations frame to frame reads
            // q and −q as a full turn apart.
            out.rotations[i] = if local.dot(a.rotations[i]) < 0.0 {
                -local
            } else {
                local
            };
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::retarget::canonical;
    use glam::Vec3;

    fn bent(angle: f32) -> Motion {
        let mut m = Motion::rest(canonical::skeleton(), 30.0, 3);
        let n = m.joints();
        for f in 0..3 {
            m.rotations[f * n + 1] = Quat::from_rotation_x(angle);
            m.translations[f * n] += Vec3::new(angle, 0.0, 0.0);
        }
        m
    }

    #[test]
    fn the_ends_are_the_motions_and_the_middle_is_between() {
        let (a, b) = (bent(0.0), bent(0.8));
        let at = |t| blend_global(&a, &b, t).unwrap();
        let close = |x: &Motion, y: &Motion| {
            x.global_positions()
                .iter()
                .zip(y.global_positions())
                .all(|(p, q)| (*p - q).length() < 1e-5)
        };
        assert!(close(&at(0.0), &a));
        assert!(close(&at(1.0), &b));
        assert!(
            close(&at(0.25), &bent(0.2)),
            "a quarter of the way is a quarter of the angle"
        );
        assert!(blend_global(&a, &Motion::rest(canonical::skeleton(), 30.0, 4), 0.5).is_err());
    }
}
