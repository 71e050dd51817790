//! The AMC motion file: numbered frames, one line per bone.

use std::collections::HashMap;

use super::lines::{clip, err, lines, number};
use super::skeleton_file::{AngleUnit, Asf};
use crate::error::Result;

/// The values of an AMC file, laid out for an [`Asf`]: per frame, the root's
/// values in its `order`, then each bone's in its `dof` order, bones in
/// [`Asf::bones`] order ([`Layout`]).
#[derive(Clone, Debug, PartialEq)]
pub struct AmcFrames {
    /// `[frames × Layout::width]`, in file units (angles as `angle` says).
    pub values: Vec<f64>,
    pub frames: usize,
    /// The unit of the angles: the AMC's `:DEGREES` / `:RADIANS`, else the ASF's.
    pub angle: AngleUnit,
}

/// Where each bone's values start in a frame of [`AmcFrames::values`].
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// Start of bone `i`'s values (index 0 is the root, then [`Asf::bones`]).
    pub start: Vec<usize>,
    /// Values per frame.
    pub width: usize,
}

impl Layout {
    pub fn of(asf: &Asf) -> Layout {
        let mut start = Vec::with_capacity(asf.bones.len() + 1);
        let mut width = 0;
        start.push(0);
        width += asf.root.order.len();
        for b in &asf.bones {
            start.push(width);
            width += b.dof.len();
        }
        Layout { start, width }
    }
}

/// Parses AMC text for the skeleton `asf`.
///
/// Lines starting with `:` are directives (`:FULLY-SPECIFIED`, `:DEGREES`,
/// `:RADIANS`; others are skipped). A line holding one whole number starts a
/// frame; frames are numbered one after another. Each other line is a bone
/// name and exactly as many numbers as its `dof` (the root: its `order`); a
/// bone a frame does not list keeps its rest pose in that frame.
pub fn parse_amc(text: &str, asf: &Asf) -> Result<AmcFrames> {
    let layout = Layout::of(asf);
    let index: HashMap<&str, usize> = std::iter::once("root")
        .chain(asf.bones.iter().map(|b| b.name.as_str()))
        .enumerate()
        .map(|(i, n)| (n, i))
        .collect();
    let count = |bone: usize| {
        if bone == 0 {
            asf.root.order.len()
        } else {
            asf.bones[bone - 1].dof.len()
        }
    };
    let mut angle = asf.units.angle;
    let mut values: Vec<f64> = Vec::new();
    let mut frames = 0usize;
    let mut number_of_last: Option<i64> = None;
    // The line each bone was last given on in the current frame.
    let mut seen: Vec<usize> = vec![0; layout.start.len()];
    let mut last_line = 0;

    for (n, line) in lines(text) {
        last_line = n;
        if let Some(directive) = line.strip_prefix(':') {
            match directive.trim().to_ascii_lowercase().as_str() {
                "degrees" | "degree" | "deg" => angle = AngleUnit::Degrees,
                "radians" | "radian" | "rad" => angle = AngleUnit::Radians,
                _ => {}
            }
            continue;
        }
        let mut tokens = line.split_ascii_whitespace();
        let first = tokens.next().unwrap_or("");
        let rest: Vec<&str> = tokens.collect();
        if rest.is_empty() && first.bytes().all(|b| b.is_ascii_digit()) {
            let k: i64 = first
                .parse()
                .map_err(|_| err(n, format!("frame number '{}' is too large", clip(first))))?;
            if let Some(prev) = number_of_last {
                if prev.checked_add(1) != Some(k) {
                    return Err(err(
                        n,
                        format!("frame {k} follows frame {prev}: frames must be numbered one after another"),
                    ));
                }
            }
            number_of_last = Some(k);
            frames += 1;
            values.resize(values.len() + layout.width, 0.0);
            seen.fill(0);
            continue;
        }
        if frames == 0 {
            return Err(err(
                n,
                format!("'{}' comes before the first frame number", clip(first)),
            ));
        }
        let Some(&bone) = index.get(first) else {
            return Err(err(
                n,
                format!("the skeleton has no bone '{}'", clip(first)),
            ));
        };
        if seen[bone] != 0 {
            return Err(err(
                n,
                format!(
                    "bone '{}' is given twice in frame {} (also on line {})",
                    clip(first),
                    number_of_last.unwrap_or(0),
                    seen[bone]
                ),
            ));
        }
        seen[bone] = n;
        let want = count(bone);
        if rest.len() != want {
            return Err(err(
                n,
                format!(
                    "bone '{}' has {want} degrees of freedom in the skeleton, found {} values",
                    clip(first),
                    rest.len()
                ),
            ));
        }
        let at = (frames - 1) * layout.width + layout.start[bone];
        for (slot, t) in values[at..at + want].iter_mut().zip(&rest) {
            *slot = number(t, n, first)?;
        }
    }
    if frames == 0 {
        return Err(err(
            last_line.max(1),
            "the file has no frames (no frame number line)",
        ));
    }
    Ok(AmcFrames {
        values,
        frames,
        angle,
    })
}
