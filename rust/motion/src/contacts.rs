//! Foot contact labels from global joint positions.
//!
//! A toe is in contact at frame `t` when its height is below [`CONTACT_HEIGHT`]
//! and its speed (distance moved since the previous frame) is below
//! [`CONTACT_SPEED`]. Frame 0 uses the speed to frame 1.

use glam::Vec3;

/// Height threshold, metres (the seed's 4 cm).
pub const CONTACT_HEIGHT: f32 = 0.04;
/// Speed threshold, metres per frame (1 cm/frame).
pub const CONTACT_SPEED: f32 = 0.01;

/// Contact labels of one joint's trajectory.
///
/// # Shapes
/// `positions`: `[frames]` global positions of the joint, metres → `[frames]`.
pub fn joint_contacts(positions: &[Vec3]) -> Vec<bool> {
    let n = positions.len();
    (0..n)
        .map(|t| {
            let speed = if n < 2 {
                0.0
            } else if t == 0 {
                positions[1].distance(positions[0])
            } else {
                positions[t].distance(positions[t - 1])
            };
            positions[t].y < CONTACT_HEIGHT && speed < CONTACT_SPEED
        })
        .collect()
}

/// Contact labels of several joints of a `[frames * joints]` position array.
///
/// Returns `[frames * feet.len()]`, frame-major.
pub fn foot_contacts(positions: &[Vec3], joints: usize, feet: &[usize]) -> Vec<bool> {
    let frames = positions.len() / joints;
    let per_foot: Vec<Vec<bool>> = feet
        .iter()
        .map(|&f| {
            let track: Vec<Vec3> = (0..frames).map(|t| positions[t * joints + f]).collect();
            joint_contacts(&track)
        })
        .collect();
    (0..frames)
        .flat_map(|t| per_foot.iter().map(move |c| c[t]))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planted_and_lifted() {
        let p = vec![
            Vec3::new(0.0, 0.01, 0.0),
            Vec3::new(0.001, 0.01, 0.0), // planted: low and slow
            Vec3::new(0.05, 0.01, 0.0),  // sliding fast: not contact
            Vec3::new(0.05, 0.10, 0.0),  // lifted
        ];
        assert_eq!(joint_contacts(&p), vec![true, true, false, false]);
    }

    #[test]
    fn several_feet_frame_major() {
        // two joints: joint 0 on the ground, joint 1 in the air
        let p = vec![Vec3::ZERO, Vec3::Y, Vec3::ZERO, Vec3::Y];
        assert_eq!(
            foot_contacts(&p, 2, &[0, 1]),
            vec![true, false, true, false]
        );
    }
}
