//! Skeletons: joint names, the hierarchy and rest offsets.

use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};

use crate::error::{MotionError, Result};
use crate::rotation::EulerOrder;

/// One animation channel of a BVH joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Channel {
    Xposition,
    Yposition,
    Zposition,
    Xrotation,
    Yrotation,
    Zrotation,
}

impl Channel {
    pub fn parse(s: &str) -> Option<Channel> {
        Some(match s.to_ascii_lowercase().as_str() {
            "xposition" => Channel::Xposition,
            "yposition" => Channel::Yposition,
            "zposition" => Channel::Zposition,
            "xrotation" => Channel::Xrotation,
            "yrotation" => Channel::Yrotation,
            "zrotation" => Channel::Zrotation,
            _ => return None,
        })
    }

    pub fn name(self) -> &'static str {
        match self {
            Channel::Xposition => "Xposition",
            Channel::Yposition => "Yposition",
            Channel::Zposition => "Zposition",
            Channel::Xrotation => "Xrotation",
            Channel::Yrotation => "Yrotation",
            Channel::Zrotation => "Zrotation",
        }
    }

    pub fn is_rotation(self) -> bool {
        matches!(
            self,
            Channel::Xrotation | Channel::Yrotation | Channel::Zrotation
        )
    }

    /// Axis index: 0 = X, 1 = Y, 2 = Z.
    pub fn axis(self) -> usize {
        match self {
            Channel::Xposition | Channel::Xrotation => 0,
            Channel::Yposition | Channel::Yrotation => 1,
            Channel::Zposition | Channel::Zrotation => 2,
        }
    }
}

/// One joint: its name, its parent and its rest offset from the parent.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Joint {
    pub name: String,
    /// Index of the parent joint; `None` for the root. Parents come before children.
    pub parent: Option<usize>,
    /// Rest offset from the parent in the parent's frame, metres.
    pub offset: Vec3,
    /// BVH channels in file order (empty for a joint without animation).
    pub channels: Vec<Channel>,
    /// Offset of a BVH `End Site` below this joint, metres.
    pub end_site: Option<Vec3>,
}

impl Joint {
    pub fn has_position_channels(&self) -> bool {
        self.channels.iter().any(|c| !c.is_rotation())
    }

    /// Euler order of this joint's rotation channels (as they appear in the file).
    pub fn euler_order(&self) -> EulerOrder {
        let axes: Vec<usize> = self
            .channels
            .iter()
            .filter(|c| c.is_rotation())
            .map(|c| c.axis())
            .collect();
        EulerOrder::from_axes(&axes).unwrap_or(EulerOrder::ZXY)
    }
}

/// A joint hierarchy, stored parents-first.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Skeleton {
    pub joints: Vec<Joint>,
}

impl Skeleton {
    /// Builds a skeleton and checks that it is well formed: at least one joint,
    /// exactly one root (joint 0), parents before children, unique names, finite offsets.
    pub fn new(joints: Vec<Joint>) -> Result<Skeleton> {
        if joints.is_empty() {
            return Err(MotionError::Invalid(
                "a skeleton needs at least one joint".into(),
            ));
        }
        for (i, j) in joints.iter().enumerate() {
            match j.parent {
                None if i != 0 => {
                    return Err(MotionError::Invalid(format!(
                        "joint '{}' has no parent but is not the first joint",
                        j.name
                    )))
                }
                Some(p) if p >= i => {
                    return Err(MotionError::Invalid(format!(
                        "joint '{}' comes before its parent",
                        j.name
                    )))
                }
                _ => {}
            }
            if i == 0 && j.parent.is_some() {
                return Err(MotionError::Invalid(
                    "the first joint must be the root".into(),
                ));
            }
            if !j.offset.is_finite() {
                return Err(MotionError::Invalid(format!(
                    "joint '{}' has a non-finite offset",
                    j.name
                )));
            }
            if joints[..i].iter().any(|o| o.name == j.name) {
                return Err(MotionError::Invalid(format!(
                    "joint name '{}' is repeated",
                    j.name
                )));
            }
        }
        Ok(Skeleton { joints })
    }

    pub fn len(&self) -> usize {
        self.joints.len()
    }

    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.joints.iter().map(|j| j.name.as_str())
    }

    pub fn parent(&self, joint: usize) -> Option<usize> {
        self.joints[joint].parent
    }

    pub fn children(&self, joint: usize) -> impl Iterator<Item = usize> + '_ {
        self.joints
            .iter()
            .enumerate()
            .filter(move |(_, j)| j.parent == Some(joint))
            .map(|(i, _)| i)
    }

    /// Global rest positions (all local rotations identity), metres.
    pub fn rest_positions(&self) -> Vec<Vec3> {
        let mut out: Vec<Vec3> = Vec::with_capacity(self.len());
        for j in &self.joints {
            let p = match j.parent {
                Some(p) => out[p] + j.offset,
                None => j.offset,
            };
            out.push(p);
        }
        out
    }

    /// Identity rotations for every joint (the rest pose).
    pub fn identity_rotations(&self) -> Vec<Quat> {
        vec![Quat::IDENTITY; self.len()]
    }

    /// Rest offsets of every joint (the rest local translations).
    pub fn rest_translations(&self) -> Vec<Vec3> {
        self.joints.iter().map(|j| j.offset).collect()
    }

    /// True when `ancestor` is `joint` or lies on the path from `joint` to the root.
    pub fn is_ancestor(&self, ancestor: usize, mut joint: usize) -> bool {
        loop {
            if joint == ancestor {
                return true;
            }
            match self.joints[joint].parent {
                Some(p) => joint = p,
                None => return false,
            }
        }
    }
}
