//! A loaded clip with its labels.

use std::sync::Arc;

use crate::error::Result;
use crate::motion::Motion;
use crate::skeleton::Skeleton;

/// Content and style labels parsed from a Bandai-style file name
/// `dataset-N_{content}_{style}_{take}.bvh[.gz]`.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Labels {
    pub content: String,
    pub style: String,
}

impl Labels {
    /// Parses the labels from a file name; `None` when it does not follow the pattern.
    pub fn from_file_name(name: &str) -> Option<Labels> {
        let stem = name
            .rsplit('/')
            .next()?
            .trim_end_matches(".gz")
            .trim_end_matches(".bvh");
        let parts: Vec<&str> = stem.split('_').collect();
        match parts.as_slice() {
            [set, content, style, take]
                if set.starts_with("dataset-") && take.chars().all(|c| c.is_ascii_digit()) =>
            {
                Some(Labels {
                    content: content.to_string(),
                    style: style.to_string(),
                })
            }
            _ => None,
        }
    }
}

/// One clip of a data set.
#[derive(Clone, Debug)]
pub struct Clip {
    /// Path relative to the data folder, as the list names it.
    pub name: String,
    pub labels: Option<Labels>,
    pub motion: Motion,
}

/// Removes a root joint that has a single child (Bandai's ground-projected
/// `joint_Root` above `Hips`), folding its transform into that child, which
/// becomes the root. Motions whose root has several children come back
/// unchanged.
///
/// Global positions and rotations of the remaining joints are unchanged, whether
/// or not the removed root moves: `joint_Root` is static in almost every Bandai
/// clip, but four dataset-1 clips carry their locomotion on it.
pub fn fold_root_into_child(motion: &Motion) -> Result<Motion> {
    let s = &motion.skeleton;
    let children: Vec<usize> = s.children(0).collect();
    if s.len() < 2 || children != [1] {
        return Ok(motion.clone());
    }
    let mut joints = s.joints[1..].to_vec();
    for j in joints.iter_mut() {
        j.parent = j.parent.and_then(|p| p.checked_sub(1));
    }
    joints[0].parent = None;
    let skeleton = Arc::new(Skeleton::new(joints)?);
    let n = s.len();
    let frames = motion.frames();
    let mut translations = Vec::with_capacity(frames * (n - 1));
    let mut rotations = Vec::with_capacity(frames * (n - 1));
    for f in 0..frames {
        let tr = &motion.translations[f * n..(f + 1) * n];
        let ro = &motion.rotations[f * n..(f + 1) * n];
        translations.push(tr[0] + ro[0] * tr[1]);
        rotations.push((ro[0] * ro[1]).normalize());
        translations.extend_from_slice(&tr[2..]);
        rotations.extend_from_slice(&ro[2..]);
    }
    Motion::new(skeleton, motion.fps, translations, rotations)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::Joint;
    use glam::{Quat, Vec3};

    #[test]
    fn labels_from_bandai_names() {
        let l =
            Labels::from_file_name("dataset-2/dataset-2_walk-turn-left_active_002.bvh.gz").unwrap();
        assert_eq!(l.content, "walk-turn-left");
        assert_eq!(l.style, "active");
        assert!(Labels::from_file_name("cmu_01_01.bvh").is_none());
    }

    #[test]
    fn root_folds_into_child_and_keeps_positions() {
        let j = |name: &str, parent, offset| Joint {
            name: name.into(),
            parent,
            offset,
            channels: vec![],
            end_site: None,
        };
        let s = Arc::new(
            Skeleton::new(vec![
                j("joint_Root", None, Vec3::ZERO),
                j("Hips", Some(0), Vec3::new(0.0, 1.0, 0.0)),
                j("Spine", Some(1), Vec3::new(0.0, 0.2, 0.0)),
            ])
            .unwrap(),
        );
        let mut m = Motion::rest(s, 30.0, 2);
        m.translations[1] = Vec3::new(0.5, 0.9, 0.1);
        m.rotations[1] = Quat::from_rotation_y(0.4);
        m.rotations[2] = Quat::from_rotation_x(0.3);
        let c = fold_root_into_child(&m).unwrap();
        assert_eq!(c.joints(), 2);
        assert_eq!(c.skeleton.joints[0].name, "Hips");
        let same = |m: &Motion, c: &Motion| {
            (0..2).all(|f| {
                let a = m.global_pose(f).positions;
                let b = c.global_pose(f).positions;
                (a[1] - b[0]).length() < 1e-6 && (a[2] - b[1]).length() < 1e-6
            })
        };
        assert!(same(&m, &c));
        // A moving root folds too, keeping global positions.
        m.translations[3] = Vec3::X;
        m.rotations[3] = Quat::from_rotation_y(1.0);
        let c = fold_root_into_child(&m).unwrap();
        assert_eq!(c.joints(), 2);
        assert!(same(&m, &c));
        // A root with two children stays.
        let mut joints = m.skeleton.joints.clone();
        joints[2].parent = Some(0);
        let two = Motion::rest(Arc::new(Skeleton::new(joints).unwrap()), 30.0, 1);
        assert_eq!(fold_root_into_child(&two).unwrap().joints(), 3);
    }
}
