//! Forward kinematics: local transforms to global positions and rotations.

use glam::{Quat, Vec3};

use crate::skeleton::Skeleton;

/// Global transforms of one frame.
///
/// # Shapes
/// `positions`, `rotations`: `[joints]`; metres, unit quaternions.
#[derive(Clone, Debug, PartialEq)]
pub struct GlobalPose {
    pub positions: Vec<Vec3>,
    pub rotations: Vec<Quat>,
}

/// FK of one frame: `G_j = G_parent · L_j`, `P_j = P_parent + G_parent · t_j`.
pub fn forward(skeleton: &Skeleton, translations: &[Vec3], rotations: &[Quat]) -> GlobalPose {
    let n = skeleton.len();
    let mut positions = vec![Vec3::ZERO; n];
    let mut globals = vec![Quat::IDENTITY; n];
    forward_into(
        skeleton,
        translations,
        rotations,
        &mut positions,
        &mut globals,
    );
    GlobalPose {
        positions,
        rotations: globals,
    }
}

/// FK into caller-provided buffers (no allocation), `[joints]` each.
pub fn forward_into(
    skeleton: &Skeleton,
    translations: &[Vec3],
    rotations: &[Quat],
    positions: &mut [Vec3],
    globals: &mut [Quat],
) {
    for (j, joint) in skeleton.joints.iter().enumerate() {
        match joint.parent {
            None => {
                positions[j] = translations[j];
                globals[j] = rotations[j];
            }
            Some(p) => {
                positions[j] = positions[p] + globals[p] * translations[j];
                globals[j] = (globals[p] * rotations[j]).normalize();
            }
        }
    }
}

/// Inverse of FK for rotations: local rotations from global ones, `[joints]`.
pub fn local_from_global(skeleton: &Skeleton, globals: &[Quat]) -> Vec<Quat> {
    skeleton
        .joints
        .iter()
        .enumerate()
        .map(|(j, joint)| match joint.parent {
            None => globals[j],
            Some(p) => (globals[p].inverse() * globals[j]).normalize(),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::Joint;

    fn chain() -> Skeleton {
        let j = |name: &str, parent, offset| Joint {
            name: name.into(),
            parent,
            offset,
            channels: vec![],
            end_site: None,
        };
        Skeleton::new(vec![
            j("root", None, Vec3::ZERO),
            j("a", Some(0), Vec3::new(0.0, 1.0, 0.0)),
            j("b", Some(1), Vec3::new(0.0, 1.0, 0.0)),
        ])
        .unwrap()
    }

    #[test]
    fn hand_computed_pose() {
        let s = chain();
        let t = vec![Vec3::new(1.0, 0.0, 0.0), Vec3::Y, Vec3::Y];
        // Root turns 90° about Z: +Y goes to −X. Joint a turns another 90° about Z.
        let r = vec![
            Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
            Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
            Quat::IDENTITY,
        ];
        let g = forward(&s, &t, &r);
        let expect = [
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(0.0, -1.0, 0.0),
        ];
        for (p, e) in g.positions.iter().zip(expect) {
            assert!((*p - e).length() < 1e-6, "{p} vs {e}");
        }
        assert!(
            g.rotations[2]
                .dot(Quat::from_rotation_z(std::f32::consts::PI))
                .abs()
                > 0.99999
        );
    }

    #[test]
    fn local_global_round_trip() {
        let s = chain();
        let r = vec![
            Quat::from_rotation_x(0.3),
            Quat::from_rotation_y(-0.7),
            Quat::from_rotation_z(1.1),
        ];
        let g = forward(&s, &s.rest_translations(), &r);
        let back = local_from_global(&s, &g.rotations);
        for (a, b) in back.iter().zip(&r) {
            assert!(a.dot(*b).abs() > 1.0 - 1e-6);
        }
    }
}
