//! Seeded corruptions and masks of BENCHMARKS.md: rotation jitter, spikes,
//! position noise, occlusion and tracker masks, 2D keypoints.
//!
//! # Generators
//! Each window has its own generator, [`window_rng`]: ChaCha8 seeded with
//! `seed_from_u64(seed)` and switched to stream `window_index`. A window's input
//! therefore depends only on `(seed, window_index)`, not on how many windows run
//! (`--limit`) or in which order or thread. ChaCha8 and the integer/float
//! conversions used here are defined bit for bit; the normal draws are
//! `rand_distr`'s ziggurat `StandardNormal` in `f64` (its rare tail/wedge steps
//! call `exp`/`ln`), scaled and then rounded to `f32`. Crate versions are pinned
//! by `Cargo.lock`. Integers are drawn as `u32`, never `usize`, so 32- and 64-bit
//! machines agree.
//!
//! # Draw order
//! Every function consumes draws in a fixed documented order and draws for every
//! entry, whether or not it ends up masked or dropped, so that one entry's draws
//! never shift another's. Notation: `N` = one `StandardNormal` draw, `U` = one
//! uniform `f64` in `[0, 1)` (`rng.random::<f64>()`), `axis` = [`random_axis`]
//! (three `N` for x, y, z, normalised; redrawn in the practically impossible case
//! of a norm below 1e-9).
//!
//! * [`jitter`]: for each frame, for each joint in skeleton order: `axis`, then
//!   `N` for the angle (`4° · N`); after the frame's joints: `N, N, N` for the
//!   root position (x, y, z, `1 cm · N` each).
//! * [`spikes`]: the whole of [`jitter`] first, then for each frame, for each
//!   joint: `U`; when `U < 0.01` a spike starts there: `axis`, then its length
//!   `rng.random_range(1..=3u32)` frames.
//! * [`position_noise`]: for each frame, joint: `N, N, N` (x, y, z).
//! * [`keypoints`]: for each frame, joint: `N, N` (u, v pixel noise), then `U`
//!   (dropped when `U < 0.05`).
//!
//! # Rotation noise convention
//! BENCHMARKS.md: "the local rotation is multiplied by a rotation". Here the noise
//! acts in the joint's own (local) frame: `q' = q · noise`, normalised. Spikes are
//! applied the same way on top of the jittered rotation, `q'' = q' · spike`.
//! The root joint is jittered and spiked like any other joint.

use glam::{Quat, Vec2, Vec3};
use phasemp_motion::{Motion, Skeleton};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::camera::Camera;
use crate::error::{EvalError, Result};
use crate::metrics::joint_set;

/// Standard deviation of the jitter angle, degrees.
pub const JITTER_ANGLE_STD_DEG: f32 = 4.0;
/// Standard deviation of the jitter of the root position per axis, metres.
pub const JITTER_ROOT_STD: f32 = 0.01;
/// Probability that a spike starts at a (frame, joint) pair.
pub const SPIKE_RATE: f64 = 0.01;
/// Spike rotation angle, degrees.
pub const SPIKE_ANGLE_DEG: f32 = 45.0;
/// Longest spike, frames (lengths are uniform on `1..=SPIKE_MAX_FRAMES`).
pub const SPIKE_MAX_FRAMES: u32 = 3;
/// Noise of the observed 3D positions of the `occlusion` task, metres.
pub const OCCLUSION_POSITION_STD: f32 = 0.01;
/// Noise of the 2D keypoints, pixels.
pub const KEYPOINT_STD_PX: f32 = 3.0;
/// Probability that a keypoint is dropped.
pub const KEYPOINT_DROP_RATE: f64 = 0.05;

/// The 8 leg joints that `occlusion/lowerbody` never shows.
pub const LEG_JOINTS: [&str; 8] = [
    "UpperLeg_L",
    "LowerLeg_L",
    "Foot_L",
    "Toes_L",
    "UpperLeg_R",
    "LowerLeg_R",
    "Foot_R",
    "Toes_R",
];

/// The joints the `sparse` task observes.
pub const SPARSE_TRACKERS: [&str; 6] = ["Hips", "Head", "Hand_L", "Hand_R", "Foot_L", "Foot_R"];

/// The generator of one window: `ChaCha8Rng::seed_from_u64(seed)` on stream
/// `window_index`.
pub fn window_rng(seed: u64, window_index: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(window_index as u64);
    rng
}

fn normal<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    StandardNormal.sample(rng)
}

/// A uniformly distributed unit vector: three `StandardNormal` draws (x, y, z),
/// normalised (redrawn if the norm is below 1e-9).
pub fn random_axis<R: Rng + ?Sized>(rng: &mut R) -> Vec3 {
    loop {
        let v = glam::DVec3::new(normal(rng), normal(rng), normal(rng));
        let n = v.length();
        if n > 1e-9 {
            return (v / n).as_vec3();
        }
    }
}

/// The noise rotation of one jittered joint: `axis`, then angle `4° · N`.
fn jitter_rotation<R: Rng + ?Sized>(rng: &mut R) -> Quat {
    let axis = random_axis(rng);
    let angle = (JITTER_ANGLE_STD_DEG.to_radians() as f64 * normal(rng)) as f32;
    Quat::from_axis_angle(axis, angle)
}

/// `denoise/jitter`: every frame, every joint's local rotation becomes
/// `q · noise` with `noise` a rotation of uniformly random axis and angle
/// `~ N(0, 4°)`; the root position gets `N(0, 1 cm)` per axis. Draw order in the
/// module docs.
pub fn jitter<R: Rng + ?Sized>(motion: &Motion, rng: &mut R) -> Motion {
    let mut out = motion.clone();
    let n = motion.joints();
    for f in 0..motion.frames() {
        for j in 0..n {
            let i = f * n + j;
            out.rotations[i] = (out.rotations[i] * jitter_rotation(rng)).normalize();
        }
        let d = glam::DVec3::new(normal(rng), normal(rng), normal(rng)) * JITTER_ROOT_STD as f64;
        out.translations[f * n] += d.as_vec3();
    }
    out
}

/// A motion with spikes, and where they start.
#[derive(Clone, Debug)]
pub struct Spiked {
    pub motion: Motion,
    /// `[frames * joints]`: true where a spike starts.
    pub onsets: Vec<bool>,
    /// `[frames * joints]`: how many spikes affect each pair (0 = none).
    pub affected: Vec<u8>,
}

/// `denoise/spikes`: [`jitter`], then at each (frame, joint) pair with
/// probability 1% a spike starts: a 45° rotation about a uniformly random axis,
/// held (the same rotation, `q · spike`) for 1–3 frames (uniform; cut at the
/// window's end). So 1% of pairs are spike onsets and about 2% are affected.
/// Overlapping spikes on one joint compose. Draw order in the module docs.
pub fn spikes<R: Rng + ?Sized>(motion: &Motion, rng: &mut R) -> Spiked {
    let mut out = jitter(motion, rng);
    let n = motion.joints();
    let frames = motion.frames();
    let mut onsets = vec![false; frames * n];
    let mut affected = vec![0u8; frames * n];
    for f in 0..frames {
        for j in 0..n {
            if rng.random::<f64>() < SPIKE_RATE {
                let axis = random_axis(rng);
                let len = rng.random_range(1..=SPIKE_MAX_FRAMES) as usize;
                let spike = Quat::from_axis_angle(axis, SPIKE_ANGLE_DEG.to_radians());
                onsets[f * n + j] = true;
                for g in f..(f + len).min(frames) {
                    let i = g * n + j;
                    out.rotations[i] = (out.rotations[i] * spike).normalize();
                    affected[i] = affected[i].saturating_add(1);
                }
            }
        }
    }
    Spiked {
        motion: out,
        onsets,
        affected,
    }
}

/// The two noise variants of the `denoise` task.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DenoiseNoise {
    Jitter,
    Spikes,
}

impl DenoiseNoise {
    pub const ALL: [DenoiseNoise; 2] = [DenoiseNoise::Jitter, DenoiseNoise::Spikes];

    pub fn name(self) -> &'static str {
        match self {
            DenoiseNoise::Jitter => "jitter",
            DenoiseNoise::Spikes => "spikes",
        }
    }

    pub fn parse(s: &str) -> Option<DenoiseNoise> {
        DenoiseNoise::ALL.into_iter().find(|v| v.name() == s)
    }

    /// The corrupted motion ([`jitter`] or [`spikes`]).
    pub fn apply<R: Rng + ?Sized>(self, motion: &Motion, rng: &mut R) -> Motion {
        match self {
            DenoiseNoise::Jitter => jitter(motion, rng),
            DenoiseNoise::Spikes => spikes(motion, rng).motion,
        }
    }
}

/// Observed 3D positions: every entry plus `N(0, sigma)` per axis (metres in,
/// metres out; `[frames * joints]`, any shape). Draw order: entries in order,
/// x, y, z. Every entry is drawn, visible or not.
pub fn position_noise<R: Rng + ?Sized>(positions: &[Vec3], sigma: f32, rng: &mut R) -> Vec<Vec3> {
    positions
        .iter()
        .map(|p| {
            let d = glam::DVec3::new(normal(rng), normal(rng), normal(rng)) * sigma as f64;
            *p + d.as_vec3()
        })
        .collect()
}

/// Visibility `[frames * joints]` of `occlusion/lowerbody`: the [`LEG_JOINTS`]
/// are never visible, every other joint always is.
pub fn lowerbody_visible(skeleton: &Skeleton, frames: usize) -> Result<Vec<bool>> {
    let legs = joint_set(skeleton, &LEG_JOINTS)?;
    let one: Vec<bool> = legs.iter().map(|l| !l).collect();
    Ok((0..frames).flat_map(|_| one.iter().copied()).collect())
}

/// First frame of an occlusion gap of `gap` frames: `(frames − gap) / 2`, rounded
/// down (for 120 frames: 52 for G = 15, 45 for 30, 30 for 60).
pub fn gap_start(frames: usize, gap: usize) -> Result<usize> {
    if gap == 0 || gap > frames {
        return Err(EvalError::Invalid(format!(
            "a gap of {gap} frames does not fit in {frames} frames"
        )));
    }
    Ok((frames - gap) / 2)
}

/// The frames of the gap, `gap_start .. gap_start + gap`.
pub fn gap_range(frames: usize, gap: usize) -> Result<std::ops::Range<usize>> {
    let s = gap_start(frames, gap)?;
    Ok(s..s + gap)
}

/// Frame mask `[frames]`, true inside the gap (for "MPJPE inside the gap").
pub fn gap_frames(frames: usize, gap: usize) -> Result<Vec<bool>> {
    let r = gap_range(frames, gap)?;
    Ok((0..frames).map(|f| r.contains(&f)).collect())
}

/// Visibility `[frames * joints]` of `occlusion/gapG`: every joint invisible
/// inside the gap, visible elsewhere.
pub fn gap_visible(joints: usize, frames: usize, gap: usize) -> Result<Vec<bool>> {
    let r = gap_range(frames, gap)?;
    Ok((0..frames * joints)
        .map(|i| !r.contains(&(i / joints)))
        .collect())
}

/// Visibility `[frames * joints]` of the `sparse` task: the [`SPARSE_TRACKERS`]
/// every frame, nothing else.
pub fn sparse_visible(skeleton: &Skeleton, frames: usize) -> Result<Vec<bool>> {
    let one = joint_set(skeleton, &SPARSE_TRACKERS)?;
    Ok((0..frames).flat_map(|_| one.iter().copied()).collect())
}

/// A joint behind (or in the plane of) the camera: it cannot be projected.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error(
    "frame {frame}, joint {joint}: the point is {depth} m in front of the camera (must be > 0)"
)]
pub struct BehindCamera {
    pub frame: usize,
    pub joint: usize,
    /// Depth along the viewing direction, metres (≤ 0 here).
    pub depth: f32,
}

impl From<BehindCamera> for EvalError {
    fn from(e: BehindCamera) -> EvalError {
        EvalError::Invalid(format!("video: {e}"))
    }
}

/// Observed 2D keypoints of the `video` task.
///
/// `points`: `[frames * joints]` pixels (`(0, 0)` where dropped); `confidence`:
/// `[frames * joints]`, 1 or 0 (dropped).
#[derive(Clone, Debug, PartialEq)]
pub struct Keypoints {
    pub points: Vec<Vec2>,
    pub confidence: Vec<f32>,
}

/// Projects every joint with `camera`, adds `N(0, 3 px)` to u and v, and drops
/// 5% of keypoints (confidence 0, point `(0, 0)`); confidence 1 otherwise.
///
/// `positions`: `[frames * joints]` global positions, metres. Every point is
/// checked before anything is drawn; a joint not in front of the camera is a
/// [`BehindCamera`] error. Draw order in the module docs.
pub fn keypoints<R: Rng + ?Sized>(
    positions: &[Vec3],
    joints: usize,
    camera: &Camera,
    rng: &mut R,
) -> Result<Keypoints, BehindCamera> {
    let projected = positions
        .iter()
        .enumerate()
        .map(|(i, p)| {
            camera.project(*p).ok_or(BehindCamera {
                frame: i / joints.max(1),
                joint: i % joints.max(1),
                depth: camera.depth(*p),
            })
        })
        .collect::<Result<Vec<Vec2>, BehindCamera>>()?;
    let mut points = Vec::with_capacity(projected.len());
    let mut confidence = Vec::with_capacity(projected.len());
    let s = KEYPOINT_STD_PX as f64;
    for p in projected {
        let du = normal(rng) * s;
        let dv = normal(rng) * s;
        if rng.random::<f64>() < KEYPOINT_DROP_RATE {
            points.push(Vec2::ZERO);
            confidence.push(0.0);
        } else {
            points.push(Vec2::new(
                (p.x as f64 + du) as f32,
                (p.y as f64 + dv) as f32,
            ));
            confidence.push(1.0);
        }
    }
    Ok(Keypoints { points, confidence })
}
