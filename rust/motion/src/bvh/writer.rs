//! The BVH writer.

use std::fmt::Write as _;

use glam::{DQuat, EulerRot, Quat, Vec3};

use super::WriteOptions;
use crate::motion::Motion;
use crate::rotation::EulerOrder;
use crate::skeleton::Channel;

/// Channels written for a root joint whose channel list is empty.
const ROOT_CHANNELS: [Channel; 6] = [
    Channel::Xposition,
    Channel::Yposition,
    Channel::Zposition,
    Channel::Zrotation,
    Channel::Xrotation,
    Channel::Yrotation,
];
/// Channels written for a non-root joint whose channel list is empty.
const JOINT_CHANNELS: [Channel; 3] = [Channel::Zrotation, Channel::Xrotation, Channel::Yrotation];

/// Writes a motion as BVH text.
///
/// * Lengths are multiplied by `opts.scale` (metres → file units), angles are
///   written in degrees, every number with `opts.precision` decimals (trailing
///   zeros dropped). `Frame Time` is written with full precision so that the
///   frame rate reads back exactly.
/// * Each joint keeps its channel list. A joint with an empty list (a skeleton
///   built in code) gets `Xposition Yposition Zposition Zrotation Xrotation
///   Yrotation` if it is a root and `Zrotation Xrotation Yrotation` otherwise.
/// * Rotations become Euler angles in the joint's channel order
///   (the convention of [`crate::rotation::to_euler`], computed in `f64` so that
///   rotations near gimbal lock are written as precisely as any other); from frame to frame each angle is moved by multiples of
///   360°, and with three rotation channels the equivalent triple
///   `(a + 180°, 180° − b, c + 180°)` is used when it is closer, so that curves
///   stay continuous (no jumps of 360° or through gimbal flips).
/// * A joint with fewer than three rotation channels can only carry part of a
///   rotation: with two channels (axes `i`, `j`) the angles of the Euler
///   decomposition in the order `i, j, k` are written and the third is dropped;
///   with one channel, the twist about that axis (swing–twist decomposition).
///   Rotations that the channels can represent are written exactly.
/// * Translations are written only through position channels; on axes without
///   one, the file holds the joint's `OFFSET` and the motion's translation on
///   that axis is not stored.
/// * Joints are written depth first (children in index order), which is the
///   order the reader returns them in: a skeleton already in that order (any
///   skeleton read from a BVH file) round-trips with the same joint indices.
/// * Joint names are written as they are, except that `{`, `}`, `#` and ASCII
///   whitespace other than single spaces between words (which a BVH name cannot
///   hold) become `_`, and an empty name `_`. Any name the reader returns is
///   written unchanged.
pub fn write_string(motion: &Motion, opts: &WriteOptions) -> String {
    let joints = &motion.skeleton.joints;
    let nj = joints.len();
    let frames = motion
        .translations
        .len()
        .min(motion.rotations.len())
        .checked_div(nj)
        .unwrap_or(0);
    let prec = opts.precision;
    let scale = opts.scale;

    let chans: Vec<&[Channel]> = joints
        .iter()
        .map(|j| {
            if !j.channels.is_empty() {
                j.channels.as_slice()
            } else if j.parent.is_none() {
                &ROOT_CHANNELS[..]
            } else {
                &JOINT_CHANNELS[..]
            }
        })
        .collect();
    let total_channels: usize = chans.iter().map(|c| c.len()).sum();

    let mut children: Vec<Vec<usize>> = vec![Vec::new(); nj];
    for (i, j) in joints.iter().enumerate() {
        if let Some(c) = j.parent.and_then(|p| children.get_mut(p)) {
            c.push(i);
        }
    }

    let mut out = String::with_capacity(nj * 160 + frames * (total_channels * (prec + 6) + 1) + 64);
    out.push_str("HIERARCHY\n");

    // Depth-first walk; `order` collects the joints in file order.
    let mut order: Vec<usize> = Vec::with_capacity(nj);
    let mut stack: Vec<(usize, usize)> = Vec::new();
    for root in (0..nj).filter(|&i| joints[i].parent.is_none()) {
        open_joint(&mut out, motion, root, 0, &chans, opts);
        order.push(root);
        stack.push((root, 0));
        while let Some(&(j, next)) = stack.last() {
            let depth = stack.len() - 1;
            if let Some(&c) = children[j].get(next) {
                if let Some(top) = stack.last_mut() {
                    top.1 += 1;
                }
                open_joint(&mut out, motion, c, depth + 1, &chans, opts);
                order.push(c);
                stack.push((c, 0));
            } else {
                if let Some(e) = joints[j].end_site {
                    let ind = indent(depth + 1);
                    let _ = writeln!(out, "{ind}End Site\n{ind}{{");
                    let _ = write!(out, "{ind}\tOFFSET ");
                    push_vec(&mut out, e * scale, prec);
                    let _ = writeln!(out, "\n{ind}}}");
                }
                let _ = writeln!(out, "{}}}", indent(depth));
                stack.pop();
            }
        }
    }

    out.push_str("MOTION\n");
    let _ = writeln!(out, "Frames: {frames}");
    let _ = writeln!(out, "Frame Time: {}", 1.0 / f64::from(motion.fps));

    // Per joint: the rotation axes in file order and the last written angles.
    let rot_axes: Vec<Vec<usize>> = chans
        .iter()
        .map(|c| {
            c.iter()
                .filter(|c| c.is_rotation())
                .map(|c| c.axis())
                .collect()
        })
        .collect();
    let mut prev: Vec<Option<[f32; 3]>> = vec![None; nj];

    for f in 0..frames {
        let mut first = true;
        for &j in &order {
            let t = motion
                .translations
                .get(f * nj + j)
                .copied()
                .unwrap_or(Vec3::ZERO)
                * scale;
            let q = motion
                .rotations
                .get(f * nj + j)
                .copied()
                .unwrap_or(Quat::IDENTITY);
            let angles = euler_angles(&rot_axes[j], q, prev[j]);
            prev[j] = Some(angles);
            let mut k = 0usize;
            for c in chans[j] {
                if !first {
                    out.push(' ');
                }
                first = false;
                let v = if c.is_rotation() {
                    let a = angles.get(k).copied().unwrap_or(0.0);
                    k += 1;
                    a
                } else {
                    t[c.axis()]
                };
                push_num(&mut out, v, prec);
            }
        }
        out.push('\n');
    }
    out
}

fn indent(depth: usize) -> String {
    "\t".repeat(depth)
}

fn open_joint(
    out: &mut String,
    motion: &Motion,
    j: usize,
    depth: usize,
    chans: &[&[Channel]],
    opts: &WriteOptions,
) {
    let joint = &motion.skeleton.joints[j];
    let ind = indent(depth);
    let kw = if joint.parent.is_none() {
        "ROOT"
    } else {
        "JOINT"
    };
    let _ = writeln!(out, "{ind}{kw} {}\n{ind}{{", clean_name(&joint.name));
    let _ = write!(out, "{ind}\tOFFSET ");
    push_vec(out, joint.offset * opts.scale, opts.precision);
    let _ = write!(out, "\n{ind}\tCHANNELS {}", chans[j].len());
    for c in chans[j] {
        out.push(' ');
        out.push_str(c.name());
    }
    out.push('\n');
}

/// The name as the reader will read it back: `{`, `}`, `#` and ASCII whitespace
/// other than single inner spaces (which the reader cannot return) become `_`.
fn clean_name(name: &str) -> String {
    if name.is_empty() {
        return "_".into();
    }
    let n = name.chars().count();
    let mut prev_space = true; // a leading space cannot be read back either
    name.chars()
        .enumerate()
        .map(|(i, c)| {
            let keep_space = c == ' ' && !prev_space && i + 1 < n;
            prev_space = c == ' ';
            if keep_space {
                ' '
            } else if c.is_ascii_whitespace() || matches!(c, '{' | '}' | '#') {
                '_'
            } else {
                c
            }
        })
        .collect()
}

fn push_vec(out: &mut String, v: Vec3, prec: usize) {
    push_num(out, v.x, prec);
    out.push(' ');
    push_num(out, v.y, prec);
    out.push(' ');
    push_num(out, v.z, prec);
}

/// `{:.prec$}` with trailing zeros (and a trailing '.') removed and `-0` as `0`.
fn push_num(out: &mut String, v: f32, prec: usize) {
    let v = if v.is_finite() { v } else { 0.0 };
    let start = out.len();
    let _ = write!(out, "{v:.prec$}");
    if out[start..].contains('.') {
        let trimmed = out[start..]
            .trim_end_matches('0')
            .trim_end_matches('.')
            .len();
        out.truncate(start + trimmed);
    }
    if &out[start..] == "-0" {
        out.truncate(start);
        out.push('0');
    }
}

/// Moves `a` by a multiple of 360° to lie within 180° of `prev`.
fn unwrap_deg(a: f32, prev: f32) -> f32 {
    a + 360.0 * ((prev - a) / 360.0).round()
}

/// The angles (degrees, one per rotation channel, in channel order) that
/// represent `q` on the given axes, as close as possible to the previous
/// frame's angles.
fn euler_angles(axes: &[usize], q: Quat, prev: Option<[f32; 3]>) -> [f32; 3] {
    let q = q.normalize();
    let q = if q.is_finite() { q } else { Quat::IDENTITY };
    let unwrap = |a: [f32; 3]| -> [f32; 3] {
        match prev {
            Some(p) => [
                unwrap_deg(a[0], p[0]),
                unwrap_deg(a[1], p[1]),
                unwrap_deg(a[2], p[2]),
            ],
            None => a,
        }
    };
    match *axes {
        [a, b, c] => match EulerOrder::from_axes(&[a, b, c]) {
            Some(order) => {
                let e = euler_deg(order, q);
                let first = unwrap(e);
                let Some(p) = prev else { return first };
                let second = unwrap([e[0] + 180.0, 180.0 - e[1], e[2] + 180.0]);
                let dist = |x: [f32; 3]| (0..3).map(|i| (x[i] - p[i]).abs()).sum::<f32>();
                if dist(second) < dist(first) {
                    second
                } else {
                    first
                }
            }
            // Repeated axes (only possible in a skeleton built by hand): carry
            // the twist about the first axis.
            None => unwrap([twist_deg(q, a), 0.0, 0.0]),
        },
        [a, b] if a != b => {
            let order = EulerOrder::from_axes(&[a, b, 3 - a - b]);
            match order {
                Some(order) => {
                    let e = euler_deg(order, q);
                    unwrap([e[0], e[1], 0.0])
                }
                None => unwrap([twist_deg(q, a), 0.0, 0.0]),
            }
        }
        [a, ..] => unwrap([twist_deg(q, a), 0.0, 0.0]),
        [] => [0.0; 3],
    }
}

/// [`crate::rotation::to_euler`] in `f64`, in degrees.
fn euler_deg(order: EulerOrder, q: Quat) -> [f32; 3] {
    let rot = match order {
        EulerOrder::XYZ => EulerRot::XYZ,
        EulerOrder::XZY => EulerRot::XZY,
        EulerOrder::YXZ => EulerRot::YXZ,
        EulerOrder::YZX => EulerRot::YZX,
        EulerOrder::ZXY => EulerRot::ZXY,
        EulerOrder::ZYX => EulerRot::ZYX,
    };
    let d = DQuat::from_xyzw(q.x.into(), q.y.into(), q.z.into(), q.w.into()).normalize();
    let (a, b, c) = d.to_euler(rot);
    [
        a.to_degrees() as f32,
        b.to_degrees() as f32,
        c.to_degrees() as f32,
    ]
}

/// The angle (degrees) of the twist of `q` about axis `axis` (0 = X).
fn twist_deg(q: Quat, axis: usize) -> f32 {
    let c = match axis {
        0 => q.x,
        1 => q.y,
        _ => q.z,
    };
    if c == 0.0 && q.w == 0.0 {
        return 0.0;
    }
    (2.0 * c.atan2(q.w)).to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::{from_euler, to_euler};

    #[test]
    fn numbers_are_trimmed() {
        let mut s = String::new();
        for (v, want) in [
            (1.5f32, "1.5"),
            (0.0, "0"),
            (-0.0000001, "0"),
            (100.0, "100"),
            (-2.25, "-2.25"),
        ] {
            s.clear();
            push_num(&mut s, v, 6);
            assert_eq!(s, want);
        }
        s.clear();
        push_num(&mut s, 120.0, 0);
        assert_eq!(s, "120");
    }

    #[test]
    fn f64_euler_matches_the_crate_convention() {
        let q = Quat::from_scaled_axis(Vec3::new(0.3, -1.1, 0.7));
        for order in EulerOrder::ALL {
            let a = euler_deg(order, q);
            let b = to_euler(order, q).map(f32::to_degrees);
            for k in 0..3 {
                assert!((a[k] - b[k]).abs() < 1e-3, "{order:?}");
            }
        }
    }

    #[test]
    fn names_are_kept_when_readable() {
        assert_eq!(clean_name("Left Hand"), "Left Hand");
        assert_eq!(clean_name("a  b"), "a _b");
        assert_eq!(clean_name(" x\t{y}# "), "_x__y___");
        assert_eq!(clean_name(""), "_");
    }

    #[test]
    fn unwrapping_keeps_angles_close() {
        assert_eq!(unwrap_deg(-179.0, 179.0), 181.0);
        assert_eq!(unwrap_deg(10.0, 725.0), 730.0);
    }

    #[test]
    fn gimbal_alternative_is_the_same_rotation() {
        let order = EulerOrder::ZXY;
        let q = from_euler(order, [0.3, 1.2, -0.4]);
        let prev = Some([200.0, 100.0, 150.0]);
        let e = euler_angles(&order.axes(), q, prev).map(f32::to_radians);
        assert!(from_euler(order, e).dot(q).abs() > 1.0 - 1e-6);
    }

    #[test]
    fn partial_rotation_channels() {
        let q = Quat::from_rotation_z(0.5);
        let e = euler_angles(&[2], q, None);
        assert!((e[0] - 0.5f32.to_degrees()).abs() < 1e-4);
        let q = Quat::from_rotation_y(0.2) * Quat::from_rotation_x(-0.7);
        let e = euler_angles(&[1, 0], q, None);
        assert!((e[0] - 0.2f32.to_degrees()).abs() < 1e-3);
        assert!((e[1] + 0.7f32.to_degrees()).abs() < 1e-3);
    }
}
