//! The per-frame state `x_t` the prior predicts (DESIGN.md, "Where the
//! appendix is silent"), on the canonical skeleton at the model's frame rate.
//!
//! Everything is expressed in the root's *heading frame* `H_t` of frame `t`:
//! the yaw `θ_t = heading_angle(R_hips)` of the Hips' global rotation (the
//! canonical rest faces +Z, so this is the direction the pelvis faces), with
//! its origin on the ground below the Hips.
//!
//! | slice | size | what | unit |
//! |---|---|---|---|
//! | [`ROOT_HEIGHT`] | 1 | Hips height above the ground (y) | m |
//! | [`ROOT_VELOCITY`] | 3 | Hips velocity `(p_t − p_{t−1})·fps`, in `H_t` | m/s |
//! | [`YAW_RATE`] | 1 | `wrap(θ_t − θ_{t−1})·fps` | rad/s |
//! | [`ROOT_ROTATION`] | 6 | `H_t⁻¹·R_hips`, 6D | — |
//! | [`LOCAL_ROTATIONS`] | 120 | local rotations of the 20 other joints, 6D | — |
//! | [`POSITIONS`] | 63 | global joint positions relative to the ground point, in `H_t` | m |
//! | [`VELOCITIES`] | 63 | global joint velocities, in `H_t` | m/s |
//!
//! [`STATE_DIM`] = 257. Frame 0 takes frame 1's velocities (a forward
//! difference). Foot contacts are not part of the state: the decoder predicts
//! them ([`CONTACT_JOINTS`]) and the labels come from
//! [`phasemp_motion::contacts`].
//!
//! [`decode`] turns states back into a [`Motion`]: it integrates the heading
//! and the ground position from the velocities, takes the height as is, and
//! the rotations from the 6D slices; bone lengths are the skeleton's, so FK
//! keeps them exact. The position and velocity slices are what the network
//! reads and the optimisation aligns; they are not needed to rebuild the pose.

use std::ops::Range;
use std::sync::Arc;

use glam::{Quat, Vec3};
use phasemp_motion::contacts::foot_contacts;
use phasemp_motion::retarget::canonical;
use phasemp_motion::rotation::{from_6d, heading_angle, to_6d};
use phasemp_motion::{Motion, Skeleton};

use crate::error::{PriorError, Result};

/// Joints of the canonical skeleton.
pub const JOINTS: usize = 21;
pub const ROOT_HEIGHT: Range<usize> = 0..1;
pub const ROOT_VELOCITY: Range<usize> = 1..4;
pub const YAW_RATE: Range<usize> = 4..5;
pub const ROOT_ROTATION: Range<usize> = 5..11;
pub const LOCAL_ROTATIONS: Range<usize> = 11..131;
pub const POSITIONS: Range<usize> = 131..194;
pub const VELOCITIES: Range<usize> = 194..257;
/// Values per frame.
pub const STATE_DIM: usize = 257;
/// Joints whose contact the decoder predicts (toes: the joints that touch the ground).
pub const CONTACT_JOINTS: [&str; 2] = ["Toes_L", "Toes_R"];
/// Contact outputs of the decoder.
pub const CONTACTS: usize = CONTACT_JOINTS.len();

/// A description of the layout, stored with the weights so that a model made
/// for another layout is refused.
pub fn layout_signature() -> String {
    format!(
        "state v1 (contacts: toes within 4 cm of their planted height {PLANTED_TOE_HEIGHT} m): height {ROOT_HEIGHT:?}, root velocity {ROOT_VELOCITY:?}, yaw rate {YAW_RATE:?}, \
         root rotation 6D {ROOT_ROTATION:?}, local rotations 6D {LOCAL_ROTATIONS:?}, positions {POSITIONS:?}, \
         velocities {VELOCITIES:?}; heading frame of the Hips; contacts {CONTACT_JOINTS:?}; joints {}",
        canonical::JOINT_NAMES.join(",")
    )
}

/// States of consecutive frames: `[frames * STATE_DIM]`, frame-major.
#[derive(Clone, Debug, PartialEq)]
pub struct States {
    pub fps: f32,
    pub values: Vec<f32>,
}

impl States {
    pub fn frames(&self) -> usize {
        self.values.len() / STATE_DIM
    }

    pub fn frame(&self, t: usize) -> &[f32] {
        &self.values[t * STATE_DIM..(t + 1) * STATE_DIM]
    }
}

/// Where the first frame of a state sequence stands in the world: the Hips'
/// ground point `(x, z)` and heading. [`decode`] starts from it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// Hips position on the ground plane, `(x, 0, z)`, metres.
    pub ground: Vec3,
    /// Heading, radians.
    pub heading: f32,
}

fn yaw(angle: f32) -> Quat {
    Quat::from_rotation_y(angle)
}

fn wrap_angle(a: f32) -> f32 {
    let tau = std::f32::consts::TAU;
    let mut a = (a + std::f32::consts::PI).rem_euclid(tau) - std::f32::consts::PI;
    if a <= -std::f32::consts::PI {
        a += tau;
    }
    a
}

/// Checks that `motion` is on the canonical skeleton (joint names and order).
pub fn check_skeleton(skeleton: &Skeleton) -> Result<()> {
    let names: Vec<&str> = skeleton.names().collect();
    if names != canonical::JOINT_NAMES {
        return Err(PriorError::Skeleton(format!(
            "the prior works on the canonical 21-joint skeleton ({}...); this motion has {} joints ({}...). \
             Map it first (phasemp_motion::retarget::to_canonical)",
            canonical::JOINT_NAMES[..4].join(", "),
            names.len(),
            names.iter().take(4).copied().collect::<Vec<_>>().join(", ")
        )));
    }
    Ok(())
}

/// The state of every frame of `motion` (canonical skeleton, ≥ 2 frames), and
/// where its first frame stands.
pub fn encode(motion: &Motion) -> Result<(States, Placement)> {
    check_skeleton(&motion.skeleton)?;
    let frames = motion.frames();
    if frames < 2 {
        return Err(PriorError::Data(format!(
            "a state needs at least 2 frames (velocities); the motion has {frames}"
        )));
    }
    let fps = motion.fps;
    let positions = motion.global_positions(); // [frames * 21]
    let globals = motion.global_rotations();
    let headings: Vec<f32> = (0..frames)
        .map(|t| heading_angle(globals[t * JOINTS]))
        .collect();
    let mut values = vec![0.0f32; frames * STATE_DIM];
    for t in 0..frames {
        // Velocities: backward differences; frame 0 takes frame 1's.
        let (a, b) = if t == 0 { (0, 1) } else { (t - 1, t) };
        let h_inv = yaw(headings[t]).inverse();
        let root = positions[t * JOINTS];
        let ground = Vec3::new(root.x, 0.0, root.z);
        let x = &mut values[t * STATE_DIM..(t + 1) * STATE_DIM];
        x[ROOT_HEIGHT.start] = root.y;
        let v = h_inv * ((positions[b * JOINTS] - positions[a * JOINTS]) * fps);
        x[ROOT_VELOCITY].copy_from_slice(&v.to_array());
        x[YAW_RATE.start] = wrap_angle(headings[b] - headings[a]) * fps;
        x[ROOT_ROTATION].copy_from_slice(&to_6d(h_inv * globals[t * JOINTS]));
        for j in 1..JOINTS {
            let r = LOCAL_ROTATIONS.start + (j - 1) * 6;
            x[r..r + 6].copy_from_slice(&to_6d(motion.rotation(t, j)));
        }
        for j in 0..JOINTS {
            let p = h_inv * (positions[t * JOINTS + j] - ground);
            let o = POSITIONS.start + 3 * j;
            x[o..o + 3].copy_from_slice(&p.to_array());
            let v = h_inv * ((positions[b * JOINTS + j] - positions[a * JOINTS + j]) * fps);
            let o = VELOCITIES.start + 3 * j;
            x[o..o + 3].copy_from_slice(&v.to_array());
        }
    }
    let root = positions[0];
    Ok((
        States { fps, values },
        Placement {
            ground: Vec3::new(root.x, 0.0, root.z),
            heading: headings[0],
        },
    ))
}

/// Height of a planted toe joint on the canonical (Bandai) skeleton, metres:
/// the toe joint sits at the ball of the foot, 4.2 cm above the floor when the
/// foot is flat (the minimum `Toes_L` height is 0.042 in every val clip
/// measured).
pub const PLANTED_TOE_HEIGHT: f32 = 0.042;

/// Foot contact labels of `motion` (canonical skeleton), `[frames * CONTACTS]`
/// as 0/1: the seed's rule (below 4 cm, slower than 1 cm/frame,
/// [`phasemp_motion::contacts`]) applied to the toe's height above its planted
/// height [`PLANTED_TOE_HEIGHT`]. Measured from the floor, as the benchmark's
/// foot-skating metric does, Bandai's toes would almost never be in contact
/// (they rest at 4.2 cm) and the labels would say nothing.
pub fn contact_labels(motion: &Motion) -> Result<Vec<f32>> {
    check_skeleton(&motion.skeleton)?;
    let feet: Vec<usize> = CONTACT_JOINTS
        .iter()
        .map(|n| {
            motion
                .skeleton
                .index_of(n)
                .expect("canonical skeleton has the toes")
        })
        .collect();
    let positions: Vec<Vec3> = motion
        .global_positions()
        .into_iter()
        .map(|p| p - Vec3::Y * PLANTED_TOE_HEIGHT)
        .collect();
    Ok(foot_contacts(&positions, JOINTS, &feet)
        .into_iter()
        .map(|c| c as u8 as f32)
        .collect())
}

/// Rebuilds a motion on `skeleton` (canonical) from states, starting at
/// `start`. Frame `t ≥ 1` turns the heading by `yaw_rate_t / fps` and moves the
/// ground point by `H_t·v_t / fps`.
pub fn decode(states: &States, start: Placement, skeleton: Arc<Skeleton>) -> Result<Motion> {
    check_skeleton(&skeleton)?;
    let frames = states.frames();
    let fps = states.fps;
    let rest = skeleton.rest_translations();
    let mut translations = Vec::with_capacity(frames * JOINTS);
    let mut rotations = Vec::with_capacity(frames * JOINTS);
    let (mut ground, mut heading) = (start.ground, start.heading);
    for t in 0..frames {
        let x = states.frame(t);
        if t > 0 {
            heading = wrap_angle(heading + x[YAW_RATE.start] / fps);
            let v = yaw(heading) * Vec3::from_slice(&x[ROOT_VELOCITY]);
            ground += Vec3::new(v.x, 0.0, v.z) / fps;
        }
        let six = |r: Range<usize>| -> [f32; 6] { x[r].try_into().expect("6 values") };
        translations.push(Vec3::new(ground.x, x[ROOT_HEIGHT.start], ground.z));
        rotations.push(yaw(heading) * from_6d(six(ROOT_ROTATION)));
        for j in 1..JOINTS {
            let r = LOCAL_ROTATIONS.start + (j - 1) * 6;
            translations.push(rest[j]);
            rotations.push(from_6d(six(r..r + 6)));
        }
    }
    Ok(Motion::new(skeleton, fps, translations, rotations)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use phasemp_motion::retarget::canonical;

    /// A canonical-skeleton motion that walks a curve, turns and bends.
    pub(crate) fn turning_motion(frames: usize) -> Motion {
        let skeleton = canonical::skeleton();
        let mut m = Motion::rest(skeleton.clone(), 30.0, frames);
        for t in 0..frames {
            let s = t as f32 / 30.0;
            let heading = 0.6 * s + 0.3;
            m.translations[t * JOINTS] =
                Vec3::new(1.2 * s.sin(), 0.93 + 0.02 * (6.0 * s).sin(), 0.8 * s);
            m.rotations[t * JOINTS] = yaw(heading) * Quat::from_rotation_x(0.1 * (3.0 * s).sin());
            for j in 1..JOINTS {
                m.rotations[t * JOINTS + j] = Quat::from_euler(
                    glam::EulerRot::XYZ,
                    0.3 * (2.0 * s + j as f32).sin(),
                    0.2 * (1.5 * s).cos(),
                    0.1 * j as f32 * s.sin(),
                );
            }
        }
        m
    }

    #[test]
    fn the_layout_covers_every_value_once() {
        let ranges = [
            ROOT_HEIGHT,
            ROOT_VELOCITY,
            YAW_RATE,
            ROOT_ROTATION,
            LOCAL_ROTATIONS,
            POSITIONS,
            VELOCITIES,
        ];
        let mut next = 0;
        for r in ranges {
            assert_eq!(r.start, next);
            next = r.end;
        }
        assert_eq!(next, STATE_DIM);
        assert_eq!(LOCAL_ROTATIONS.len(), 6 * (JOINTS - 1));
    }

    #[test]
    fn decode_inverts_encode() {
        let m = turning_motion(90);
        let (states, start) = encode(&m).unwrap();
        assert_eq!(states.frames(), 90);
        let back = decode(&states, start, m.skeleton.clone()).unwrap();
        let (a, b) = (m.global_positions(), back.global_positions());
        let worst = a
            .iter()
            .zip(&b)
            .map(|(p, q)| p.distance(*q))
            .fold(0.0f32, f32::max);
        assert!(worst < 1e-3, "worst joint error {worst} m");
        // The positions slice is the FK of the rotations, in the heading frame.
        let x = states.frame(40);
        let head = 4;
        let h = yaw(heading_angle(m.global_rotations()[40 * JOINTS])).inverse();
        let root = a[40 * JOINTS];
        let expect = h * (a[40 * JOINTS + head] - Vec3::new(root.x, 0.0, root.z));
        let got = Vec3::from_slice(&x[POSITIONS.start + 3 * head..POSITIONS.start + 3 * head + 3]);
        assert!(expect.distance(got) < 1e-5);
    }

    #[test]
    fn states_do_not_depend_on_where_the_motion_stands() {
        let m = turning_motion(40);
        let mut moved = m.clone();
        let turn = yaw(1.1);
        for t in 0..40 {
            let i = t * JOINTS;
            moved.translations[i] = turn * m.translations[i] + Vec3::new(3.0, 0.0, -2.0);
            moved.rotations[i] = turn * m.rotations[i];
        }
        let (a, _) = encode(&m).unwrap();
        let (b, _) = encode(&moved).unwrap();
        let worst = a
            .values
            .iter()
            .zip(&b.values)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0f32, f32::max);
        assert!(worst < 1e-4, "{worst}");
    }

    #[test]
    fn another_skeleton_or_too_few_frames_is_a_typed_error() {
        let short = turning_motion(1);
        assert!(matches!(encode(&short), Err(PriorError::Data(_))));
        let bandai = Motion::rest(canonical::bandai_skeleton(), 30.0, 5);
        assert!(matches!(encode(&bandai), Err(PriorError::Skeleton(_))));
    }
}
