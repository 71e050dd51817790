//! The HIERARCHY section: joints, offsets and channels, parsed token by token
//! with full checks, lengths still in file units.

use std::collections::HashMap;

use super::lines::{is_brace, tokenize, Lines};
use super::{err, quote};
use crate::error::Result;
use crate::skeleton::Channel;

/// A joint as written in the file, lengths still in file units.
pub(super) struct RawJoint {
    pub(super) name: String,
    pub(super) parent: Option<usize>,
    pub(super) offset: [f64; 3],
    has_offset: bool,
    pub(super) offset_line: usize,
    pub(super) channels: Vec<Channel>,
    has_channels: bool,
    pub(super) end_site: Option<[f64; 3]>,
    pub(super) line: usize,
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
pub(super) fn parse_hierarchy(lines: &mut Lines<'_>) -> Result<Vec<RawJoint>> {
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
