//! Bone maps: which source joint drives which target joint.

use serde::{Deserialize, Serialize};

use crate::error::{MotionError, Result};
use crate::skeleton::Skeleton;

use super::canonical;

/// An ordered list of `(source joint name, target joint name)` pairs.
///
/// A target joint appears at most once; a source joint may drive several targets.
/// Target joints that are not in the map keep an identity local rotation (their
/// global rotation follows their parent). When the target is the canonical
/// skeleton (or any skeleton that has every joint of [`canonical::REQUIRED`],
/// such as Bandai's), each of those must be mapped.
///
/// JSON form ([`BoneMap::to_json`]):
/// `{"pairs": [{"source": "mixamorig:Hips", "target": "Hips"}, ...]}`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(from = "BoneMapJson", into = "BoneMapJson")]
pub struct BoneMap {
    pairs: Vec<(String, String)>,
}

#[derive(Serialize, Deserialize)]
struct BoneMapJson {
    pairs: Vec<PairJson>,
}

#[derive(Serialize, Deserialize)]
struct PairJson {
    source: String,
    target: String,
}

impl From<BoneMapJson> for BoneMap {
    fn from(j: BoneMapJson) -> Self {
        BoneMap {
            pairs: j.pairs.into_iter().map(|p| (p.source, p.target)).collect(),
        }
    }
}

impl From<BoneMap> for BoneMapJson {
    fn from(m: BoneMap) -> Self {
        BoneMapJson {
            pairs: m
                .pairs
                .into_iter()
                .map(|(source, target)| PairJson { source, target })
                .collect(),
        }
    }
}

impl BoneMap {
    /// A map from `(source, target)` name pairs, in the given order. Nothing is
    /// checked here; see [`BoneMap::validate`].
    pub fn new<I, S, T>(pairs: I) -> Self
    where
        I: IntoIterator<Item = (S, T)>,
        S: Into<String>,
        T: Into<String>,
    {
        BoneMap {
            pairs: pairs
                .into_iter()
                .map(|(s, t)| (s.into(), t.into()))
                .collect(),
        }
    }

    /// Every joint of `skeleton` onto the joint of the same name.
    pub fn identity(skeleton: &Skeleton) -> Self {
        BoneMap::new(skeleton.names().map(|n| (n, n)))
    }

    /// The `(source, target)` pairs in order.
    /// The same map read the other way (target joint → source bone), e.g. to go
    /// from the canonical skeleton back onto a rig that a preset describes.
    pub fn inverse(&self) -> BoneMap {
        BoneMap::new(self.pairs.iter().map(|(s, t)| (t.clone(), s.clone())))
    }

    pub fn pairs(&self) -> &[(String, String)] {
        &self.pairs
    }

    pub fn len(&self) -> usize {
        self.pairs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// The source joint that drives `target`, if any.
    pub fn source_of(&self, target: &str) -> Option<&str> {
        self.pairs
            .iter()
            .find(|(_, t)| t == target)
            .map(|(s, _)| s.as_str())
    }

    /// Checks the map against both skeletons and reports every problem at once as
    /// a [`MotionError::BoneMap`]:
    /// * source names that `source` lacks, target names that `target` lacks
    ///   (each named);
    /// * target joints mapped more than once;
    /// * when `target` has every joint of [`canonical::REQUIRED`], those the map
    ///   leaves out (each named);
    /// * an empty map, or mapped target joints without one common top-most
    ///   mapped joint (the one that carries the root translation).
    pub fn validate(&self, source: &Skeleton, target: &Skeleton) -> Result<()> {
        let mut problems = Vec::new();

        let unknown_src: Vec<&str> = self
            .pairs
            .iter()
            .map(|(s, _)| s.as_str())
            .filter(|s| source.index_of(s).is_none())
            .collect();
        if !unknown_src.is_empty() {
            problems.push(format!(
                "source joint(s) {} not in the source skeleton (it has {})",
                quoted(&dedup(unknown_src)),
                quoted(&source.names().collect::<Vec<_>>())
            ));
        }
        let unknown_tgt: Vec<&str> = self
            .pairs
            .iter()
            .map(|(_, t)| t.as_str())
            .filter(|t| target.index_of(t).is_none())
            .collect();
        if !unknown_tgt.is_empty() {
            problems.push(format!(
                "target joint(s) {} not in the target skeleton (it has {})",
                quoted(&dedup(unknown_tgt.clone())),
                quoted(&target.names().collect::<Vec<_>>())
            ));
        }

        let mut repeated: Vec<&str> = Vec::new();
        for (i, (_, t)) in self.pairs.iter().enumerate() {
            if self.pairs[..i].iter().any(|(_, o)| o == t) && !repeated.contains(&t.as_str()) {
                repeated.push(t);
            }
        }
        if !repeated.is_empty() {
            problems.push(format!(
                "target joint(s) {} mapped more than once",
                quoted(&repeated)
            ));
        }

        // Required joints are enforced on targets that use canonical names.
        let canonical_target = canonical::REQUIRED
            .iter()
            .all(|n| target.index_of(n).is_some());
        let missing: Vec<&str> = canonical::REQUIRED
            .iter()
            .copied()
            .filter(|name| canonical_target && self.source_of(name).is_none())
            .collect();
        if !missing.is_empty() {
            problems.push(format!(
                "required target joint(s) {} not mapped",
                quoted(&missing)
            ));
        }

        if self.pairs.is_empty() {
            problems.push("the map is empty".into());
        } else if unknown_tgt.is_empty() {
            let tops = self.top_targets(target);
            if tops.len() > 1 {
                let names: Vec<&str> = tops
                    .iter()
                    .map(|&j| target.joints[j].name.as_str())
                    .collect();
                problems.push(format!(
                    "mapped target joints must descend from one mapped joint, but {} have no mapped ancestor",
                    quoted(&names)
                ));
            }
        }

        if problems.is_empty() {
            Ok(())
        } else {
            Err(MotionError::BoneMap(problems.join("; ")))
        }
    }

    /// Mapped target joints with no mapped proper ancestor (indices into `target`;
    /// names `target` lacks are skipped).
    pub(crate) fn top_targets(&self, target: &Skeleton) -> Vec<usize> {
        let mapped: Vec<bool> = target
            .names()
            .map(|n| self.pairs.iter().any(|(_, t)| t == n))
            .collect();
        (0..target.len())
            .filter(|&j| {
                if !mapped[j] {
                    return false;
                }
                let mut p = target.parent(j);
                while let Some(a) = p {
                    if mapped[a] {
                        return false;
                    }
                    p = target.parent(a);
                }
                true
            })
            .collect()
    }

    /// The map as JSON (see the type's doc for the form).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a bone map always serialises")
    }

    /// Reads the JSON form; malformed text is a [`MotionError::BoneMap`].
    pub fn from_json(text: &str) -> Result<BoneMap> {
        serde_json::from_str(text)
            .map_err(|e| MotionError::BoneMap(format!("invalid bone map JSON: {e}")))
    }
}

fn dedup(mut v: Vec<&str>) -> Vec<&str> {
    let mut seen = Vec::new();
    v.retain(|x| {
        if seen.contains(x) {
            false
        } else {
            seen.push(*x);
            true
        }
    });
    v
}

fn quoted(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("'{n}'"))
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_round_trip() {
        let m = BoneMap::new([("mixamorig:Hips", "Hips"), ("mixamorig:Spine1", "Spine")]);
        let text = m.to_json();
        assert!(text.contains("\"source\": \"mixamorig:Hips\""));
        assert_eq!(BoneMap::from_json(&text).unwrap(), m);
        assert!(matches!(
            BoneMap::from_json("{\"pairs\": 3}"),
            Err(MotionError::BoneMap(_))
        ));
    }
}
