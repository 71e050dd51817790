//! Local rotations read off global joint positions (swing IK), so that a
//! window observed as 3D positions (markers, trackers, a lifted video) gets a
//! classical fill like a window observed as rotations.
//!
//! Per frame, in the skeleton's order (parents first):
//! * the Hips' global rotation turns the rest pose's up vector (Hips → the
//!   first seen of Spine, Chest, Neck, Head) and across vector (right → left,
//!   summed over the seen pairs of thighs, upper arms and shoulders, else of
//!   hands and feet, whose forward swings partly cancel) onto the observed
//!   ones; with no up vector seen, the rest's is kept (a turn about the
//!   vertical);
//! * the Chest's likewise from Neck and the shoulders when they are seen;
//! * every other joint that is seen with its chain child seen gets the
//!   smallest turn that points its bone at the child (no twist);
//! * anything else keeps its rest rotation and is marked unobserved.
//!
//! Leaves (Head, Hands, Toes) have no child, so their rotations are never
//! read off positions.

use glam::{Mat3, Quat, Vec3};
use phasemp_motion::retarget::canonical;
use phasemp_motion::Motion;

use crate::observed::JOINTS;

/// Joints the Hips' up vector is read from, nearest first.
const UP_CHAIN: [usize; 4] = [1, 2, 3, 4];
/// Left/right pairs the Hips' across vector is read from: the first group
/// with a pair seen (thighs, rigid with the Hips; upper arms and shoulders;
/// hands and feet).
const ACROSS_GROUPS: [&[(usize, usize)]; 3] =
    [&[(13, 17)], &[(6, 10), (5, 9)], &[(8, 12), (15, 19)]];
/// The child a joint's bone points at (`None` for leaves).
const CHAIN_CHILD: [Option<usize>; JOINTS] = [
    None,     // Hips: from its frame
    Some(2),  // Spine → Chest
    Some(3),  // Chest → Neck
    Some(4),  // Neck → Head
    None,     // Head
    Some(6),  // Shoulder_L → UpperArm_L
    Some(7),  // UpperArm_L → LowerArm_L
    Some(8),  // LowerArm_L → Hand_L
    None,     // Hand_L
    Some(10), // Shoulder_R
    Some(11), // UpperArm_R
    Some(12), // LowerArm_R
    None,     // Hand_R
    Some(14), // UpperLeg_L → LowerLeg_L
    Some(15), // LowerLeg_L → Foot_L
    Some(16), // Foot_L → Toes_L
    None,     // Toes_L
    Some(18), // UpperLeg_R
    Some(19), // LowerLeg_R
    Some(20), // Foot_R
    None,     // Toes_R
];

/// A window's poses read off positions.
#[derive(Clone, Debug)]
pub struct PositionPose {
    /// On [`canonical::skeleton`]; the Hips at their observed positions (zero where unseen).
    pub motion: Motion,
    /// `[frames * JOINTS]`: the rotation was read off seen positions.
    pub rotation_seen: Vec<bool>,
    /// `[frames]`: the Hips position is seen.
    pub root_seen: Vec<bool>,
}

/// The rotation matrix whose columns are the orthonormal frame of `up` and `across`.
fn frame(up: Vec3, across: Vec3) -> Option<Mat3> {
    let y = up.try_normalize()?;
    let x = (across - y * across.dot(y)).try_normalize()?;
    Some(Mat3::from_cols(x, y, x.cross(y)))
}

/// The rotation taking (`rest_up`, `rest_across`) onto (`up`, `across`).
fn two_vector_turn(rest_up: Vec3, rest_across: Vec3, up: Vec3, across: Vec3) -> Option<Quat> {
    let a = frame(rest_up, rest_across)?;
    let b = frame(up, across)?;
    Some(Quat::from_mat3(&(b * a.transpose())).normalize())
}

/// The seen pairs of the first group of [`ACROSS_GROUPS`] that has one.
fn across_pairs(seen: &dyn Fn(usize) -> bool) -> Vec<(usize, usize)> {
    ACROSS_GROUPS
        .iter()
        .map(|g| {
            g.iter()
                .copied()
                .filter(|&(l, r)| seen(l) && seen(r))
                .collect::<Vec<_>>()
        })
        .find(|g| !g.is_empty())
        .unwrap_or_default()
}

fn across(p: &[Vec3], pairs: &[(usize, usize)]) -> Option<Vec3> {
    let v: Vec3 = pairs.iter().map(|&(l, r)| p[l] - p[r]).sum();
    (v.length_squared() > 1e-8).then_some(v)
}

/// Reads poses off `positions` (`[frames * JOINTS]` global, metres, canonical
/// joint order) where `seen` (`[frames * JOINTS]`) marks them observed.
pub fn pose_from_positions(positions: &[Vec3], seen: &[bool], fps: f32) -> PositionPose {
    let skeleton = canonical::skeleton();
    let frames = seen.len() / JOINTS;
    let offsets = skeleton.rest_translations();
    let rest = skeleton.rest_positions();
    let mut motion = Motion::rest(skeleton.clone(), fps, frames);
    let mut rotation_seen = vec![false; frames * JOINTS];
    let mut root_seen = vec![false; frames];
    for f in 0..frames {
        let p = &positions[f * JOINTS..(f + 1) * JOINTS];
        let s = |j: usize| seen[f * JOINTS + j];
        let mut global = [Quat::IDENTITY; JOINTS];
        if s(0) {
            root_seen[f] = true;
            motion.translations[f * JOINTS] = p[0];
            let pairs = across_pairs(&s);
            let (obs_across, rest_across) = (across(p, &pairs), across(&rest, &pairs));
            let up = UP_CHAIN.iter().find(|&&k| s(k));
            let turn = match (obs_across, rest_across, up) {
                (Some(a), Some(ra), Some(&k)) => {
                    two_vector_turn(rest[k] - rest[0], ra, p[k] - p[0], a)
                }
                (Some(a), Some(ra), None) => two_vector_turn(Vec3::Y, ra, Vec3::Y, a),
                _ => None,
            };
            if let Some(q) = turn {
                global[0] = q;
                rotation_seen[f * JOINTS] = true;
            }
        }
        for j in 1..JOINTS {
            let parent = canonical::PARENTS[j].expect("only the Hips have no parent");
            let gp = global[parent];
            let mut g = gp;
            let mut read = false;
            if let Some(c) = CHAIN_CHILD[j] {
                if s(j) && s(c) {
                    let want = p[c] - p[j];
                    let now = gp * offsets[c];
                    if let (Some(w), Some(n)) = (want.try_normalize(), now.try_normalize()) {
                        g = Quat::from_rotation_arc(n, w) * gp;
                        read = true;
                        // The Chest: also turn about the bone to put the shoulders across.
                        if j == 2 && s(5) && s(9) {
                            let rest_across = gp * (offsets[5] - offsets[9]);
                            if let Some(q) = two_vector_turn(now, rest_across, want, p[5] - p[9]) {
                                g = q * gp;
                            }
                        }
                    }
                }
            }
            global[j] = g;
            if read {
                motion.rotations[f * JOINTS + j] = (gp.inverse() * g).normalize();
                rotation_seen[f * JOINTS + j] = true;
            }
        }
        motion.rotations[f * JOINTS] = global[0];
    }
    PositionPose {
        motion,
        rotation_seen,
        root_seen,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::masks::random_turn;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn posed(frames: usize, seed: u64) -> Motion {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut m = Motion::rest(canonical::skeleton(), 30.0, frames);
        for f in 0..frames {
            m.translations[f * JOINTS] = Vec3::new(0.3 * f as f32, 0.9, -0.2);
            for j in 0..JOINTS {
                m.rotations[f * JOINTS + j] = random_turn(&mut rng, 0.5);
            }
        }
        m
    }

    #[test]
    fn every_bone_with_a_seen_child_points_where_the_positions_do() {
        let m = posed(4, 1);
        let p = m.global_positions();
        let pose = pose_from_positions(&p, &vec![true; p.len()], 30.0);
        let q = pose.motion.global_positions();
        for f in 0..4 {
            assert!(pose.root_seen[f]);
            for j in 0..JOINTS {
                // Every position is reproduced: bones point right and lengths are the skeleton's.
                let e = (q[f * JOINTS + j] - p[f * JOINTS + j]).length();
                assert!(e < 1e-3, "frame {f} joint {j}: {e} m");
                assert_eq!(
                    pose.rotation_seen[f * JOINTS + j],
                    CHAIN_CHILD[j].is_some() || j == 0
                );
            }
        }
    }

    #[test]
    fn unseen_legs_keep_the_rest_pose_and_are_marked_unobserved() {
        let m = posed(2, 2);
        let p = m.global_positions();
        let mut seen = vec![true; p.len()];
        for f in 0..2 {
            for j in crate::masks::LEGS {
                seen[f * JOINTS + j] = false;
            }
        }
        let pose = pose_from_positions(&p, &seen, 30.0);
        for f in 0..2 {
            assert!(
                pose.rotation_seen[f * JOINTS],
                "the Hips from the spine and the shoulders"
            );
            for j in crate::masks::LEGS {
                assert!(!pose.rotation_seen[f * JOINTS + j]);
                assert_eq!(pose.motion.rotation(f, j), Quat::IDENTITY);
            }
        }
    }

    #[test]
    fn sparse_trackers_give_a_turned_root_and_nothing_else() {
        let m = posed(1, 3);
        let p = m.global_positions();
        let mut seen = vec![false; p.len()];
        for j in [0, 4, 8, 12, 15, 19] {
            seen[j] = true;
        }
        let pose = pose_from_positions(&p, &seen, 30.0);
        assert!(pose.root_seen[0] && pose.rotation_seen[0]);
        assert_eq!(pose.rotation_seen.iter().filter(|&&s| s).count(), 1);
        assert_eq!(pose.motion.translation(0, 0), p[0]);
    }
}
