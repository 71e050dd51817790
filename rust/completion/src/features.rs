//! What the network reads and what it is scored against, per frame, in the
//! heading frame of the window's reference frame (the first frame whose root
//! and Hips rotation are observed): translated so that the Hips are above the
//! origin there and turned about Y so that they face +Z.
//!
//! # Input layout (per frame, [`INPUT`] values, before normalisation)
//! | values | what |
//! |---|---|
//! | 3 | fill: Hips position, metres |
//! | 3 | fill: Hips velocity, m/s |
//! | 126 | fill: 6D of every local rotation (the Hips' global) |
//! | 63 | fill: joint positions by FK, minus the Hips' ground point (x, z) |
//! | 63 | fill: joint velocities, m/s |
//! | 21 | rotation observed, per joint (0/1; 0 where it was read off an observed position) |
//! | 1 | root position observed (0/1) |
//! | 1 | observed with noise (0/1) |
//! | 2 | seconds since the last / until the next frame with the root observed (at most 2) |
//! | P | the PAE's phase features of the fill (with phase only) |
//! | 63 | observed joint positions minus the fill's, metres (0 where unseen; with observed positions only) |
//! | 21 | position observed, per joint (0/1; with observed positions only) |
//!
//! # Output (per frame, [`OUTPUT`] values)
//! The residual over the fill: Hips position (3, metres) then the 6D of every
//! local rotation (126), added before Gram–Schmidt.

use glam::{Quat, Vec3};
use phasemp_motion::rotation::{heading_angle, to_6d};
use phasemp_motion::Motion;
use phasemp_pae::PhaseModel;

use crate::error::Result;
use crate::fill::{classical_fill, continuous, distances_to_observed};
use crate::observed::{Observed, JOINTS};

/// Input values per frame without phase.
pub const INPUT: usize = 3 + 3 + 6 * JOINTS + 3 * JOINTS + 3 * JOINTS + JOINTS + 1 + 1 + 2;
/// Input values per frame read off observed joint positions (see the layout).
pub const POSITION_INPUT: usize = 3 * JOINTS + JOINTS;
/// Output (residual) values per frame: Hips position, then 6D per joint.
pub const OUTPUT: usize = 3 + 6 * JOINTS;
/// Cap of the time-to-observed features, seconds.
pub const TIME_CAP: f32 = 2.0;

/// The heading frame of a window: `p_heading = R · (p − origin)`, `R` a turn about Y.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Heading {
    pub turn: Quat,
    pub origin: Vec3,
}

impl Heading {
    /// The heading frame of `motion` at `frame`: Hips ground point to the origin, facing +Z.
    pub fn at(motion: &Motion, frame: usize) -> Heading {
        let yaw = heading_angle(motion.rotation(frame, 0));
        let r = motion.translation(frame, 0);
        Heading {
            turn: Quat::from_rotation_y(-yaw),
            origin: Vec3::new(r.x, 0.0, r.z),
        }
    }

    /// `motion` expressed in this frame (root translation and rotation only change).
    pub fn apply(&self, motion: &Motion) -> Motion {
        let mut out = motion.clone();
        let n = motion.joints();
        for f in 0..motion.frames() {
            out.translations[f * n] = self.turn * (motion.translation(f, 0) - self.origin);
            out.rotations[f * n] = (self.turn * motion.rotation(f, 0)).normalize();
        }
        out
    }

    /// The inverse of [`Heading::apply`].
    pub fn undo(&self, motion: &Motion) -> Motion {
        let inv = self.turn.inverse();
        let mut out = motion.clone();
        let n = motion.joints();
        for f in 0..motion.frames() {
            out.translations[f * n] = inv * motion.translation(f, 0) + self.origin;
            out.rotations[f * n] = (inv * motion.rotation(f, 0)).normalize();
        }
        out
    }
}

/// The frame a window is normalised at: the first whose root position and
/// Hips rotation are both observed, else the first whose root is.
pub fn reference_frame(obs: &Observed) -> usize {
    let n = obs.frames();
    (0..n)
        .find(|&f| obs.root_seen[f] && obs.rotation_seen[f * JOINTS])
        .or_else(|| (0..n).find(|&f| obs.root_seen[f]))
        .unwrap_or(0)
}

/// One window ready for the network (host arrays, row-major).
#[derive(Clone, Debug)]
pub struct WindowArrays {
    pub frames: usize,
    /// `[frames * (INPUT + P)]`, unnormalised.
    pub input: Vec<f32>,
    /// `[frames * OUTPUT]`: the fill's Hips position and 6D rotations (what the residual is added to).
    pub base: Vec<f32>,
    /// The heading frame the window is expressed in.
    pub heading: Heading,
    /// The fill in the heading frame.
    pub fill: Motion,
}

/// Per-frame 6D rotations and Hips position of `m` in [`OUTPUT`] layout, `[frames * OUTPUT]`.
pub fn pose_values(m: &Motion) -> Vec<f32> {
    let mut rotations = m.rotations.clone();
    continuous(&mut rotations);
    let mut out = Vec::with_capacity(m.frames() * OUTPUT);
    for f in 0..m.frames() {
        let r = m.translation(f, 0);
        out.extend([r.x, r.y, r.z]);
        for j in 0..JOINTS {
            out.extend(to_6d(rotations[f * JOINTS + j]));
        }
    }
    out
}

fn velocity(p: &[Vec3], f: usize, frames: usize, stride: usize, j: usize, fps: f32) -> Vec3 {
    if frames < 2 {
        return Vec3::ZERO;
    }
    let (a, b) = if f == 0 {
        (0, 1)
    } else if f + 1 == frames {
        (frames - 2, frames - 1)
    } else {
        (f - 1, f + 1)
    };
    (p[b * stride + j] - p[a * stride + j]) * (fps / (b - a) as f32)
}

/// Builds the network's arrays for `obs` (validated by the caller). With a
/// phase model, the fill's phase features follow the fixed inputs; with
/// `positions`, the [`POSITION_INPUT`] values follow them.
pub fn window_arrays(
    obs: &Observed,
    pae: Option<&PhaseModel>,
    positions_input: bool,
) -> Result<WindowArrays> {
    let frames = obs.frames();
    let raw_fill = classical_fill(obs);
    let heading = Heading::at(&raw_fill, reference_frame(obs));
    let fill = heading.apply(&raw_fill);
    let fps = fill.fps;
    let positions = fill.global_positions(); // [frames * JOINTS]
    let base = pose_values(&fill);
    let (before, after) = distances_to_observed(obs);
    let phase = match pae {
        Some(p) => {
            let track = p.extract_phase(&fill)?;
            Some(
                (0..frames)
                    .map(|t| track.network_features(t))
                    .collect::<Vec<_>>(),
            )
        }
        None => None,
    };
    let width = INPUT
        + phase.as_ref().map_or(0, |p| p[0].len())
        + if positions_input { POSITION_INPUT } else { 0 };
    let mut input = Vec::with_capacity(frames * width);
    for f in 0..frames {
        let root = positions[f * JOINTS];
        let ground = Vec3::new(root.x, 0.0, root.z);
        input.extend(root.to_array());
        input.extend(velocity(&positions, f, frames, JOINTS, 0, fps).to_array());
        input.extend_from_slice(&base[f * OUTPUT + 3..(f + 1) * OUTPUT]);
        for j in 0..JOINTS {
            input.extend((positions[f * JOINTS + j] - ground).to_array());
        }
        for j in 0..JOINTS {
            input.extend(velocity(&positions, f, frames, JOINTS, j, fps).to_array());
        }
        for j in 0..JOINTS {
            // A rotation read off positions is the fill's, not an observation.
            let i = f * JOINTS + j;
            input.push((obs.rotation_seen[i] && !obs.position_seen[i]) as u8 as f32);
        }
        input.push(obs.root_seen[f] as u8 as f32);
        input.push(obs.noisy[f] as u8 as f32);
        let seconds = |d: usize| (d as f32 / fps).min(TIME_CAP);
        input.push(seconds(before[f]));
        input.push(seconds(after[f]));
        if let Some(p) = &phase {
            input.extend_from_slice(&p[f]);
        }
        if positions_input {
            for j in 0..JOINTS {
                let i = f * JOINTS + j;
                let d = if obs.position_seen[i] {
                    heading.turn * (obs.positions[i] - heading.origin) - positions[i]
                } else {
                    Vec3::ZERO
                };
                input.extend(d.to_array());
            }
            for j in 0..JOINTS {
                input.push(obs.position_seen[f * JOINTS + j] as u8 as f32);
            }
        }
    }
    debug_assert_eq!(input.len(), frames * width);
    Ok(WindowArrays {
        frames,
        input,
        base,
        heading,
        fill,
    })
}
