//! The ASF skeleton file: units, root, bones and hierarchy.

use std::collections::HashMap;

use super::lines::{clip, err, lines, number, numbers};
use crate::error::Result;

/// The unit of the file's angles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AngleUnit {
    Degrees,
    Radians,
}

impl AngleUnit {
    /// Radians per file unit.
    pub fn radians(self) -> f64 {
        match self {
            AngleUnit::Degrees => std::f64::consts::PI / 180.0,
            AngleUnit::Radians => 1.0,
        }
    }
}

/// The `:units` section.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Units {
    /// `length`: the file's lengths are inches × this (CMU's files say 0.45).
    pub length: f64,
    /// `angle`: `deg` or `rad`.
    pub angle: AngleUnit,
    /// `mass` (read and checked; nothing uses it).
    pub mass: f64,
}

impl Default for Units {
    fn default() -> Self {
        Units {
            length: 1.0,
            angle: AngleUnit::Degrees,
            mass: 1.0,
        }
    }
}

impl Units {
    /// Metres per length unit of the file: an inch (0.0254 m) / `length`.
    pub fn metres_per_unit(&self) -> f64 {
        0.0254 / self.length
    }
}

/// One degree of freedom of a bone (`dof`) or of the root (`order`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dof {
    Tx,
    Ty,
    Tz,
    Rx,
    Ry,
    Rz,
    /// Bone length change (`l`).
    L,
}

impl Dof {
    fn parse(s: &str) -> Option<Dof> {
        Some(match s.to_ascii_lowercase().as_str() {
            "tx" => Dof::Tx,
            "ty" => Dof::Ty,
            "tz" => Dof::Tz,
            "rx" => Dof::Rx,
            "ry" => Dof::Ry,
            "rz" => Dof::Rz,
            "l" => Dof::L,
            _ => return None,
        })
    }
}

/// Axes in the order rotations are applied: `XYZ` is `[0, 1, 2]`, X first,
/// so the rotation is `Rz · Ry · Rx`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AxisOrder(pub [usize; 3]);

impl AxisOrder {
    pub const XYZ: AxisOrder = AxisOrder([0, 1, 2]);

    fn parse(s: &str) -> Option<AxisOrder> {
        let b = s.as_bytes();
        if b.len() != 3 {
            return None;
        }
        let mut axes = [0usize; 3];
        for (a, c) in axes.iter_mut().zip(b) {
            *a = match c.to_ascii_uppercase() {
                b'X' => 0,
                b'Y' => 1,
                b'Z' => 2,
                _ => return None,
            };
        }
        let distinct = axes[0] != axes[1] && axes[1] != axes[2] && axes[0] != axes[2];
        distinct.then_some(AxisOrder(axes))
    }
}

/// The `:root` section.
#[derive(Clone, Debug, PartialEq)]
pub struct Root {
    /// What each of the root's values in an AMC frame is (`order`).
    pub order: Vec<Dof>,
    /// Order of the root's rotations (`axis`).
    pub axis: AxisOrder,
    /// Rest position, file lengths.
    pub position: [f64; 3],
    /// Rest orientation, x y z angles in file angle units.
    pub orientation: [f64; 3],
}

impl Default for Root {
    fn default() -> Self {
        Root {
            order: vec![Dof::Tx, Dof::Ty, Dof::Tz, Dof::Rx, Dof::Ry, Dof::Rz],
            axis: AxisOrder::XYZ,
            position: [0.0; 3],
            orientation: [0.0; 3],
        }
    }
}

/// One bone of `:bonedata`.
#[derive(Clone, Debug, PartialEq)]
pub struct Bone {
    pub name: String,
    /// Direction at rest, in the world frame.
    pub direction: [f64; 3],
    /// Length, file units.
    pub length: f64,
    /// The bone's axis frame: x y z angles in file angle units, and their order.
    pub axis: [f64; 3],
    pub axis_order: AxisOrder,
    /// The bone's values in an AMC frame, in this order.
    pub dof: Vec<Dof>,
    /// The parent bone (index into [`Asf::bones`]); `None`: the root.
    pub parent: Option<usize>,
    /// Line of the bone's `begin`.
    pub line: usize,
}

/// A parsed ASF file.
#[derive(Clone, Debug, PartialEq)]
pub struct Asf {
    pub units: Units,
    pub root: Root,
    /// Bones in hierarchy order: each after its parent, children in the order
    /// `:hierarchy` lists them.
    pub bones: Vec<Bone>,
}

#[derive(Clone, Copy, PartialEq)]
enum Section {
    None,
    Units,
    Root,
    BoneData,
    Hierarchy,
    /// `:documentation`, `:version`, `:name`, `:skin`, … (skipped).
    Other,
}

#[derive(Default)]
struct PartBone {
    name: Option<String>,
    direction: Option<[f64; 3]>,
    length: Option<f64>,
    axis: [f64; 3],
    axis_order: Option<AxisOrder>,
    dof: Vec<Dof>,
    line: usize,
}

/// Parses ASF text.
///
/// Sections other than `:units`, `:root`, `:bonedata` and `:hierarchy` are
/// skipped, as are bone keys other than `name`, `direction`, `length`, `axis`
/// and `dof` (`id`, `limits` and their continuation lines, `bodymass`…).
pub fn parse_asf(text: &str) -> Result<Asf> {
    let mut units = Units::default();
    let mut root: Option<Root> = None;
    let mut bones: Vec<Bone> = Vec::new();
    let mut section = Section::None;
    let mut bone: Option<PartBone> = None;
    // (parent, child, line) pairs of `:hierarchy`.
    let mut links: Vec<(String, String, usize)> = Vec::new();
    let mut in_hierarchy_block = false;
    let mut saw_hierarchy = false;
    let mut last_line = 0;

    for (n, line) in lines(text) {
        last_line = n;
        let tokens: Vec<&str> = line.split_ascii_whitespace().collect();
        let (key, rest) = match tokens.split_first() {
            Some((k, r)) => (*k, r),
            None => continue,
        };
        if let Some(name) = key.strip_prefix(':') {
            if let Some(b) = &bone {
                return Err(err(
                    n,
                    format!(
                        "section :{} starts inside the bone that begins on line {} (no `end`)",
                        clip(name),
                        b.line
                    ),
                ));
            }
            if in_hierarchy_block {
                return Err(err(
                    n,
                    format!(
                        "section :{} starts inside :hierarchy (no `end`)",
                        clip(name)
                    ),
                ));
            }
            section = match name.to_ascii_lowercase().as_str() {
                "units" => Section::Units,
                "root" => {
                    if root.is_some() {
                        return Err(err(n, "a second :root section"));
                    }
                    root = Some(Root::default());
                    Section::Root
                }
                "bonedata" => Section::BoneData,
                "hierarchy" => {
                    if saw_hierarchy {
                        return Err(err(n, "a second :hierarchy section"));
                    }
                    saw_hierarchy = true;
                    Section::Hierarchy
                }
                _ => Section::Other,
            };
            // Some writers put a value on the section line (`:units length 1`).
            if !rest.is_empty() && matches!(section, Section::Units | Section::Root) {
                let (k, r) = (rest[0], &rest[1..]);
                match section {
                    Section::Units => unit_line(&mut units, k, r, n)?,
                    _ => root_line(root.as_mut().expect("set above"), k, r, n)?,
                }
            }
            continue;
        }
        match section {
            Section::None => {
                return Err(err(
                    n,
                    format!(
                        "expected a section such as :units, :root or :bonedata, found '{}'",
                        clip(key)
                    ),
                ))
            }
            Section::Other => {}
            Section::Units => unit_line(&mut units, key, rest, n)?,
            Section::Root => root_line(root.as_mut().expect("set with the section"), key, rest, n)?,
            Section::BoneData => {
                let lower = key.to_ascii_lowercase();
                match (&mut bone, lower.as_str()) {
                    (None, "begin") => {
                        bone = Some(PartBone {
                            line: n,
                            ..PartBone::default()
                        })
                    }
                    (None, _) => {
                        return Err(err(
                            n,
                            format!("expected `begin` of a bone, found '{}'", clip(key)),
                        ))
                    }
                    (Some(b), "begin") => {
                        return Err(err(
                            n,
                            format!(
                                "`begin` inside the bone that begins on line {} (no `end`)",
                                b.line
                            ),
                        ))
                    }
                    (Some(_), "end") => {
                        let b = bone.take().expect("matched Some");
                        bones.push(finish_bone(b, &bones)?);
                    }
                    (Some(b), _) => bone_line(b, &lower, rest, n)?,
                }
            }
            Section::Hierarchy => match key.to_ascii_lowercase().as_str() {
                "begin" if !in_hierarchy_block => in_hierarchy_block = true,
                "end" if in_hierarchy_block => in_hierarchy_block = false,
                _ if in_hierarchy_block => {
                    if rest.is_empty() {
                        return Err(err(
                            n,
                            format!(
                                "'{}' names no children (expected `parent child…`)",
                                clip(key)
                            ),
                        ));
                    }
                    for child in rest {
                        links.push((key.to_string(), child.to_string(), n));
                    }
                }
                _ => {
                    return Err(err(
                        n,
                        format!(
                            "expected `begin` or `end` of :hierarchy, found '{}'",
                            clip(key)
                        ),
                    ))
                }
            },
        }
    }
    if let Some(b) = bone {
        return Err(err(
            last_line,
            format!(
                "the file ends inside the bone that begins on line {} (no `end`)",
                b.line
            ),
        ));
    }
    if in_hierarchy_block {
        return Err(err(last_line, "the file ends inside :hierarchy (no `end`)"));
    }
    let Some(root) = root else {
        return Err(err(last_line.max(1), "the file has no :root section"));
    };
    let bones = link(bones, &links, last_line)?;
    Ok(Asf { units, root, bones })
}

fn unit_line(units: &mut Units, key: &str, rest: &[&str], n: usize) -> Result<()> {
    let value = rest
        .first()
        .ok_or_else(|| err(n, format!(":units {}: no value", clip(key))))?;
    match key.to_ascii_lowercase().as_str() {
        "length" => {
            let v = number(value, n, ":units length")?;
            if v <= 0.0 {
                return Err(err(n, format!(":units length must be positive, found {v}")));
            }
            units.length = v;
        }
        "mass" => units.mass = number(value, n, ":units mass")?,
        "angle" => {
            units.angle = match value.to_ascii_lowercase().as_str() {
                "deg" | "degree" | "degrees" => AngleUnit::Degrees,
                "rad" | "radian" | "radians" => AngleUnit::Radians,
                _ => {
                    return Err(err(
                        n,
                        format!(":units angle: expected deg or rad, found '{}'", clip(value)),
                    ))
                }
            }
        }
        // Other units (time…) are not used.
        _ => {}
    }
    Ok(())
}

fn root_line(root: &mut Root, key: &str, rest: &[&str], n: usize) -> Result<()> {
    match key.to_ascii_lowercase().as_str() {
        "order" => {
            let mut order = Vec::with_capacity(rest.len());
            for t in rest {
                let d = Dof::parse(t).filter(|d| *d != Dof::L).ok_or_else(|| {
                    err(
                        n,
                        format!(
                            ":root order: expected TX, TY, TZ, RX, RY or RZ, found '{}'",
                            clip(t)
                        ),
                    )
                })?;
                if order.contains(&d) {
                    return Err(err(
                        n,
                        format!(":root order names {} twice", t.to_ascii_uppercase()),
                    ));
                }
                order.push(d);
            }
            root.order = order;
        }
        "axis" => {
            let t = rest.first().copied().unwrap_or("");
            root.axis = AxisOrder::parse(t).ok_or_else(|| {
                err(
                    n,
                    format!(
                        ":root axis: expected an order such as XYZ, found '{}'",
                        clip(t)
                    ),
                )
            })?;
        }
        "position" => root.position = numbers::<3>(rest, n, ":root position")?,
        "orientation" => root.orientation = numbers::<3>(rest, n, ":root orientation")?,
        _ => {}
    }
    Ok(())
}

fn bone_line(b: &mut PartBone, key: &str, rest: &[&str], n: usize) -> Result<()> {
    match key {
        "name" => {
            let name = match rest {
                [name] => *name,
                [] => return Err(err(n, "name: no bone name")),
                _ => return Err(err(n, "name: a bone name is one word")),
            };
            b.name = Some(name.to_string());
        }
        "direction" => b.direction = Some(numbers::<3>(rest, n, "direction")?),
        "length" => {
            let [l] = numbers::<1>(rest, n, "length")?;
            if l < 0.0 {
                return Err(err(n, format!("length must not be negative, found {l}")));
            }
            b.length = Some(l);
        }
        "axis" => {
            b.axis = numbers::<3>(rest, n, "axis")?;
            let t = rest.get(3).copied().unwrap_or("XYZ");
            b.axis_order = Some(AxisOrder::parse(t).ok_or_else(|| {
                err(
                    n,
                    format!("axis: expected an order such as XYZ, found '{}'", clip(t)),
                )
            })?);
        }
        "dof" => {
            let mut dof = Vec::with_capacity(rest.len());
            for t in rest {
                let d = Dof::parse(t).ok_or_else(|| {
                    err(
                        n,
                        format!(
                            "dof: expected rx, ry, rz, tx, ty, tz or l, found '{}'",
                            clip(t)
                        ),
                    )
                })?;
                if dof.contains(&d) {
                    return Err(err(
                        n,
                        format!("dof names {} twice", t.to_ascii_lowercase()),
                    ));
                }
                dof.push(d);
            }
            b.dof = dof;
        }
        // id, limits (and their continuation lines), bodymass, cofmass…
        _ => {}
    }
    Ok(())
}

fn finish_bone(b: PartBone, done: &[Bone]) -> Result<Bone> {
    let name = b
        .name
        .ok_or_else(|| err(b.line, "this bone has no `name`"))?;
    if name.eq_ignore_ascii_case("root") {
        return Err(err(
            b.line,
            "a bone may not be called 'root' (the :root section is)",
        ));
    }
    if let Some(other) = done.iter().find(|o| o.name == name) {
        return Err(err(
            b.line,
            format!(
                "bone '{}' is defined twice (also on line {})",
                clip(&name),
                other.line
            ),
        ));
    }
    let direction = b
        .direction
        .ok_or_else(|| err(b.line, format!("bone '{}' has no `direction`", clip(&name))))?;
    let length = b
        .length
        .ok_or_else(|| err(b.line, format!("bone '{}' has no `length`", clip(&name))))?;
    Ok(Bone {
        name,
        direction,
        length,
        axis: b.axis,
        axis_order: b.axis_order.unwrap_or(AxisOrder::XYZ),
        dof: b.dof,
        parent: None,
        line: b.line,
    })
}

/// Sets every bone's parent from the `:hierarchy` links and orders the bones
/// depth first from the root.
fn link(
    bones: Vec<Bone>,
    links: &[(String, String, usize)],
    last_line: usize,
) -> Result<Vec<Bone>> {
    let index: HashMap<&str, usize> = bones
        .iter()
        .enumerate()
        .map(|(i, b)| (b.name.as_str(), i))
        .collect();
    // Parent of each bone in file order: None unset, Some(None) the root.
    let mut parent: Vec<Option<Option<usize>>> = vec![None; bones.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); bones.len() + 1];
    let find = |name: &str, line: usize| {
        index.get(name).copied().ok_or_else(|| {
            err(
                line,
                format!(
                    ":hierarchy names '{}', which :bonedata does not define",
                    clip(name)
                ),
            )
        })
    };
    for (p, c, line) in links {
        let p_index = if p.eq_ignore_ascii_case("root") {
            None
        } else {
            Some(find(p, *line)?)
        };
        if c.eq_ignore_ascii_case("root") {
            return Err(err(*line, "the root cannot be a child"));
        }
        let c_index = find(c, *line)?;
        if parent[c_index].is_some() {
            return Err(err(
                *line,
                format!("bone '{}' is given a second parent", clip(c)),
            ));
        }
        parent[c_index] = Some(p_index);
        children[p_index.map_or(0, |i| i + 1)].push(c_index);
    }
    // Depth first from the root; a bone not reached has no parent or sits in a loop.
    let mut order: Vec<usize> = Vec::with_capacity(bones.len());
    let mut stack: Vec<usize> = children[0].iter().rev().copied().collect();
    while let Some(b) = stack.pop() {
        order.push(b);
        stack.extend(children[b + 1].iter().rev().copied());
    }
    if order.len() != bones.len() {
        let reached: std::collections::HashSet<usize> = order.iter().copied().collect();
        let lost = (0..bones.len()).find(|i| !reached.contains(i)).unwrap_or(0);
        let b = &bones[lost];
        let why = if parent[lost].is_none() {
            "has no parent in :hierarchy"
        } else {
            "is not connected to the root (its parents form a loop)"
        };
        let line = if parent[lost].is_none() {
            b.line
        } else {
            last_line
        };
        return Err(err(line, format!("bone '{}' {why}", clip(&b.name))));
    }
    let mut new_index = vec![0usize; bones.len()];
    for (k, &b) in order.iter().enumerate() {
        new_index[b] = k;
    }
    let mut slots: Vec<Option<Bone>> = bones.into_iter().map(Some).collect();
    Ok(order
        .iter()
        .map(|&b| {
            let mut bone = slots[b].take().expect("each bone once");
            bone.parent = parent[b].flatten().map(|p| new_index[p]);
            bone
        })
        .collect())
}
