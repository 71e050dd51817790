//! Database matching, a training-free start: the window of a motion
//! library (e.g. `train.txt`) whose poses at the observed key frames lie
//! nearest the observed ones — joint positions, and the Hips velocity where
//! the frame before a key is observed too (transition context), each window
//! in the heading frame of its reference frame — turned and moved onto the
//! query's heading frame and warped through the keys
//! ([`phasemp_motion::keyed::warp_to_keys`]), so keys come back exactly.
//!
//! Only whole exact poses are matched (keys, transition context and
//! target); a window without them is refused.

use glam::Vec3;
use phasemp_motion::keyed::warp_to_keys;
use phasemp_motion::Motion;
use rayon::prelude::*;

use crate::error::{CompletionError, Result};
use crate::features::Heading;
use crate::observed::{Observed, JOINTS};

/// Frames between candidate starts.
pub const STRIDE: usize = 2;
/// Weight of the Hips velocity (m/s) against joint positions (m) in the distance.
pub const VELOCITY_WEIGHT: f32 = 0.3;
/// At most this many key frames enter the distance (spread evenly).
pub const MAX_MATCHED_FRAMES: usize = 12;

struct Entry {
    motion: Motion,
    positions: Vec<Vec3>,
    /// Per frame the heading turn and ground point.
    headings: Vec<Heading>,
}

/// A library of motions on the canonical skeleton at one frame rate.
pub struct MotionDatabase {
    entries: Vec<Entry>,
    fps: f32,
}

impl MotionDatabase {
    /// `motions`: canonical skeleton, all at `fps`.
    pub fn new(motions: Vec<Motion>, fps: f32) -> Result<MotionDatabase> {
        if motions.is_empty() {
            return Err(CompletionError::Data(
                "the matching database has no motion".into(),
            ));
        }
        let entries = motions
            .into_par_iter()
            .map(|m| {
                let positions = m.global_positions();
                let headings = (0..m.frames()).map(|f| Heading::at(&m, f)).collect();
                Entry {
                    motion: m,
                    positions,
                    headings,
                }
            })
            .collect();
        Ok(MotionDatabase { entries, fps })
    }

    pub fn frames(&self) -> usize {
        self.entries.iter().map(|e| e.motion.frames()).sum()
    }

    /// The nearest library window to `obs`'s exact key poses, aligned and warped to them.
    pub fn complete(&self, obs: &Observed) -> Result<Motion> {
        obs.validate(usize::MAX)?;
        if (obs.motion.fps - self.fps).abs() > 1e-3 * self.fps {
            return Err(CompletionError::Observation(format!(
                "the motion runs at {} fps; the database holds {} fps motion",
                obs.motion.fps, self.fps
            )));
        }
        let keys = obs.exact_frames();
        if keys.is_empty() {
            return Err(CompletionError::Observation(
                "matching needs whole exact poses at some frames (keys)".into(),
            ));
        }
        let frames = obs.frames();
        let r = keys[0];
        let matched: Vec<usize> = if keys.len() <= MAX_MATCHED_FRAMES {
            keys.clone()
        } else {
            (0..MAX_MATCHED_FRAMES)
                .map(|i| keys[i * (keys.len() - 1) / (MAX_MATCHED_FRAMES - 1)])
                .collect()
        };
        let query_heading = Heading::at(&obs.motion, r);
        let qpos = obs.motion.global_positions();
        // The Hips velocity enters where the frame before a key is observed too.
        let with_velocity: Vec<bool> = matched
            .iter()
            .map(|&k| k > 0 && keys.binary_search(&(k - 1)).is_ok())
            .collect();
        let feature = |pos: &[Vec3], h: &Heading, f: usize, velocity: bool, out: &mut Vec<Vec3>| {
            for j in 0..JOINTS {
                out.push(h.turn * (pos[f * JOINTS + j] - h.origin));
            }
            if velocity {
                let v = h.turn * (pos[f * JOINTS] - pos[(f - 1) * JOINTS]) * self.fps;
                out.push(v * VELOCITY_WEIGHT);
            }
        };
        let mut query = Vec::new();
        for (i, &k) in matched.iter().enumerate() {
            feature(&qpos, &query_heading, k, with_velocity[i], &mut query);
        }
        let best = self
            .entries
            .par_iter()
            .enumerate()
            .filter(|(_, e)| e.motion.frames() >= frames)
            .map(|(i, e)| {
                let mut best = (f32::INFINITY, 0usize);
                let mut cand = Vec::with_capacity(query.len());
                let mut s = 0;
                while s + frames <= e.motion.frames() {
                    cand.clear();
                    let h = &e.headings[s + r];
                    for (i, &k) in matched.iter().enumerate() {
                        feature(&e.positions, h, s + k, with_velocity[i], &mut cand);
                    }
                    let d: f32 = cand
                        .iter()
                        .zip(&query)
                        .map(|(a, b)| (*a - *b).length_squared())
                        .sum();
                    if d < best.0 {
                        best = (d, s);
                    }
                    s += STRIDE;
                }
                (best.0, i, best.1)
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .ok_or_else(|| {
                CompletionError::Observation(format!("no library motion has {frames} frames"))
            })?;
        let (_, i, s) = best;
        let e = &self.entries[i];
        let window = e.motion.slice(s, s + frames)?;
        // The library window in its own heading frame at r, then in the query's world.
        let aligned = query_heading.undo(&e.headings[s + r].apply(&window));
        let mut out = aligned;
        out.fps = obs.motion.fps;
        Ok(warp_to_keys(&out, &obs.motion, &keys))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;
    use phasemp_motion::retarget::canonical;

    fn walk(frames: usize, phase: f32) -> Motion {
        let mut m = Motion::rest(canonical::skeleton(), 30.0, frames);
        for f in 0..frames {
            let t = f as f32 / 30.0 + phase;
            m.translations[f * JOINTS] = Vec3::new(0.0, 0.95, 1.2 * t);
            for j in 13..JOINTS {
                m.rotations[f * JOINTS + j] =
                    Quat::from_rotation_x(0.5 * (6.0 * t + j as f32).sin());
            }
        }
        m
    }

    #[test]
    fn a_window_of_the_library_itself_is_found_and_keys_come_back() {
        let library = walk(300, 0.0);
        let db = MotionDatabase::new(vec![library.clone()], 30.0).unwrap();
        // The query: frames 40..131 of the library, turned and moved elsewhere.
        let mut q = library.slice(40, 131).unwrap();
        let turn = Quat::from_rotation_y(1.1);
        for f in 0..q.frames() {
            q.translations[f * JOINTS] =
                turn * q.translations[f * JOINTS] + Vec3::new(3.0, 0.0, -2.0);
            q.rotations[f * JOINTS] = turn * q.rotations[f * JOINTS];
        }
        let known: Vec<bool> = (0..91).map(|f| f % 30 == 0).collect();
        let out = db.complete(&Observed::keys(q.clone(), &known)).unwrap();
        for k in [0, 30, 60, 90] {
            assert_eq!(out.frame_rotations(k), q.frame_rotations(k));
        }
        let (a, b) = (out.global_positions(), q.global_positions());
        let err = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (*x - *y).length())
            .sum::<f32>()
            / a.len() as f32;
        assert!(err < 0.01, "mean error {err} m");
    }
}
