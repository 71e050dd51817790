//! Rotation conversions: quaternion ⇄ 6D, axis-angle, matrix and Euler angles in
//! any channel order; sign continuity; interpolation.
//!
//! Conventions: unit quaternions (glam, `w` last in memory), radians, column
//! vectors (a rotation `q` maps a local vector `v` to `q * v`).

use glam::{EulerRot, Mat3, Quat, Vec3};
use serde::{Deserialize, Serialize};

/// Euler angle order, as BVH channels list it: `ZXY` means
/// `R = Rz(a0) · Rx(a1) · Ry(a2)` (intrinsic rotations in the listed order).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum EulerOrder {
    XYZ,
    XZY,
    YXZ,
    YZX,
    ZXY,
    ZYX,
}

impl EulerOrder {
    pub const ALL: [EulerOrder; 6] = [
        EulerOrder::XYZ,
        EulerOrder::XZY,
        EulerOrder::YXZ,
        EulerOrder::YZX,
        EulerOrder::ZXY,
        EulerOrder::ZYX,
    ];

    /// From the axis indices of the rotation channels in file order (0 = X).
    pub fn from_axes(axes: &[usize]) -> Option<EulerOrder> {
        Some(match axes {
            [0, 1, 2] => EulerOrder::XYZ,
            [0, 2, 1] => EulerOrder::XZY,
            [1, 0, 2] => EulerOrder::YXZ,
            [1, 2, 0] => EulerOrder::YZX,
            [2, 0, 1] => EulerOrder::ZXY,
            [2, 1, 0] => EulerOrder::ZYX,
            _ => return None,
        })
    }

    /// Axis indices in order.
    pub fn axes(self) -> [usize; 3] {
        match self {
            EulerOrder::XYZ => [0, 1, 2],
            EulerOrder::XZY => [0, 2, 1],
            EulerOrder::YXZ => [1, 0, 2],
            EulerOrder::YZX => [1, 2, 0],
            EulerOrder::ZXY => [2, 0, 1],
            EulerOrder::ZYX => [2, 1, 0],
        }
    }

    fn glam(self) -> EulerRot {
        match self {
            EulerOrder::XYZ => EulerRot::XYZ,
            EulerOrder::XZY => EulerRot::XZY,
            EulerOrder::YXZ => EulerRot::YXZ,
            EulerOrder::YZX => EulerRot::YZX,
            EulerOrder::ZXY => EulerRot::ZXY,
            EulerOrder::ZYX => EulerRot::ZYX,
        }
    }
}

/// Rotation about one axis (0 = X, 1 = Y, 2 = Z) by `angle` radians.
pub fn axis_rotation(axis: usize, angle: f32) -> Quat {
    match axis {
        0 => Quat::from_rotation_x(angle),
        1 => Quat::from_rotation_y(angle),
        _ => Quat::from_rotation_z(angle),
    }
}

/// Quaternion from Euler angles (radians) given in the order's sequence.
pub fn from_euler(order: EulerOrder, angles: [f32; 3]) -> Quat {
    let [a, b, c] = order.axes();
    axis_rotation(a, angles[0]) * axis_rotation(b, angles[1]) * axis_rotation(c, angles[2])
}

/// Euler angles (radians) in the order's sequence; the inverse of [`from_euler`].
pub fn to_euler(order: EulerOrder, q: Quat) -> [f32; 3] {
    let (a, b, c) = q.normalize().to_euler(order.glam());
    [a, b, c]
}

/// The 6D representation (Zhou et al. 2019): the first two columns of the
/// rotation matrix, `[c0.x, c0.y, c0.z, c1.x, c1.y, c1.z]`.
pub fn to_6d(q: Quat) -> [f32; 6] {
    let m = Mat3::from_quat(q);
    [
        m.x_axis.x, m.x_axis.y, m.x_axis.z, m.y_axis.x, m.y_axis.y, m.y_axis.z,
    ]
}

/// Quaternion from a (not necessarily orthonormal) 6D vector by Gram–Schmidt.
pub fn from_6d(v: [f32; 6]) -> Quat {
    let a = Vec3::new(v[0], v[1], v[2]);
    let b = Vec3::new(v[3], v[4], v[5]);
    let x = a.normalize_or(Vec3::X);
    let y = (b - x * x.dot(b)).normalize_or(x.any_orthonormal_vector());
    let z = x.cross(y);
    Quat::from_mat3(&Mat3::from_cols(x, y, z)).normalize()
}

/// Axis-angle as a scaled axis (direction = axis, length = angle in radians).
pub fn to_axis_angle(q: Quat) -> Vec3 {
    // Take the short way round so that the angle lies in [0, π].
    let q = if q.w < 0.0 { -q } else { q };
    q.to_scaled_axis()
}

pub fn from_axis_angle(v: Vec3) -> Quat {
    Quat::from_scaled_axis(v)
}

/// Flips quaternion signs in place so that consecutive entries of a series lie in
/// the same hemisphere (`dot ≥ 0`). `stride` is the distance between consecutive
/// frames of one joint (the joint count for `[frames * joints]` storage).
pub fn make_continuous(series: &mut [Quat], stride: usize) {
    for i in stride..series.len() {
        if series[i].dot(series[i - stride]) < 0.0 {
            series[i] = -series[i];
        }
    }
}

/// Spherical interpolation along the shorter arc.
pub fn slerp(a: Quat, b: Quat, t: f32) -> Quat {
    let b = if a.dot(b) < 0.0 { -b } else { b };
    a.slerp(b, t).normalize()
}

pub fn lerp(a: Vec3, b: Vec3, t: f32) -> Vec3 {
    a + (b - a) * t
}

/// Heading (rotation about +Y) of a rotation: the yaw that turns +Z onto the
/// horizontal projection of `q · (+Z)`. Radians.
pub fn heading_angle(q: Quat) -> f32 {
    let f = q * Vec3::Z;
    f.x.atan2(f.z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn random_quat(rng: &mut impl Rng) -> Quat {
        let v = Vec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        Quat::from_scaled_axis(v * 2.5)
    }

    fn same_rotation(a: Quat, b: Quat) -> bool {
        a.dot(b).abs() > 1.0 - 1e-5
    }

    #[test]
    fn euler_round_trip_every_order() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        for order in EulerOrder::ALL {
            for _ in 0..200 {
                let q = random_quat(&mut rng);
                let e = to_euler(order, q);
                assert!(same_rotation(from_euler(order, e), q), "{order:?}");
            }
        }
    }

    #[test]
    fn euler_matches_hand_composition() {
        // ZXY with 90° about Z only: X axis goes to Y.
        let q = from_euler(EulerOrder::ZXY, [90f32.to_radians(), 0.0, 0.0]);
        assert!((q * Vec3::X - Vec3::Y).length() < 1e-6);
        // ZXY = Rz · Rx · Ry: applying to a vector, Ry acts first.
        let q = from_euler(
            EulerOrder::ZXY,
            [90f32.to_radians(), 0.0, 90f32.to_radians()],
        );
        // Ry(90) maps Z → X; Rz(90) maps X → Y.
        assert!((q * Vec3::Z - Vec3::Y).length() < 1e-6);
    }

    #[test]
    fn six_d_round_trip_and_gram_schmidt() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        for _ in 0..200 {
            let q = random_quat(&mut rng);
            assert!(same_rotation(from_6d(to_6d(q)), q));
            // Scaling and skewing the second column keeps the rotation.
            let mut v = to_6d(q);
            for k in 0..3 {
                v[k] *= 3.0;
                v[3 + k] = v[3 + k] * 0.5 + v[k] * 0.1;
            }
            assert!(same_rotation(from_6d(v), q));
        }
    }

    #[test]
    fn axis_angle_round_trip() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for _ in 0..200 {
            let q = random_quat(&mut rng);
            let v = to_axis_angle(q);
            assert!(v.length() <= std::f32::consts::PI + 1e-5);
            assert!(same_rotation(from_axis_angle(v), q));
        }
    }

    #[test]
    fn continuity_flips_signs() {
        let a = Quat::from_rotation_y(0.1);
        let mut s = vec![a, -Quat::from_rotation_y(0.2), Quat::from_rotation_y(0.3)];
        make_continuous(&mut s, 1);
        assert!(s.windows(2).all(|w| w[0].dot(w[1]) > 0.0));
    }

    #[test]
    fn slerp_takes_short_arc() {
        let a = Quat::from_rotation_y(0.0);
        let b = -Quat::from_rotation_y(1.0);
        let m = slerp(a, b, 0.5);
        assert!(same_rotation(m, Quat::from_rotation_y(0.5)));
    }

    #[test]
    fn heading_of_yaw() {
        let q = Quat::from_rotation_y(0.7) * Quat::from_rotation_x(0.3);
        assert!((heading_angle(q) - 0.7).abs() < 1e-5);
    }
}
