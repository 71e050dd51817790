//! The BVH reader: a line-based hierarchy parser and a byte-level frame parser.
//!
//! The hierarchy is small and parsed token by token with full checks. The frame
//! data is the bulk of a file and is parsed straight from the bytes: no
//! allocation per value or per line, floats by `fast_float2`, output vectors
//! preallocated (bounded by what the remaining bytes could possibly hold, so a
//! lying `Frames:` count cannot make the reader allocate without limit).

use std::collections::HashMap;
use std::sync::Arc;

use glam::{Quat, Vec3};

use super::ReadOptions;
use crate::error::{MotionError, Result};
use crate::motion::Motion;
use crate::rotation::axis_rotation;
use crate::skeleton::{Channel, Joint, Skeleton};

/// Frame rates within this relative distance of an integer are snapped to it.
const FPS_SNAP: f64 = 1e-3;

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

/// A cursor over the lines of the text that remembers the byte position, so
/// that the frame parser can take over where the header ends.
struct Lines<'a> {
    text: &'a str,
    /// Byte offset of the start of the next line.
    pos: usize,
    /// 1-based number of the line last returned (0 before the first).
    line: usize,
}

impl<'a> Lines<'a> {
    fn new(text: &'a str) -> Self {
        Lines {
            text,
            pos: 0,
            line: 0,
        }
    }

    fn next_line(&mut self) -> Option<(usize, &'a str)> {
        let rest = self.text.get(self.pos..).filter(|r| !r.is_empty())?;
        let (l, adv) = match rest.find('\n') {
            Some(i) => (rest.get(..i).unwrap_or(""), i + 1),
            None => (rest, rest.len()),
        };
        self.pos += adv;
        self.line += 1;
        Some((self.line, l.strip_suffix('\r').unwrap_or(l)))
    }
}

/// Splits a hierarchy line into tokens: whitespace separated words, with `{`
/// and `}` always tokens of their own and `#` starting a comment.
fn tokenize<'a>(line: &'a str, out: &mut Vec<&'a str>) {
    out.clear();
    let line = match line.find('#') {
        Some(i) => line.get(..i).unwrap_or(""),
        None => line,
    };
    for word in line.split_ascii_whitespace() {
        let mut rest = word;
        while let Some(i) = rest.find(['{', '}']) {
            if let Some(before) = rest.get(..i).filter(|b| !b.is_empty()) {
                out.push(before);
            }
            out.push(rest.get(i..i + 1).unwrap_or(""));
            rest = rest.get(i + 1..).unwrap_or("");
        }
        if !rest.is_empty() {
            out.push(rest);
        }
    }
}

fn is_brace(t: &str) -> bool {
    t == "{" || t == "}"
}

/// A joint as written in the file, lengths still in file units.
struct RawJoint {
    name: String,
    parent: Option<usize>,
    offset: [f64; 3],
    has_offset: bool,
    offset_line: usize,
    channels: Vec<Channel>,
    has_channels: bool,
    end_site: Option<[f64; 3]>,
    line: usize,
}

#[derive(Clone, Copy)]
enum State {
    /// Before `HIERARCHY`.
    Start,
    /// Outside any joint: `ROOT` or `MOTION` may follow.
    TopLevel,
    /// After `ROOT name` / `JOINT name`: a `{` must follow.
    OpenJoint,
    /// After `End Site`: a `{` must follow.
    OpenEndSite,
    /// Inside the braces of the joint on top of the stack.
    InJoint,
    /// Inside the braces of an `End Site`.
    InEndSite,
}

/// Parses from `HIERARCHY` up to and including the `MOTION` line.
fn parse_hierarchy(lines: &mut Lines<'_>) -> Result<Vec<RawJoint>> {
    let mut joints: Vec<RawJoint> = Vec::new();
    let mut names: HashMap<String, usize> = HashMap::new();
    let mut stack: Vec<usize> = Vec::new();
    let mut state = State::Start;
    let mut end_offset: Option<[f64; 3]> = None;
    let mut toks: Vec<&str> = Vec::new();

    while let Some((ln, line)) = lines.next_line() {
        tokenize(line, &mut toks);
        let mut i = 0;
        while let Some(&t) = toks.get(i) {
            i += 1;
            let top = stack.last().copied();
            let top_name = top
                .and_then(|j| joints.get(j))
                .map(|j| j.name.as_str())
                .unwrap_or("");
            match state {
                State::Start => {
                    if t.eq_ignore_ascii_case("HIERARCHY") {
                        state = State::TopLevel;
                    } else {
                        return Err(err(
                            ln,
                            format!(
                                "expected HIERARCHY at the start of the file, found '{}'",
                                quote(t)
                            ),
                        ));
                    }
                }
                State::TopLevel => {
                    if t.eq_ignore_ascii_case("ROOT") {
                        if !joints.is_empty() {
                            return Err(err(
                                ln,
                                "a second ROOT: only one skeleton per file is supported",
                            ));
                        }
                        new_joint(&mut joints, &mut names, &toks, &mut i, None, ln, "ROOT")?;
                        state = State::OpenJoint;
                    } else if t.eq_ignore_ascii_case("MOTION") {
                        if joints.is_empty() {
                            return Err(err(ln, "MOTION before any ROOT: the hierarchy is empty"));
                        }
                        if let Some(extra) = toks.get(i) {
                            return Err(err(
                                ln,
                                format!("unexpected '{}' after MOTION", quote(extra)),
                            ));
                        }
                        return Ok(joints);
                    } else if t == "}" {
                        return Err(err(ln, "unbalanced braces: '}' with no open joint"));
                    } else if t.eq_ignore_ascii_case("JOINT") {
                        return Err(err(ln, "JOINT outside the ROOT's braces"));
                    } else {
                        return Err(err(
                            ln,
                            format!("unknown keyword '{}' (expected ROOT or MOTION)", quote(t)),
                        ));
                    }
                }
                State::OpenJoint | State::OpenEndSite => {
                    if t != "{" {
                        let what = if matches!(state, State::OpenJoint) {
                            "a joint name"
                        } else {
                            "End Site"
                        };
                        return Err(err(
                            ln,
                            format!("expected '{{' after {what}, found '{}'", quote(t)),
                        ));
                    }
                    if matches!(state, State::OpenJoint) {
                        stack.push(joints.len().saturating_sub(1));
                        state = State::InJoint;
                    } else {
                        end_offset = None;
                        state = State::InEndSite;
                    }
                }
                State::InJoint => {
                    let Some(j) = top else {
                        return Err(err(ln, "internal: no open joint"));
                    };
                    if t.eq_ignore_ascii_case("OFFSET") {
                        let v = parse_offset(&toks, &mut i, ln)?;
                        let joint = joint_mut(&mut joints, j, ln)?;
                        if joint.has_offset {
                            return Err(err(
                                ln,
                                format!("joint '{}' has a second OFFSET", joint.name),
                            ));
                        }
                        joint.offset = v;
                        joint.has_offset = true;
                        joint.offset_line = ln;
                    } else if t.eq_ignore_ascii_case("CHANNELS") {
                        let ch = parse_channels(&toks, &mut i, ln)?;
                        let joint = joint_mut(&mut joints, j, ln)?;
                        if joint.has_channels {
                            return Err(err(
                                ln,
                                format!("joint '{}' has a second CHANNELS line", joint.name),
                            ));
                        }
                        joint.channels = ch;
                        joint.has_channels = true;
                    } else if t.eq_ignore_ascii_case("JOINT") {
                        new_joint(&mut joints, &mut names, &toks, &mut i, Some(j), ln, "JOINT")?;
                        state = State::OpenJoint;
                    } else if t.eq_ignore_ascii_case("End") {
                        match toks.get(i) {
                            Some(s) if s.eq_ignore_ascii_case("Site") => i += 1,
                            other => {
                                return Err(err(
                                    ln,
                                    format!(
                                        "expected 'End Site', found 'End {}'",
                                        quote(other.copied().unwrap_or(""))
                                    ),
                                ))
                            }
                        }
                        if joints.get(j).is_some_and(|jt| jt.end_site.is_some()) {
                            return Err(err(
                                ln,
                                format!("joint '{top_name}' has a second End Site"),
                            ));
                        }
                        state = State::OpenEndSite;
                    } else if t == "}" {
                        let joint = joint_mut(&mut joints, j, ln)?;
                        if !joint.has_offset {
                            return Err(err(ln, format!("joint '{}' has no OFFSET", joint.name)));
                        }
                        stack.pop();
                        state = if stack.is_empty() {
                            State::TopLevel
                        } else {
                            State::InJoint
                        };
                    } else if t.eq_ignore_ascii_case("MOTION") {
                        return Err(err(
                            ln,
                            format!("MOTION inside joint '{top_name}': a '}}' is missing (unbalanced braces)"),
                        ));
                    } else if t == "{" {
                        return Err(err(ln, format!("unexpected '{{' in joint '{top_name}'")));
                    } else {
                        return Err(err(
                            ln,
                            format!(
                                "unknown keyword '{}' in joint '{top_name}' \
                                 (expected OFFSET, CHANNELS, JOINT, End Site or '}}')",
                                quote(t)
                            ),
                        ));
                    }
                }
                State::InEndSite => {
                    if t.eq_ignore_ascii_case("OFFSET") {
                        if end_offset.is_some() {
                            return Err(err(
                                ln,
                                format!("End Site of joint '{top_name}' has a second OFFSET"),
                            ));
                        }
                        end_offset = Some(parse_offset(&toks, &mut i, ln)?);
                    } else if t == "}" {
                        let Some(off) = end_offset else {
                            return Err(err(
                                ln,
                                format!("End Site of joint '{top_name}' has no OFFSET"),
                            ));
                        };
                        let Some(j) = top else {
                            return Err(err(ln, "internal: no open joint"));
                        };
                        joint_mut(&mut joints, j, ln)?.end_site = Some(off);
                        state = State::InJoint;
                    } else {
                        return Err(err(
                            ln,
                            format!(
                                "unexpected '{}' in End Site of joint '{top_name}' (expected OFFSET or '}}')",
                                quote(t)
                            ),
                        ));
                    }
                }
            }
        }
    }

    let last = lines.line;
    let open = stack
        .last()
        .and_then(|&j| joints.get(j))
        .map(|j| j.name.clone())
        .or_else(|| joints.last().map(|j| j.name.clone()))
        .unwrap_or_default();
    Err(err(
        last,
        match state {
            State::Start => "empty file: expected HIERARCHY".to_string(),
            State::TopLevel if joints.is_empty() => {
                "the file ends after HIERARCHY: no ROOT and no MOTION section".to_string()
            }
            State::TopLevel => {
                "the file ends after the hierarchy: missing MOTION section".to_string()
            }
            _ => format!(
                "the file ends inside joint '{open}': a '}}' is missing (unbalanced braces) \
                 and there is no MOTION section"
            ),
        },
    ))
}

fn joint_mut(joints: &mut [RawJoint], j: usize, ln: usize) -> Result<&mut RawJoint> {
    joints
        .get_mut(j)
        .ok_or_else(|| err(ln, "internal: joint index out of range"))
}

/// Takes the name after `ROOT`/`JOINT` (the words up to a brace or the end of
/// the line, joined by single spaces) and opens a new joint.
fn new_joint(
    joints: &mut Vec<RawJoint>,
    names: &mut HashMap<String, usize>,
    toks: &[&str],
    i: &mut usize,
    parent: Option<usize>,
    ln: usize,
    keyword: &str,
) -> Result<()> {
    let mut name = String::new();
    while let Some(&t) = toks.get(*i) {
        if is_brace(t) {
            break;
        }
        if !name.is_empty() {
            name.push(' ');
        }
        name.push_str(t);
        *i += 1;
    }
    if name.is_empty() {
        return Err(err(ln, format!("{keyword} needs a joint name")));
    }
    if let Some(first) = names.get(&name) {
        return Err(err(
            ln,
            format!(
                "duplicate joint name '{}' (first defined on line {first})",
                quote(&name)
            ),
        ));
    }
    names.insert(name.clone(), ln);
    joints.push(RawJoint {
        name,
        parent,
        offset: [0.0; 3],
        has_offset: false,
        offset_line: ln,
        channels: Vec::new(),
        has_channels: false,
        end_site: None,
        line: ln,
    });
    Ok(())
}

/// Three numbers after `OFFSET`, on the same line.
fn parse_offset(toks: &[&str], i: &mut usize, ln: usize) -> Result<[f64; 3]> {
    let mut v = [0.0f64; 3];
    let mut n = 0usize;
    while let Some(&t) = toks.get(*i) {
        if is_brace(t) {
            break;
        }
        let x: f64 = fast_float2::parse(t)
            .map_err(|_| err(ln, format!("OFFSET value '{}' is not a number", quote(t))))?;
        if !x.is_finite() {
            return Err(err(
                ln,
                format!("OFFSET value '{}' is not finite", quote(t)),
            ));
        }
        if let Some(slot) = v.get_mut(n) {
            *slot = x;
        }
        n += 1;
        *i += 1;
    }
    if n != 3 {
        return Err(err(ln, format!("OFFSET needs 3 numbers, found {n}")));
    }
    Ok(v)
}

/// `CHANNELS n name…`: the count and the names on the same line.
fn parse_channels(toks: &[&str], i: &mut usize, ln: usize) -> Result<Vec<Channel>> {
    let Some(&count_tok) = toks.get(*i).filter(|t| !is_brace(t)) else {
        return Err(err(ln, "CHANNELS needs a count and channel names"));
    };
    *i += 1;
    let count: usize = if count_tok.bytes().all(|b| b.is_ascii_digit()) {
        count_tok.parse().ok()
    } else {
        None
    }
    .ok_or_else(|| {
        err(
            ln,
            format!(
                "CHANNELS count '{}' is not a whole number",
                quote(count_tok)
            ),
        )
    })?;
    let start = *i;
    while toks.get(*i).is_some_and(|t| !is_brace(t)) {
        *i += 1;
    }
    let names = toks.get(start..*i).unwrap_or(&[]);
    if names.len() != count {
        return Err(err(
            ln,
            format!(
                "CHANNELS says {count} but lists {} channel names",
                names.len()
            ),
        ));
    }
    let mut out: Vec<Channel> = Vec::with_capacity(names.len());
    for t in names {
        let c = Channel::parse(t).ok_or_else(|| {
            err(
                ln,
                format!(
                    "unknown channel name '{}' (expected Xposition, Yposition, Zposition, \
                     Xrotation, Yrotation or Zrotation)",
                    quote(t)
                ),
            )
        })?;
        if out.contains(&c) {
            return Err(err(ln, format!("channel '{}' is listed twice", c.name())));
        }
        out.push(c);
    }
    Ok(out)
}

/// If `line` is `word1 word2 … : value` (words in any case, any spacing), the value.
fn labelled<'a>(line: &'a str, words: &[&str]) -> Option<&'a str> {
    let mut s = line.trim_start();
    for w in words {
        let head = s.get(..w.len())?;
        if !head.eq_ignore_ascii_case(w) {
            return None;
        }
        s = s.get(w.len()..)?.trim_start();
    }
    Some(s.strip_prefix(':')?.trim())
}

fn next_nonblank<'a>(lines: &mut Lines<'a>) -> Option<(usize, &'a str)> {
    while let Some((ln, l)) = lines.next_line() {
        if !l.trim().is_empty() {
            return Some((ln, l));
        }
    }
    None
}

/// `Frames: N` and `Frame Time: t`; returns the frame count and the frame rate.
fn parse_header(lines: &mut Lines<'_>) -> Result<(usize, f32)> {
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
struct Plan {
    /// Rest translation (OFFSET × scale), kept on axes without a position channel.
    base: Vec3,
    /// (axis, index in the frame line) of each position channel.
    pos: [(usize, usize); 3],
    n_pos: usize,
    /// (axis, index in the frame line) of each rotation channel, file order.
    rot: [(usize, usize); 3],
    n_rot: usize,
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
fn parse_frames(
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
    fn tokenizer_splits_braces_and_comments() {
        let mut v = Vec::new();
        tokenize("  JOINT Hips{ # a comment }", &mut v);
        assert_eq!(v, ["JOINT", "Hips", "{"]);
        tokenize("}}", &mut v);
        assert_eq!(v, ["}", "}"]);
    }

    #[test]
    fn labels() {
        assert_eq!(labelled("Frames:\t12", &["frames"]), Some("12"));
        assert_eq!(labelled("frame time : .5", &["frame", "time"]), Some(".5"));
        assert_eq!(labelled("Frame Time: 1", &["frames"]), None);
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
