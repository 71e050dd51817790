//! The facing direction (heading) of a body, from joint positions.
//!
//! The heading comes from geometry, not from joint axes (Bandai's zero pose has
//! baked joint orientations, so no joint's local axis says where the body faces):
//! the body's left-to-right vectors across the hips and the shoulders,
//! `(UpperLeg_L − UpperLeg_R) + (UpperArm_L − UpperArm_R)`, crossed with up
//! (+Y) point forward; the heading is the yaw of that vector's horizontal
//! projection. Y is up, and a character facing +Z has its left at +X.

use glam::Vec3;

use crate::skeleton::Skeleton;

/// Shortest horizontal forward vector that still defines a direction, metres.
const MIN_HORIZONTAL: f32 = 1e-6;

/// Heading of one frame, radians in `(−π, π]`: the yaw about +Y that turns +Z
/// onto the body's horizontal forward direction (`atan2(f.x, f.z)`; 0 = facing
/// +Z, π/2 = facing +X).
///
/// `frame_positions`: global positions of one frame, `[joints]`, metres.
///
/// `None` when the skeleton lacks `UpperLeg_L`/`UpperLeg_R` or `frame_positions`
/// has the wrong length, or when the across vector is (nearly) vertical. The
/// shoulders are used when the skeleton has `UpperArm_L` and `UpperArm_R`.
pub fn try_heading_from_positions(frame_positions: &[Vec3], skeleton: &Skeleton) -> Option<f32> {
    if frame_positions.len() != skeleton.len() {
        return None;
    }
    let leg_l = skeleton.index_of("UpperLeg_L")?;
    let leg_r = skeleton.index_of("UpperLeg_R")?;
    let mut across = frame_positions[leg_l] - frame_positions[leg_r];
    if let (Some(l), Some(r)) = (
        skeleton.index_of("UpperArm_L"),
        skeleton.index_of("UpperArm_R"),
    ) {
        across += frame_positions[l] - frame_positions[r];
    }
    let f = across.cross(Vec3::Y);
    let f = Vec3::new(f.x, 0.0, f.z);
    (f.length() > MIN_HORIZONTAL).then(|| f.x.atan2(f.z))
}

/// [`try_heading_from_positions`], or `0.0` (facing +Z) where the heading is
/// undefined (missing joints, a vertical across vector).
pub fn heading_from_positions(frame_positions: &[Vec3], skeleton: &Skeleton) -> f32 {
    try_heading_from_positions(frame_positions, skeleton).unwrap_or(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::Joint;
    use glam::Quat;

    fn body() -> Skeleton {
        let j = |name: &str, parent, offset| Joint {
            name: name.into(),
            parent,
            offset,
            channels: vec![],
            end_site: None,
        };
        Skeleton::new(vec![
            j("Hips", None, Vec3::ZERO),
            j("UpperLeg_L", Some(0), Vec3::new(0.1, 0.0, 0.0)),
            j("UpperLeg_R", Some(0), Vec3::new(-0.1, 0.0, 0.0)),
            j("UpperArm_L", Some(0), Vec3::new(0.2, 0.5, 0.0)),
            j("UpperArm_R", Some(0), Vec3::new(-0.2, 0.5, 0.0)),
        ])
        .unwrap()
    }

    #[test]
    fn rest_faces_plus_z_and_turns_with_the_body() {
        let s = body();
        let rest = s.rest_positions();
        assert!(heading_from_positions(&rest, &s).abs() < 1e-6);
        for yaw in [0.5f32, 1.5, -2.0, 3.0] {
            let q = Quat::from_rotation_y(yaw);
            let turned: Vec<Vec3> = rest.iter().map(|p| q * *p).collect();
            let h = heading_from_positions(&turned, &s);
            let d = (h - yaw + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU)
                - std::f32::consts::PI;
            assert!(d.abs() < 1e-5, "yaw {yaw} gave {h}");
        }
    }

    #[test]
    fn degenerate_and_missing_give_none() {
        let s = body();
        let mut p = s.rest_positions();
        p[1] = Vec3::new(0.0, 1.0, 0.0);
        p[2] = Vec3::ZERO;
        p[3] = Vec3::new(0.0, 1.5, 0.0);
        p[4] = Vec3::new(0.0, 0.5, 0.0);
        assert_eq!(try_heading_from_positions(&p, &s), None);
        assert_eq!(heading_from_positions(&p, &s), 0.0);
        assert_eq!(try_heading_from_positions(&p[..3], &s), None);
    }
}
