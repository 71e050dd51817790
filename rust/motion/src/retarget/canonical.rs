//! The canonical skeleton: Bandai's 21 joints (without `joint_Root`) in a clean
//! T-pose rest.
//!
//! # Rest pose
//! Y up, the character faces +Z, its left is +X. With every local rotation
//! identity: the spine chain (Hips → Spine → Chest → Neck → Head) points +Y, the
//! left arm chain (Shoulder_L → UpperArm_L → LowerArm_L → Hand_L) +X, the right
//! one −X, the legs (UpperLeg → LowerLeg → Foot) −Y and the feet (Foot → Toes) +Z.
//! Lengths are metres.
//!
//! # Where the lengths come from
//! Every Bandai Namco clip uses one skeleton: the `OFFSET`s were read from the
//! headers of all 141 dataset-1 files and 60 dataset-2 files and are identical in
//! each (except `LowerLeg_R`, which is `(-39.0811, 0, 0)` in 8 dataset-1 files and
//! `(-39.0811, -0.00228153, -0.0401928)` elsewhere, the same length to 2e-5 cm);
//! the per-frame position channels of non-root joints equal these offsets to
//! ~1e-5 cm. [`BANDAI_OFFSETS_CM`] holds them verbatim (centimetres, in Bandai's
//! degenerate local frames).
//!
//! The canonical offsets are those same vectors, re-oriented:
//! * a joint with one child (Spine → Chest, the arm and leg chains, Neck → Head,
//!   Foot → Toes) keeps the length `|offset|` and takes the clean direction above;
//! * a joint with several children (Hips: Spine and both legs; Chest: Neck and
//!   both shoulders) rotates all its children's offsets by one fixed axis
//!   permutation, so their lengths *and the angles between them* are Bandai's
//!   exactly. Hips: Bandai local `(x, y, z)` → canonical `(−y, x, z)` (a 90° turn
//!   about Z, the turn Bandai bakes into the Hips channels): Spine `+Y`, hips 6.47 cm
//!   lateral and 2.19 cm down. Chest: `(x, y, z)` → `(z, x, y)`: Neck `+Y`,
//!   shoulders 4.98 cm lateral, 12.99 cm up, 0.24 cm back.
//!
//! Because each joint's set of child offsets is congruent to Bandai's, a constant
//! right correction of the global rotations maps Bandai onto this skeleton with
//! every global joint position unchanged ([`bandai_corrections`]).
//!
//! The Hips rest height is the leg (2.19 + 39.08 + 40.99 cm) plus the ankle
//! height of a planted foot, 11.74 cm (the minimum `Foot_L/R` height over walking
//! clips of both data sets). End sites are not in the data (Bandai's are zero):
//! [`HEAD_END`], [`HAND_END`], [`TOES_END`] are nominal lengths for display.

use std::sync::{Arc, OnceLock};

use glam::{Quat, Vec3};

use crate::skeleton::{Channel, Joint, Skeleton};

/// Canonical joint names, in Bandai order (parents before children).
pub const JOINT_NAMES: [&str; 21] = [
    "Hips",
    "Spine",
    "Chest",
    "Neck",
    "Head",
    "Shoulder_L",
    "UpperArm_L",
    "LowerArm_L",
    "Hand_L",
    "Shoulder_R",
    "UpperArm_R",
    "LowerArm_R",
    "Hand_R",
    "UpperLeg_L",
    "LowerLeg_L",
    "Foot_L",
    "Toes_L",
    "UpperLeg_R",
    "LowerLeg_R",
    "Foot_R",
    "Toes_R",
];

/// Parent of each joint of [`JOINT_NAMES`] (index into it); `None` for Hips.
pub const PARENTS: [Option<usize>; 21] = [
    None,     // Hips
    Some(0),  // Spine
    Some(1),  // Chest
    Some(2),  // Neck
    Some(3),  // Head
    Some(2),  // Shoulder_L
    Some(5),  // UpperArm_L
    Some(6),  // LowerArm_L
    Some(7),  // Hand_L
    Some(2),  // Shoulder_R
    Some(9),  // UpperArm_R
    Some(10), // LowerArm_R
    Some(11), // Hand_R
    Some(0),  // UpperLeg_L
    Some(13), // LowerLeg_L
    Some(14), // Foot_L
    Some(15), // Toes_L
    Some(0),  // UpperLeg_R
    Some(17), // LowerLeg_R
    Some(18), // Foot_R
    Some(19), // Toes_R
];

/// Joints a bone map onto the canonical skeleton must map.
pub const REQUIRED: [&str; 16] = [
    "Hips",
    "Spine",
    "Chest",
    "Head",
    "UpperArm_L",
    "LowerArm_L",
    "Hand_L",
    "UpperArm_R",
    "LowerArm_R",
    "Hand_R",
    "UpperLeg_L",
    "LowerLeg_L",
    "Foot_L",
    "UpperLeg_R",
    "LowerLeg_R",
    "Foot_R",
];

/// Joints a bone map may leave out; an unmapped one keeps an identity local
/// rotation, so its global rotation follows its parent.
pub const OPTIONAL: [&str; 5] = ["Neck", "Shoulder_L", "Shoulder_R", "Toes_L", "Toes_R"];

/// True for the names in [`REQUIRED`].
pub fn is_required(name: &str) -> bool {
    REQUIRED.contains(&name)
}

/// Index of a canonical joint name in [`JOINT_NAMES`].
pub fn index_of(name: &str) -> Option<usize> {
    JOINT_NAMES.iter().position(|n| *n == name)
}

/// Bandai's `OFFSET`s, centimetres, in [`JOINT_NAMES`] order, read verbatim from
/// the file headers (see the module doc). The Hips offset differs per clip (it is
/// the first frame's position) and is given as zero.
pub const BANDAI_OFFSETS_CM: [[f32; 3]; 21] = [
    [0.0, 0.0, 0.0],                     // Hips (per clip)
    [15.7357, 0.0, 0.0],                 // Spine
    [8.98455, -0.406207, 0.0],           // Chest
    [16.3773, 0.0, 0.0],                 // Neck
    [6.45672, 0.0, 0.0],                 // Head
    [12.9942, -0.242716, 4.98039],       // Shoulder_L
    [5.34809, 0.0, 0.0],                 // UpperArm_L
    [24.3286, 1.87007e-05, 0.0],         // LowerArm_L
    [22.2916, 0.0, 0.0],                 // Hand_L
    [12.9945, -0.242716, -4.98039],      // Shoulder_R
    [-5.34813, 0.0, 0.0],                // UpperArm_R
    [-24.3289, 0.000322201, 0.0],        // LowerArm_R
    [-22.2915, -0.000108084, 0.0],       // Hand_R
    [-2.19248, -6.46944, 0.0],           // UpperLeg_L
    [39.0811, 0.0, -1.23785e-05],        // LowerLeg_L
    [40.9854, 0.0, -1.26872e-05],        // Foot_L
    [11.7543, 0.0, 0.0],                 // Toes_L
    [-2.19251, 6.46944, 0.0],            // UpperLeg_R
    [-39.0811, -0.00228153, -0.0401928], // LowerLeg_R
    [-40.9854, 0.0, 0.0],                // Foot_R
    [-11.7543, 0.0, 0.0],                // Toes_R
];

/// Ankle height of a planted foot in the Bandai data, metres (see the module doc).
pub const ANKLE_HEIGHT: f32 = 0.11739;

/// Nominal Head end site (top of the head) above the Head joint, metres.
pub const HEAD_END: f32 = 0.18;
/// Nominal Hand end site (middle of the fingers) beyond the wrist, metres.
pub const HAND_END: f32 = 0.08;
/// Nominal Toes end site (tip of the toes) beyond the ball of the foot, metres.
pub const TOES_END: f32 = 0.06;

/// Bandai offset of joint `j` in metres.
fn bandai_offset(j: usize) -> Vec3 {
    Vec3::from_array(BANDAI_OFFSETS_CM[j]) * 0.01
}

/// Canonical rest offset of joint `j` (metres), from Bandai's offsets as the
/// module doc describes.
fn canonical_offset(j: usize) -> Vec3 {
    let b = bandai_offset(j);
    let len = b.length();
    match JOINT_NAMES[j] {
        "Hips" => {
            let legs = bandai_offset(14).length() + bandai_offset(15).length();
            Vec3::new(0.0, -bandai_offset(13).x + legs + ANKLE_HEIGHT, 0.0)
        }
        // Children of Hips: Bandai (x, y, z) → (−y, x, z).
        "Spine" | "UpperLeg_L" | "UpperLeg_R" => Vec3::new(-b.y, b.x, b.z),
        // Children of Chest: Bandai (x, y, z) → (z, x, y).
        "Neck" | "Shoulder_L" | "Shoulder_R" => Vec3::new(b.z, b.x, b.y),
        "Chest" | "Head" => Vec3::Y * len,
        "UpperArm_L" | "LowerArm_L" | "Hand_L" => Vec3::X * len,
        "UpperArm_R" | "LowerArm_R" | "Hand_R" => Vec3::NEG_X * len,
        "LowerLeg_L" | "Foot_L" | "LowerLeg_R" | "Foot_R" => Vec3::NEG_Y * len,
        "Toes_L" | "Toes_R" => Vec3::Z * len,
        other => unreachable!("unknown canonical joint {other}"),
    }
}

fn end_site(name: &str) -> Option<Vec3> {
    match name {
        "Head" => Some(Vec3::Y * HEAD_END),
        "Hand_L" => Some(Vec3::X * HAND_END),
        "Hand_R" => Some(Vec3::NEG_X * HAND_END),
        "Toes_L" | "Toes_R" => Some(Vec3::Z * TOES_END),
        _ => None,
    }
}

/// The canonical skeleton (21 joints, [`JOINT_NAMES`] order, T-pose rest, metres).
///
/// Channels: Hips `Xposition Yposition Zposition Zrotation Xrotation Yrotation`,
/// every other joint `Zrotation Xrotation Yrotation` (Bandai's rotation order).
/// Built once and shared.
pub fn skeleton() -> Arc<Skeleton> {
    static SKELETON: OnceLock<Arc<Skeleton>> = OnceLock::new();
    SKELETON
        .get_or_init(|| {
            let rot = [Channel::Zrotation, Channel::Xrotation, Channel::Yrotation];
            let joints = JOINT_NAMES
                .iter()
                .enumerate()
                .map(|(j, name)| {
                    let mut channels = Vec::with_capacity(6);
                    if j == 0 {
                        channels.extend([
                            Channel::Xposition,
                            Channel::Yposition,
                            Channel::Zposition,
                        ]);
                    }
                    channels.extend(rot);
                    Joint {
                        name: (*name).to_string(),
                        parent: PARENTS[j],
                        offset: canonical_offset(j),
                        channels,
                        end_site: end_site(name),
                    }
                })
                .collect();
            Arc::new(Skeleton::new(joints).expect("the canonical skeleton is well formed"))
        })
        .clone()
}

/// Bandai's skeleton at rest as a BVH file gives it (22 joints: `joint_Root`, then
/// [`JOINT_NAMES`]; every joint 6 channels, `Zrotation Xrotation Yrotation`;
/// metres; zero end sites). Its rest pose is degenerate (every bone along ±X);
/// it exists to compute [`bandai_corrections`] and for tests.
pub fn bandai_skeleton() -> Arc<Skeleton> {
    static SKELETON: OnceLock<Arc<Skeleton>> = OnceLock::new();
    SKELETON
        .get_or_init(|| {
            let channels = vec![
                Channel::Xposition,
                Channel::Yposition,
                Channel::Zposition,
                Channel::Zrotation,
                Channel::Xrotation,
                Channel::Yrotation,
            ];
            let mut joints = vec![Joint {
                name: "joint_Root".into(),
                parent: None,
                offset: Vec3::ZERO,
                channels: channels.clone(),
                end_site: None,
            }];
            for (j, name) in JOINT_NAMES.iter().enumerate() {
                joints.push(Joint {
                    name: (*name).to_string(),
                    parent: Some(PARENTS[j].map_or(0, |p| p + 1)),
                    offset: bandai_offset(j),
                    channels: channels.clone(),
                    end_site: end_site(name).map(|_| Vec3::ZERO),
                });
            }
            Arc::new(Skeleton::new(joints).expect("the Bandai skeleton is well formed"))
        })
        .clone()
}

/// The constant corrections `C_j` (in [`JOINT_NAMES`] order) of Bandai →
/// canonical: `G_canonical[j] = G_bandai[j] · C_j`, computed by the generic
/// method of [`super::RetargetPlan`] from the two rests. Hips' is a −90°
/// turn about Z; the leaves (Head, Hands, Toes) take their parent's.
pub fn bandai_corrections() -> [Quat; 21] {
    static CORRECTIONS: OnceLock<[Quat; 21]> = OnceLock::new();
    *CORRECTIONS.get_or_init(|| {
        let target = skeleton();
        let source = bandai_skeleton();
        let map = super::Preset::Bandai.bone_map();
        let plan = super::RetargetPlan::new(source, &map, target)
            .expect("the Bandai preset fits the Bandai skeleton");
        let mut out = [Quat::IDENTITY; 21];
        out.copy_from_slice(plan.corrections());
        out
    })
}
