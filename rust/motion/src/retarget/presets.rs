//! Bone-map presets for common skeletons, and their detection.
//!
//! Each preset maps source joints onto [`canonical::JOINT_NAMES`]. Where a source
//! spine has more joints than the canonical Hips → Spine → Chest, Chest takes the
//! joint the shoulders (clavicles) hang from and Spine the joint nearest the
//! canonical ratio: Bandai's Spine sits 64 % of the way from Hips to Chest.
//!
//! | canonical | Bandai | LAFAN1 | CMU | Mixamo (`mixamorig:`) | Rigify | SMPL |
//! |---|---|---|---|---|---|---|
//! | Hips | Hips | Hips | Hips | Hips | DEF-spine | pelvis |
//! | Spine | Spine | Spine1 | Spine | Spine1 | DEF-spine.002 | spine2 |
//! | Chest | Chest | Spine2 | Spine1 | Spine2 | DEF-spine.003 | spine3 |
//! | Neck | Neck | Neck | Neck | Neck | DEF-spine.004 | neck |
//! | Head | Head | Head | Head | Head | DEF-spine.006 | head |
//! | Shoulder_L | Shoulder_L | LeftShoulder | LeftShoulder | LeftShoulder | DEF-shoulder.L | left_collar |
//! | UpperArm_L | UpperArm_L | LeftArm | LeftArm | LeftArm | DEF-upper_arm.L | left_shoulder |
//! | LowerArm_L | LowerArm_L | LeftForeArm | LeftForeArm | LeftForeArm | DEF-forearm.L | left_elbow |
//! | Hand_L | Hand_L | LeftHand | LeftHand | LeftHand | DEF-hand.L | left_wrist |
//! | UpperLeg_L | UpperLeg_L | LeftUpLeg | LeftUpLeg | LeftUpLeg | DEF-thigh.L | left_hip |
//! | LowerLeg_L | LowerLeg_L | LeftLeg | LeftLeg | LeftLeg | DEF-shin.L | left_knee |
//! | Foot_L | Foot_L | LeftFoot | LeftFoot | LeftFoot | DEF-foot.L | left_ankle |
//! | Toes_L | Toes_L | LeftToe | LeftToeBase | LeftToeBase | DEF-toe.L | left_foot |
//!
//! and the same on the right (`_R`, `Right…`, `R…`, `.R`, `right_…`). CMU's own
//! ASF files name the same bones `root`, `upperback`, `thorax`, `lowerneck`,
//! `head`, `lclavicle`, `lhumerus`, `lradius`, `lwrist`, `lfemur`, `ltibia`,
//! `lfoot`, `ltoes` (and `r…`); the CMU preset takes either spelling.
//!
//! # Matching names
//! A skeleton's joint name matches a preset name when they are equal after
//! trimming, dropping a namespace prefix (everything up to the last `:`, e.g.
//! `mixamorig:`, `mixamorig1:`, `Armature:`) and ignoring ASCII case.
//! [`Preset::bone_map_for`] puts the skeleton's own spelling into the map.

use std::fmt;
use std::str::FromStr;

use crate::error::MotionError;
use crate::skeleton::Skeleton;

use super::bone_map::BoneMap;
use super::canonical;

/// A known source skeleton.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// Bandai Namco Research Motion datasets 1 and 2 (the canonical joints).
    Bandai,
    /// Ubisoft LAFAN1 (22 joints).
    Lafan1,
    /// CMU Graphics Lab Motion Capture Database, BVH conversion (31 joints).
    Cmu,
    /// Adobe Mixamo (`mixamorig:` prefix).
    Mixamo,
    /// Blender Rigify deform bones (`DEF-…`).
    Rigify,
    /// SMPL / SMPL-H / SMPL-X body joints.
    Smpl,
}

// (source name, canonical target) pairs of each preset; canonical order.
const BANDAI: [(&str, &str); 21] = [
    ("Hips", "Hips"),
    ("Spine", "Spine"),
    ("Chest", "Chest"),
    ("Neck", "Neck"),
    ("Head", "Head"),
    ("Shoulder_L", "Shoulder_L"),
    ("UpperArm_L", "UpperArm_L"),
    ("LowerArm_L", "LowerArm_L"),
    ("Hand_L", "Hand_L"),
    ("Shoulder_R", "Shoulder_R"),
    ("UpperArm_R", "UpperArm_R"),
    ("LowerArm_R", "LowerArm_R"),
    ("Hand_R", "Hand_R"),
    ("UpperLeg_L", "UpperLeg_L"),
    ("LowerLeg_L", "LowerLeg_L"),
    ("Foot_L", "Foot_L"),
    ("Toes_L", "Toes_L"),
    ("UpperLeg_R", "UpperLeg_R"),
    ("LowerLeg_R", "LowerLeg_R"),
    ("Foot_R", "Foot_R"),
    ("Toes_R", "Toes_R"),
];

const LAFAN1: [(&str, &str); 21] = [
    ("Hips", "Hips"),
    ("Spine1", "Spine"),
    ("Spine2", "Chest"),
    ("Neck", "Neck"),
    ("Head", "Head"),
    ("LeftShoulder", "Shoulder_L"),
    ("LeftArm", "UpperArm_L"),
    ("LeftForeArm", "LowerArm_L"),
    ("LeftHand", "Hand_L"),
    ("RightShoulder", "Shoulder_R"),
    ("RightArm", "UpperArm_R"),
    ("RightForeArm", "LowerArm_R"),
    ("RightHand", "Hand_R"),
    ("LeftUpLeg", "UpperLeg_L"),
    ("LeftLeg", "LowerLeg_L"),
    ("LeftFoot", "Foot_L"),
    ("LeftToe", "Toes_L"),
    ("RightUpLeg", "UpperLeg_R"),
    ("RightLeg", "LowerLeg_R"),
    ("RightFoot", "Foot_R"),
    ("RightToe", "Toes_R"),
];

const CMU: [(&str, &str); 21] = [
    ("Hips", "Hips"),
    ("Spine", "Spine"),
    ("Spine1", "Chest"),
    ("Neck", "Neck"),
    ("Head", "Head"),
    ("LeftShoulder", "Shoulder_L"),
    ("LeftArm", "UpperArm_L"),
    ("LeftForeArm", "LowerArm_L"),
    ("LeftHand", "Hand_L"),
    ("RightShoulder", "Shoulder_R"),
    ("RightArm", "UpperArm_R"),
    ("RightForeArm", "LowerArm_R"),
    ("RightHand", "Hand_R"),
    ("LeftUpLeg", "UpperLeg_L"),
    ("LeftLeg", "LowerLeg_L"),
    ("LeftFoot", "Foot_L"),
    ("LeftToeBase", "Toes_L"),
    ("RightUpLeg", "UpperLeg_R"),
    ("RightLeg", "LowerLeg_R"),
    ("RightFoot", "Foot_R"),
    ("RightToeBase", "Toes_R"),
];

/// CMU's own ASF skeleton (`root`, `lfemur`…), as [`crate::asf`] reads it.
/// Its BVH conversion names the same bones `Hips`, `LeftUpLeg`…: `upperback`
/// is its `Spine`, `thorax` its `Spine1`, `lowerneck` its `Neck` and `lwrist`
/// its `LeftHand`.
const CMU_ASF: [(&str, &str); 21] = [
    ("root", "Hips"),
    ("upperback", "Spine"),
    ("thorax", "Chest"),
    ("lowerneck", "Neck"),
    ("head", "Head"),
    ("lclavicle", "Shoulder_L"),
    ("lhumerus", "UpperArm_L"),
    ("lradius", "LowerArm_L"),
    ("lwrist", "Hand_L"),
    ("rclavicle", "Shoulder_R"),
    ("rhumerus", "UpperArm_R"),
    ("rradius", "LowerArm_R"),
    ("rwrist", "Hand_R"),
    ("lfemur", "UpperLeg_L"),
    ("ltibia", "LowerLeg_L"),
    ("lfoot", "Foot_L"),
    ("ltoes", "Toes_L"),
    ("rfemur", "UpperLeg_R"),
    ("rtibia", "LowerLeg_R"),
    ("rfoot", "Foot_R"),
    ("rtoes", "Toes_R"),
];

const MIXAMO: [(&str, &str); 21] = [
    ("mixamorig:Hips", "Hips"),
    ("mixamorig:Spine1", "Spine"),
    ("mixamorig:Spine2", "Chest"),
    ("mixamorig:Neck", "Neck"),
    ("mixamorig:Head", "Head"),
    ("mixamorig:LeftShoulder", "Shoulder_L"),
    ("mixamorig:LeftArm", "UpperArm_L"),
    ("mixamorig:LeftForeArm", "LowerArm_L"),
    ("mixamorig:LeftHand", "Hand_L"),
    ("mixamorig:RightShoulder", "Shoulder_R"),
    ("mixamorig:RightArm", "UpperArm_R"),
    ("mixamorig:RightForeArm", "LowerArm_R"),
    ("mixamorig:RightHand", "Hand_R"),
    ("mixamorig:LeftUpLeg", "UpperLeg_L"),
    ("mixamorig:LeftLeg", "LowerLeg_L"),
    ("mixamorig:LeftFoot", "Foot_L"),
    ("mixamorig:LeftToeBase", "Toes_L"),
    ("mixamorig:RightUpLeg", "UpperLeg_R"),
    ("mixamorig:RightLeg", "LowerLeg_R"),
    ("mixamorig:RightFoot", "Foot_R"),
    ("mixamorig:RightToeBase", "Toes_R"),
];

const RIGIFY: [(&str, &str); 21] = [
    ("DEF-spine", "Hips"),
    ("DEF-spine.002", "Spine"),
    ("DEF-spine.003", "Chest"),
    ("DEF-spine.004", "Neck"),
    ("DEF-spine.006", "Head"),
    ("DEF-shoulder.L", "Shoulder_L"),
    ("DEF-upper_arm.L", "UpperArm_L"),
    ("DEF-forearm.L", "LowerArm_L"),
    ("DEF-hand.L", "Hand_L"),
    ("DEF-shoulder.R", "Shoulder_R"),
    ("DEF-upper_arm.R", "UpperArm_R"),
    ("DEF-forearm.R", "LowerArm_R"),
    ("DEF-hand.R", "Hand_R"),
    ("DEF-thigh.L", "UpperLeg_L"),
    ("DEF-shin.L", "LowerLeg_L"),
    ("DEF-foot.L", "Foot_L"),
    ("DEF-toe.L", "Toes_L"),
    ("DEF-thigh.R", "UpperLeg_R"),
    ("DEF-shin.R", "LowerLeg_R"),
    ("DEF-foot.R", "Foot_R"),
    ("DEF-toe.R", "Toes_R"),
];

const SMPL: [(&str, &str); 21] = [
    ("pelvis", "Hips"),
    ("spine2", "Spine"),
    ("spine3", "Chest"),
    ("neck", "Neck"),
    ("head", "Head"),
    ("left_collar", "Shoulder_L"),
    ("left_shoulder", "UpperArm_L"),
    ("left_elbow", "LowerArm_L"),
    ("left_wrist", "Hand_L"),
    ("right_collar", "Shoulder_R"),
    ("right_shoulder", "UpperArm_R"),
    ("right_elbow", "LowerArm_R"),
    ("right_wrist", "Hand_R"),
    ("left_hip", "UpperLeg_L"),
    ("left_knee", "LowerLeg_L"),
    ("left_ankle", "Foot_L"),
    ("left_foot", "Toes_L"),
    ("right_hip", "UpperLeg_R"),
    ("right_knee", "LowerLeg_R"),
    ("right_ankle", "Foot_R"),
    ("right_foot", "Toes_R"),
];

/// A preset's map (source, canonical) and its unmapped standard joints.
type Spelling = (
    &'static [(&'static str, &'static str); 21],
    &'static [&'static str],
);

// Joints of each standard skeleton that no canonical joint takes; they count
// towards detection only.
const LAFAN1_EXTRA: &[&str] = &["Spine"];
const CMU_EXTRA: &[&str] = &[
    "LHipJoint",
    "RHipJoint",
    "LowerBack",
    "Neck1",
    "LeftFingerBase",
    "LFingers",
    "LThumb",
    "RightFingerBase",
    "RFingers",
    "RThumb",
];
const CMU_ASF_EXTRA: &[&str] = &[
    "lhipjoint",
    "rhipjoint",
    "lowerback",
    "upperneck",
    "lhand",
    "lfingers",
    "lthumb",
    "rhand",
    "rfingers",
    "rthumb",
];
const MIXAMO_EXTRA: &[&str] = &["mixamorig:Spine"];
const RIGIFY_EXTRA: &[&str] = &["DEF-spine.001", "DEF-spine.005"];
const SMPL_EXTRA: &[&str] = &["spine1"];

impl Preset {
    /// Every preset, in the order [`Preset::detect`] prefers on a tie.
    pub const ALL: [Preset; 6] = [
        Preset::Bandai,
        Preset::Mixamo,
        Preset::Lafan1,
        Preset::Cmu,
        Preset::Rigify,
        Preset::Smpl,
    ];

    /// Lower-case name: `bandai`, `lafan1`, `cmu`, `mixamo`, `rigify`, `smpl`.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Bandai => "bandai",
            Preset::Lafan1 => "lafan1",
            Preset::Cmu => "cmu",
            Preset::Mixamo => "mixamo",
            Preset::Rigify => "rigify",
            Preset::Smpl => "smpl",
        }
    }

    /// Parses a name, ignoring ASCII case and surrounding space (`"LAFAN1"`,
    /// `"lafan"`, `"smplx"`… see the match below).
    pub fn parse(s: &str) -> Option<Preset> {
        Some(match s.trim().to_ascii_lowercase().as_str() {
            "bandai" | "bandai-namco" | "bandai_namco" => Preset::Bandai,
            "lafan1" | "lafan" => Preset::Lafan1,
            "cmu" => Preset::Cmu,
            "mixamo" => Preset::Mixamo,
            "rigify" => Preset::Rigify,
            "smpl" | "smplh" | "smpl-h" | "smplx" | "smpl-x" => Preset::Smpl,
            _ => return None,
        })
    }

    /// Metres per length unit of this source's usual files, for
    /// [`crate::bvh::ReadOptions::scale`]:
    /// * Bandai, LAFAN1, Mixamo: centimetres, 0.01.
    /// * CMU: the BVH conversion keeps the ASF unit, (1/0.45) inch = 0.056444 m.
    ///   With it 01_01 has a 0.83 m leg (hip joint → ankle; Bandai's is 0.80 m) and a
    ///   hip height of 1.01 m in its first frame; the subject measures about 1.5 m
    ///   from the floor to the head end site (which sits below the crown).
    /// * Rigify, SMPL: metres, 1.0.
    pub fn default_scale(self) -> f32 {
        match self {
            Preset::Bandai | Preset::Lafan1 | Preset::Mixamo => 0.01,
            Preset::Cmu => 0.0254 / 0.45,
            Preset::Rigify | Preset::Smpl => 1.0,
        }
    }

    /// The preset's spellings of its skeleton: the map and the unmapped
    /// standard joints of each. CMU has two: its BVH conversion's names and its
    /// own ASF files' names.
    fn spellings(self) -> &'static [Spelling] {
        match self {
            Preset::Bandai => &[(&BANDAI, &[])],
            Preset::Lafan1 => &[(&LAFAN1, LAFAN1_EXTRA)],
            Preset::Cmu => &[(&CMU, CMU_EXTRA), (&CMU_ASF, CMU_ASF_EXTRA)],
            Preset::Mixamo => &[(&MIXAMO, MIXAMO_EXTRA)],
            Preset::Rigify => &[(&RIGIFY, RIGIFY_EXTRA)],
            Preset::Smpl => &[(&SMPL, SMPL_EXTRA)],
        }
    }

    /// The spelling `skeleton` fits best (the first on a tie).
    fn spelling_for(self, skeleton: &Skeleton) -> Spelling {
        let all = self.spellings();
        let found = |(table, extra): &Spelling| {
            table
                .iter()
                .map(|p| p.0)
                .chain(extra.iter().copied())
                .filter(|n| find_joint(skeleton, n).is_some())
                .count()
        };
        let mut best = all[0];
        for s in &all[1..] {
            if found(s) > found(&best) {
                best = *s;
            }
        }
        best
    }

    fn table(self) -> &'static [(&'static str, &'static str); 21] {
        self.spellings()[0].0
    }

    /// The preset's map onto the canonical skeleton, with the preset's standard
    /// source names (Mixamo's with the `mixamorig:` prefix; CMU's BVH names).
    pub fn bone_map(self) -> BoneMap {
        BoneMap::new(self.table().iter().copied())
    }

    /// The preset's map with source names spelled as `skeleton` spells them
    /// (see "Matching names" in the module doc). A pair whose source joint
    /// `skeleton` lacks is dropped when its target is optional and kept as it is
    /// when required, so that [`BoneMap::validate`] names it.
    pub fn bone_map_for(self, skeleton: &Skeleton) -> BoneMap {
        let (table, _) = self.spelling_for(skeleton);
        BoneMap::new(
            table
                .iter()
                .filter_map(|&(src, tgt)| match find_joint(skeleton, src) {
                    Some(name) => Some((name.to_string(), tgt.to_string())),
                    None if canonical::is_required(tgt) => Some((src.to_string(), tgt.to_string())),
                    None => None,
                }),
        )
    }

    /// How well `skeleton` fits this preset (the spelling it fits best).
    pub fn score(self, skeleton: &Skeleton) -> PresetScore {
        let (table, extra) = self.spelling_for(skeleton);
        let names = table.iter().map(|p| p.0).chain(extra.iter().copied());
        let (mut found, mut total) = (0, 0);
        for n in names {
            total += 1;
            if find_joint(skeleton, n).is_some() {
                found += 1;
            }
        }
        let missing_required = table
            .iter()
            .filter(|(src, tgt)| canonical::is_required(tgt) && find_joint(skeleton, src).is_none())
            .map(|(src, _)| *src)
            .collect();
        PresetScore {
            preset: self,
            found,
            total,
            missing_required,
            tie: 0,
        }
    }

    /// The preset that fits `skeleton` best, or `None` when none can map every
    /// required canonical joint.
    ///
    /// Among presets whose required source joints are all present, the highest
    /// fraction of the preset's standard joint names present wins; ties go to
    /// Mixamo when any joint has a `mixamorig…:` prefix, then to the order of
    /// [`Preset::ALL`].
    pub fn detect(skeleton: &Skeleton) -> Option<Preset> {
        Self::scores(skeleton)
            .into_iter()
            .filter(|s| s.missing_required.is_empty())
            .max_by(|a, b| {
                a.rank_key()
                    .partial_cmp(&b.rank_key())
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
            .map(|s| s.preset)
    }

    /// [`Preset::score`] for every preset, with the Mixamo-prefix tie break
    /// applied, in [`Preset::ALL`] order.
    pub fn scores(skeleton: &Skeleton) -> Vec<PresetScore> {
        let mixamo_prefix = skeleton
            .names()
            .any(|n| n.trim().to_ascii_lowercase().starts_with("mixamorig"));
        Preset::ALL
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let mut s = p.score(skeleton);
                s.tie = if *p == Preset::Mixamo && mixamo_prefix {
                    100
                } else {
                    (Preset::ALL.len() - i) as i32
                };
                s
            })
            .collect()
    }
}

/// How well a skeleton fits one preset ([`Preset::score`]).
#[derive(Clone, Debug, PartialEq)]
pub struct PresetScore {
    pub preset: Preset,
    /// Standard joint names of the preset that the skeleton has.
    pub found: usize,
    /// Standard joint names of the preset (mapped ones and a few unmapped ones).
    pub total: usize,
    /// Source names for required canonical joints that the skeleton lacks.
    pub missing_required: Vec<&'static str>,
    tie: i32,
}

impl PresetScore {
    /// `found / total`.
    pub fn fraction(&self) -> f32 {
        self.found as f32 / self.total.max(1) as f32
    }

    fn rank_key(&self) -> (f32, i32) {
        (self.fraction(), self.tie)
    }
}

impl fmt::Display for PresetScore {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: {}/{} names",
            self.preset.name(),
            self.found,
            self.total
        )?;
        if !self.missing_required.is_empty() {
            write!(f, ", lacks {}", self.missing_required.join(", "))?;
        }
        Ok(())
    }
}

impl fmt::Display for Preset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Preset {
    type Err = MotionError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Preset::parse(s).ok_or_else(|| {
            let known: Vec<&str> = Preset::ALL.iter().map(|p| p.name()).collect();
            MotionError::BoneMap(format!(
                "unknown preset '{s}' (known: {})",
                known.join(", ")
            ))
        })
    }
}

/// A name without its namespace prefix (up to the last `:`), trimmed.
pub(crate) fn strip_namespace(name: &str) -> &str {
    let name = name.trim();
    match name.rfind(':') {
        Some(i) => name[i + 1..].trim(),
        None => name,
    }
}

/// The skeleton's spelling of preset name `wanted` (see the module doc).
fn find_joint<'a>(skeleton: &'a Skeleton, wanted: &str) -> Option<&'a str> {
    let w = strip_namespace(wanted);
    skeleton.names().find(|n| *n == wanted).or_else(|| {
        skeleton
            .names()
            .find(|n| strip_namespace(n).eq_ignore_ascii_case(w))
    })
}
