//! Content groups of clips, for the BENCHMARKS `phase` table: train on some
//! contents, validate on others.
//!
//! * `all` — every clip;
//! * `A` — locomotion ([`GROUP_A`]: walk, walk-turn-left, walk-turn-right, run,
//!   dash, walk-back);
//! * `B` — every other content;
//! * `half-even` / `half-odd` — every other clip of each content, in list order
//!   (the 1st, 3rd, … clip of each content, or the 2nd, 4th, …).
//!
//! A clip's content is the one its file name gives
//! ([`phasemp_motion::dataset::Labels`]); a clip without labels has the empty
//! content (group `B`).

use std::collections::HashMap;
use std::fmt;
use std::str::FromStr;

use phasemp_motion::dataset::Clip;

use crate::error::PaeError;

/// Locomotion contents: BENCHMARKS `phase` group A.
pub const GROUP_A: [&str; 6] = [
    "walk",
    "walk-turn-left",
    "walk-turn-right",
    "run",
    "dash",
    "walk-back",
];

/// Which clips of a split to keep (see the module doc).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Group {
    #[default]
    All,
    A,
    B,
    HalfEven,
    HalfOdd,
}

impl Group {
    pub const ALL: [Group; 5] = [
        Group::All,
        Group::A,
        Group::B,
        Group::HalfEven,
        Group::HalfOdd,
    ];

    /// The name on the command line: `all`, `A`, `B`, `half-even`, `half-odd`.
    pub fn name(self) -> &'static str {
        match self {
            Group::All => "all",
            Group::A => "A",
            Group::B => "B",
            Group::HalfEven => "half-even",
            Group::HalfOdd => "half-odd",
        }
    }

    /// The group of a [`Group::name`].
    pub fn parse(name: &str) -> Option<Group> {
        Group::ALL.into_iter().find(|g| g.name() == name)
    }
}

impl fmt::Display for Group {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Group {
    type Err = PaeError;

    fn from_str(s: &str) -> Result<Group, PaeError> {
        Group::parse(s).ok_or_else(|| {
            let names: Vec<&str> = Group::ALL.iter().map(|g| g.name()).collect();
            PaeError::Invalid(format!("unknown group '{s}' ({})", names.join(", ")))
        })
    }
}

/// The clips of `clips` in `group`, in their order.
pub fn select_group(clips: Vec<Clip>, group: Group) -> Vec<Clip> {
    let content = |c: &Clip| {
        c.labels
            .as_ref()
            .map(|l| l.content.clone())
            .unwrap_or_default()
    };
    let in_a = |c: &Clip| GROUP_A.contains(&content(c).as_str());
    match group {
        Group::All => clips,
        Group::A => clips.into_iter().filter(in_a).collect(),
        Group::B => clips.into_iter().filter(|c| !in_a(c)).collect(),
        Group::HalfEven | Group::HalfOdd => {
            let keep = usize::from(group == Group::HalfOdd);
            let mut seen: HashMap<String, usize> = HashMap::new();
            clips
                .into_iter()
                .filter(|c| {
                    let n = seen.entry(content(c)).or_insert(0);
                    *n += 1;
                    (*n - 1) % 2 == keep
                })
                .collect()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synthetic::walking_motion;
    use phasemp_motion::dataset::Labels;

    fn clips(names: &[&str]) -> Vec<Clip> {
        let motion = walking_motion(2, 30.0, 1.0, 0.0);
        names
            .iter()
            .map(|n| Clip {
                name: n.to_string(),
                labels: Labels::from_file_name(n),
                motion: motion.clone(),
            })
            .collect()
    }

    fn names(clips: &[Clip]) -> Vec<&str> {
        clips.iter().map(|c| c.name.as_str()).collect()
    }

    const LIST: [&str; 7] = [
        "dataset-1_walk_normal_001.bvh",
        "dataset-1_dance_normal_001.bvh",
        "dataset-1_walk_proud_001.bvh",
        "dataset-2_walk-turn-left_tired_001.bvh",
        "dataset-1_dance_happy_001.bvh",
        "dataset-1_walk_tired_001.bvh",
        "unlabelled.bvh",
    ];

    #[test]
    fn locomotion_and_the_rest_split_the_list() {
        for name in &LIST[..6] {
            assert!(
                Labels::from_file_name(name).is_some(),
                "{name} should parse"
            );
        }
        let a = select_group(clips(&LIST), Group::A);
        let b = select_group(clips(&LIST), Group::B);
        assert_eq!(names(&a), [LIST[0], LIST[2], LIST[3], LIST[5]]);
        assert_eq!(names(&b), [LIST[1], LIST[4], LIST[6]]);
        assert_eq!(select_group(clips(&LIST), Group::All).len(), LIST.len());
    }

    #[test]
    fn halves_alternate_within_each_content() {
        let even = select_group(clips(&LIST), Group::HalfEven);
        let odd = select_group(clips(&LIST), Group::HalfOdd);
        // walk: 0, 2, 5 → even 0, 5; odd 2. dance: 1, 4 → even 1; odd 4.
        // walk-turn-left: 3 → even. Unlabelled: 6 → even.
        assert_eq!(names(&even), [LIST[0], LIST[1], LIST[3], LIST[5], LIST[6]]);
        assert_eq!(names(&odd), [LIST[2], LIST[4]]);
    }

    #[test]
    fn names_round_trip_and_unknown_names_list_the_groups() {
        for g in Group::ALL {
            assert_eq!(g.name().parse::<Group>().unwrap(), g);
        }
        let e = "a".parse::<Group>().unwrap_err().to_string();
        assert!(
            e.contains("unknown group 'a'") && e.contains("half-odd"),
            "{e}"
        );
    }
}
