//! The BVH reader: a line-based hierarchy parser and a byte-level frame parser.
//!
//! The hierarchy is small and parsed token by token with full checks. The frame
//! data is the bulk of a file and is parsed straight from the bytes: no
//! allocation per value or per line, floats by `fast_float2`, output vectors
//! preallocated (bounded by what the remaining bytes could possibly hold, so a
//! lying `Frames:` count cannot make the reader allocate without limit).
//!
//! * `lines` — the line cursor, the tokenizer, `Label: value` lines;
//! * `hierarchy` — the HIERARCHY section (joints in file units);
//! * `frames` — the MOTION section's header and frame lines;
//! * here, [`parse`]: the skeleton in metres, where each channel lands in a
//!   frame line, and the error helpers the parts share.

mod frames;
mod hierarchy;
mod lines;

use std::sync::Arc;

use glam::Vec3;

use super::ReadOptions;
use crate::error::{MotionError, Result};
use crate::motion::Motion;
use crate::skeleton::{Joint, Skeleton};
use frames::{parse_frames, parse_header, Plan};
use hierarchy::parse_hierarchy;
use lines::Lines;

fn err(line: usize, message: impl Into<String>) -> MotionError {
    MotionError::Bvh {
        path: None,
        line: line.max(1),
        message: message.into(),
    }
}

/// Shortens a token for an error message (at most 40 characters).
fn quote(tok: &str) -> String {
    if tok.chars().count() > 40 {
        let mut s: String = tok.chars().take(40).collect();
        s.push('…');
        s
    } else {
        tok.to_string()
    }
}

/// Parses BVH text into a [`Motion`] (see the [module docs](super) for what is
/// accepted and how channels become translations and rotations).
///
/// The result's skeleton has the joints in file order (depth first), each with its
/// channel list, `OFFSET` and `End Site` offset in metres (× `opts.scale`).
/// `translations` and `rotations` are `[frames * joints]`.
///
/// # Errors
/// [`MotionError::Bvh`] (with `path: None`) for any malformed text, naming the
/// 1-based line; [`MotionError::Invalid`] when `opts.scale` is not finite and
/// non-zero.
pub fn parse(text: &str, opts: &ReadOptions) -> Result<Motion> {
    if !(opts.scale.is_finite() && opts.scale != 0.0) {
        return Err(MotionError::Invalid(format!(
            "ReadOptions::scale must be finite and non-zero, got {}",
            opts.scale
        )));
    }
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = Lines::new(text);
    let raw = parse_hierarchy(&mut lines)?;
    let motion_line = lines.line;
    let (frames, fps) = parse_header(&mut lines)?;
    let scale = Scale::new(opts.scale);

    // Skeleton in metres.
    let mut joints = Vec::with_capacity(raw.len());
    for r in &raw {
        let offset = scaled(r.offset, scale).ok_or_else(|| {
            err(
                r.offset_line,
                format!("OFFSET of joint '{}' is too large", r.name),
            )
        })?;
        let end_site = match r.end_site {
            Some(e) => Some(scaled(e, scale).ok_or_else(|| {
                err(
                    r.line,
                    format!("End Site OFFSET of joint '{}' is too large", r.name),
                )
            })?),
            None => None,
        };
        joints.push(Joint {
            name: r.name.clone(),
            parent: r.parent,
            offset,
            channels: r.channels.clone(),
            end_site,
        });
    }
    let skeleton = Skeleton::new(joints).map_err(|e| err(1, e.to_string()))?;

    // Where each joint's channels land in a frame line.
    let mut plans = Vec::with_capacity(skeleton.len());
    let mut slot = 0usize;
    for j in &skeleton.joints {
        let mut plan = Plan {
            base: j.offset,
            pos: [(0, 0); 3],
            n_pos: 0,
            rot: [(0, 0); 3],
            n_rot: 0,
        };
        for c in &j.channels {
            // At most three of each kind: the hierarchy parser rejects repeats.
            if c.is_rotation() {
                if let Some(e) = plan.rot.get_mut(plan.n_rot) {
                    *e = (c.axis(), slot);
                    plan.n_rot += 1;
                }
            } else if let Some(e) = plan.pos.get_mut(plan.n_pos) {
                *e = (c.axis(), slot);
                plan.n_pos += 1;
            }
            slot += 1;
        }
        plans.push(plan);
    }
    let channels = slot;
    if channels == 0 {
        return Err(err(
            motion_line,
            "no joint has CHANNELS, so the MOTION section cannot carry any data",
        ));
    }

    let (translations, rotations) = parse_frames(
        text.as_bytes(),
        &mut lines,
        frames,
        channels,
        &plans,
        &skeleton,
        scale,
    )?;

    Ok(Motion {
        skeleton: Arc::new(skeleton),
        fps,
        translations,
        rotations,
    })
}

/// File units → metres. When the scale is the inverse of a whole number (0.01,
/// 0.001, 1) values are divided by that number, so that `93.523` cm becomes the
/// `f32` nearest to 0.93523 m rather than one rounding step away.
#[derive(Clone, Copy)]
struct Scale {
    mul: f32,
    div: Option<f32>,
}

impl Scale {
    fn new(scale: f32) -> Scale {
        let inv = 1.0 / f64::from(scale);
        let r = inv.round();
        let div = ((1.0..1e7).contains(&r) && (inv - r).abs() <= 1e-6 * r).then_some(r as f32);
        Scale { mul: scale, div }
    }

    #[inline]
    fn apply(self, v: f32) -> f32 {
        match self.div {
            Some(d) => v / d,
            None => v * self.mul,
        }
    }
}

fn scaled(v: [f64; 3], scale: Scale) -> Option<Vec3> {
    let out = Vec3::new(
        scale.apply(v[0] as f32),
        scale.apply(v[1] as f32),
        scale.apply(v[2] as f32),
    );
    out.is_finite().then_some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opts() -> ReadOptions {
        ReadOptions::default()
    }

    const SMALL: &str = "HIERARCHY\nROOT Hips\n{\n  OFFSET 1 2 3\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n  JOINT Spine\n  {\n    OFFSET 0 10 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n    End Site\n    {\n      OFFSET 0 5 0\n    }\n  }\n}\nMOTION\nFrames: 2\nFrame Time: 0.0333333\n10 20 30 0 0 90 1 2 3\n11 21 31 0 0 0 0 0 0\n";

    #[test]
    fn small_file() {
        let m = parse(SMALL, &opts()).unwrap();
        assert_eq!(m.fps, 30.0);
        assert_eq!(m.frames(), 2);
        assert_eq!(m.joints(), 2);
        assert!((m.translation(0, 0) - Vec3::new(0.1, 0.2, 0.3)).length() < 1e-6);
        assert!((m.translation(0, 1) - Vec3::new(0.0, 0.1, 0.0)).length() < 1e-6);
        assert_eq!(
            m.skeleton.joints[1].end_site,
            Some(Vec3::new(0.0, 0.05, 0.0))
        );
        let q = m.rotation(0, 0);
        assert!((q * Vec3::Z - Vec3::X).length() < 1e-5); // Ry(90): Z → X
    }

    #[test]
    fn fps_snaps_only_near_integers() {
        let with_ft = |ft: &str| {
            let t = SMALL.replace("Frame Time: 0.0333333", &format!("Frame Time: {ft}"));
            parse(&t, &opts()).unwrap().fps
        };
        assert_eq!(with_ft(".0083333"), 120.0);
        assert_eq!(with_ft("0.033333"), 30.0);
        assert!((with_ft("0.04") - 25.0).abs() < 1e-4);
        assert!((with_ft("0.0333667") - 29.97).abs() < 1e-3);
    }
}
