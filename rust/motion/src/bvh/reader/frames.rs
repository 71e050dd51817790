//! The MOTION section: the `Frames:` / `Frame Time:` header, then the frame
//! lines parsed straight from the bytes into translations and rotations.

use glam::{Quat, Vec3};

use super::lines::{labelled, next_nonblank, Lines};
use super::{err, quote, Scale};
use crate::error::Result;
use crate::rotation::axis_rotation;
use crate::skeleton::Skeleton;

/// Frame rates within this relative distance of an integer are snapped to it.
const FPS_SNAP: f64 = 1e-3;

/// `Frames: N` and `Frame Time: t`; returns the frame count and the frame rate.
pub(super) fn parse_header(lines: &mut Lines<'_>) -> Result<(usize, f32)> {
    let Some((ln, l)) = next_nonblank(lines) else {
        return Err(err(
            lines.line,
            "the file ends after MOTION: missing 'Frames:' line",
        ));
    };
    let v = labelled(l, &["frames"]).ok_or_else(|| {
        err(
            ln,
            format!(
                "expected 'Frames: N' after MOTION, found '{}'",
                quote(l.trim())
            ),
        )
    })?;
    let frames: usize = if !v.is_empty() && v.bytes().all(|b| b.is_ascii_digit()) {
        v.parse().ok()
    } else {
        None
    }
    .ok_or_else(|| {
        err(
            ln,
            format!("frame count '{}' is not a whole number", quote(v)),
        )
    })?;
    if frames == 0 {
        return Err(err(ln, "'Frames: 0': the file has no frames"));
    }

    let Some((ln, l)) = next_nonblank(lines) else {
        return Err(err(
            lines.line,
            "the file ends after 'Frames:': missing 'Frame Time:' line",
        ));
    };
    let v = labelled(l, &["frame", "time"]).ok_or_else(|| {
        err(
            ln,
            format!(
                "expected 'Frame Time: seconds', found '{}'",
                quote(l.trim())
            ),
        )
    })?;
    let ft: f64 = fast_float2::parse(v)
        .map_err(|_| err(ln, format!("Frame Time '{}' is not a number", quote(v))))?;
    if !(ft.is_finite() && ft > 0.0) {
        return Err(err(
            ln,
            format!("Frame Time must be positive, got '{}'", quote(v)),
        ));
    }
    let mut fps = 1.0 / ft;
    let r = fps.round();
    if r >= 1.0 && (fps - r).abs() <= FPS_SNAP * fps {
        fps = r;
    }
    let fps32 = fps as f32;
    if !(fps32.is_finite() && fps32 > 0.0) {
        return Err(err(
            ln,
            format!("Frame Time '{}' gives an unusable frame rate", quote(v)),
        ));
    }
    Ok((frames, fps32))
}

/// Where one joint's channel values sit in a frame line.
pub(super) struct Plan {
    /// Rest translation (OFFSET × scale), kept on axes without a position channel.
    pub(super) base: Vec3,
    /// (axis, index in the frame line) of each position channel.
    pub(super) pos: [(usize, usize); 3],
    pub(super) n_pos: usize,
    /// (axis, index in the frame line) of each rotation channel, file order.
    pub(super) rot: [(usize, usize); 3],
    pub(super) n_rot: usize,
}

#[inline]
fn is_hspace(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\r' | 0x0b | 0x0c)
}

#[inline]
fn is_space(b: u8) -> bool {
    is_hspace(b) || b == b'\n'
}

/// The token starting at `start` (up to the next whitespace), for messages.
fn token_at(bytes: &[u8], start: usize) -> String {
    let rest = bytes.get(start..).unwrap_or(&[]);
    let end = rest.iter().position(|&b| is_space(b)).unwrap_or(rest.len());
    quote(&String::from_utf8_lossy(rest.get(..end).unwrap_or(&[])))
}

#[allow(clippy::too_many_arguments)]
pub(super) fn parse_frames(
    bytes: &[u8],
    lines: &mut Lines<'_>,
    frames: usize,
    channels: usize,
    plans: &[Plan],
    skeleton: &Skeleton,
    scale: Scale,
) -> Result<(Vec<Vec3>, Vec<Quat>)> {
    let n = bytes.len();
    let mut p = lines.pos.min(n);
    let mut line = lines.line;
    let joints = plans.len();

    // Every frame line holds `channels` numbers of at least one byte, each
    // followed by a separator: a bound on the frames the rest can hold.
    let room = (n - p) / (2 * channels) + 1;
    let cap = frames.min(room).saturating_mul(joints);
    let mut translations: Vec<Vec3> = Vec::with_capacity(cap);
    let mut rotations: Vec<Quat> = Vec::with_capacity(cap);
    let mut row = vec![0.0f32; channels];

    let mut f = 0usize;
    while f < frames {
        if p >= n {
            return Err(err(
                line,
                format!("the file ends after {f} of {frames} frames ('Frames:' says {frames})"),
            ));
        }
        line += 1;
        let mut count = 0usize;
        loop {
            while p < n && is_hspace(bytes[p]) {
                p += 1;
            }
            if p >= n || bytes[p] == b'\n' {
                break;
            }
            let start = p;
            let rest = bytes.get(p..).unwrap_or(&[]);
            let (v, used) = fast_float2::parse_partial::<f32, _>(rest).map_err(|_| {
                err(
                    line,
                    format!(
                        "frame {}: value '{}' is not a number",
                        f + 1,
                        token_at(bytes, start)
                    ),
                )
            })?;
            p += used;
            if p < n && !is_space(bytes[p]) {
                return Err(err(
                    line,
                    format!(
                        "frame {}: value '{}' is not a number",
                        f + 1,
                        token_at(bytes, start)
                    ),
                ));
            }
            if !v.is_finite() {
                return Err(err(
                    line,
                    format!(
                        "frame {}: value '{}' is not finite",
                        f + 1,
                        token_at(bytes, start)
                    ),
                ));
            }
            if let Some(slot) = row.get_mut(count) {
                *slot = v;
            }
            count += 1;
        }
        let at_eof = p >= n;
        if !at_eof {
            p += 1; // the '\n'
        }
        if count == 0 {
            if at_eof {
                return Err(err(
                    line,
                    format!("the file ends after {f} of {frames} frames ('Frames:' says {frames})"),
                ));
            }
            continue; // a blank line
        }
        if count != channels {
            return Err(err(
                line,
                format!(
                    "frame {}: expected {channels} values (one per channel), got {count}",
                    f + 1
                ),
            ));
        }
        for (j, plan) in plans.iter().enumerate() {
            let mut t = plan.base;
            for &(axis, slot) in plan.pos.get(..plan.n_pos).unwrap_or(&[]) {
                t[axis] = scale.apply(row.get(slot).copied().unwrap_or(0.0));
            }
            if plan.n_pos > 0 && !t.is_finite() {
                let name = skeleton
                    .joints
                    .get(j)
                    .map(|j| j.name.as_str())
                    .unwrap_or("");
                return Err(err(
                    line,
                    format!("frame {}: a position of joint '{name}' is too large", f + 1),
                ));
            }
            let mut q = Quat::IDENTITY;
            for &(axis, slot) in plan.rot.get(..plan.n_rot).unwrap_or(&[]) {
                q *= axis_rotation(axis, row.get(slot).copied().unwrap_or(0.0).to_radians());
            }
            translations.push(t);
            rotations.push(q);
        }
        f += 1;
    }

    // Only whitespace may follow the last frame.
    let mut tail_line = line;
    while p < n {
        let b = bytes[p];
        if b == b'\n' {
            tail_line += 1;
        } else if !is_hspace(b) {
            return Err(err(
                tail_line + 1,
                format!(
                    "extra data after the last frame: 'Frames:' says {frames}, found '{}'",
                    token_at(bytes, p)
                ),
            ));
        }
        p += 1;
    }
    Ok((translations, rotations))
}
