//! Planted feet: where a completed motion's toe is near the window's floor
//! and nearly still, it is held still — the classic clean-up of a learned
//! in-between, whose feet glide a little where a capture's stand.
//!
//! Per leg of the canonical skeleton, on the completed motion itself:
//! * contact: the toe within [`PlantConfig::height`] of its lowest height in
//!   the window and horizontally slower than [`PlantConfig::speed`];
//! * each run of contact frames gets one spot for the toe — its place at a
//!   fixed frame (a key) inside the run, else its mean place over the run —
//!   and every frame of the run moves the foot horizontally onto that spot,
//!   fading out over [`PlantConfig::blend`] frames either side;
//! * the leg reaches the moved ankle by two-bone IK (thigh and shin turn in
//!   the knee's own bending plane, bone lengths kept), the foot keeps its
//!   global rotation. Hips, spine and arms are never touched, nor fixed frames.

use glam::{Quat, Vec3};
use phasemp_motion::retarget::canonical;
use phasemp_motion::Motion;

use crate::observed::JOINTS;

/// Thigh, shin, foot and toe joints of each leg (canonical order).
const LEGS: [[usize; 4]; 2] = [[13, 14, 15, 16], [17, 18, 19, 20]];

/// Settings of [`plant_feet`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantConfig {
    /// A toe this close to its lowest height in the window (metres)…
    pub height: f32,
    /// …and horizontally slower than this (metres per frame) is planted.
    pub speed: f32,
    /// Frames over which the hold fades in and out around a run.
    pub blend: usize,
    /// Runs shorter than this many frames are left as they are…
    pub min_frames: usize,
    /// …and so are runs along which the toe travels farther than this
    /// (metres, horizontally): a foot that glides that far is not planted,
    /// and holding it at one spot moves it far from where it should step.
    pub max_travel: f32,
}

impl Default for PlantConfig {
    fn default() -> PlantConfig {
        // Tuned on val (keys K = 30, full runs): 1.5 / 2.5 / 3 / 4 / 6 cm per
        // frame gave MPJPE 22.40 / 22.21 / 22.32 / 22.36 / 22.54 mm (none:
        // 22.83) and foot skating 1.41 / 0.98 / 0.88 / 0.78 / 0.74 (none:
        // 2.92, the capture 0.56); K = 120 73.11 → 74.33 at 3 cm. The travel
        // limit (the shipped network, full val's dataset-1 part, keys K = 30 /
        // 60 / 120): none 47.09 / 68.51 / 99.91 mm, 0.2 m 44.56 / 57.73 / –,
        // 0.3 m 44.24 / 57.31 / 77.69, 0.5 m 43.42 / 56.88 / 76.69, 0.75 m
        // 43.88 / 56.94 / 76.49, 1 m 44.65 / 56.94 / 76.13.
        PlantConfig {
            height: 0.03,
            speed: 0.03,
            blend: 3,
            min_frames: 3,
            max_travel: 0.5,
        }
    }
}

impl PlantConfig {
    /// The default settings with another toe speed (metres per frame).
    pub fn at_speed(speed: f32) -> PlantConfig {
        PlantConfig {
            speed,
            ..PlantConfig::default()
        }
    }
}

fn horizontal(v: Vec3) -> Vec3 {
    Vec3::new(v.x, 0.0, v.z)
}

/// Runs of `true` in `flags`: `(start, end)` half-open.
fn runs(flags: &[bool]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = None;
    for (t, &f) in flags.iter().chain(std::iter::once(&false)).enumerate() {
        match (f, start) {
            (true, None) => start = Some(t),
            (false, Some(s)) => {
                out.push((s, t));
                start = None;
            }
            _ => {}
        }
    }
    out
}

/// Per frame, whether one toe (`toe`: its positions `[frames]`) is planted:
/// near the window's floor and horizontally slow.
fn planted(toe: &[Vec3], config: &PlantConfig) -> Vec<bool> {
    let frames = toe.len();
    let floor = toe.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
    (0..frames)
        .map(|t| {
            let (a, b) = if t == 0 {
                (1.min(frames - 1), 0)
            } else {
                (t, t - 1)
            };
            toe[t].y < floor + config.height && horizontal(toe[a] - toe[b]).length() < config.speed
        })
        .collect()
}

/// `[frames * 2]` the toe contacts of `motion` (canonical skeleton) by the
/// rule of [`plant_feet`]: 1 where a toe is planted, else 0 (left, right).
pub fn contacts(motion: &Motion, config: &PlantConfig) -> Vec<f32> {
    let frames = motion.frames();
    let mut out = vec![0.0; frames * 2];
    if frames < 2 || motion.joints() != JOINTS {
        return out;
    }
    let positions = motion.global_positions();
    for (side, leg) in LEGS.iter().enumerate() {
        let toe: Vec<Vec3> = (0..frames)
            .map(|t| positions[t * JOINTS + leg[3]])
            .collect();
        for (t, p) in planted(&toe, config).into_iter().enumerate() {
            if p {
                out[t * 2 + side] = 1.0;
            }
        }
    }
    out
}

/// Per frame, the horizontal shift that holds one toe on its spots
/// (`toe`: its positions `[frames]`).
fn toe_shifts(toe: &[Vec3], fixed: &[bool], config: &PlantConfig) -> Vec<Vec3> {
    let frames = toe.len();
    let planted = planted(toe, config);
    let mut shift = vec![Vec3::ZERO; frames];
    let mut weight = vec![0.0f32; frames];
    for (s, e) in runs(&planted) {
        if e - s < config.min_frames {
            continue;
        }
        let travel: f32 = (s + 1..e)
            .map(|t| horizontal(toe[t] - toe[t - 1]).length())
            .sum();
        if travel > config.max_travel {
            continue;
        }
        let spot = match (s..e).find(|&t| fixed[t]) {
            Some(k) => horizontal(toe[k]),
            None => (s..e).map(|t| horizontal(toe[t])).sum::<Vec3>() / (e - s) as f32,
        };
        let lo = s.saturating_sub(config.blend);
        let hi = (e + config.blend).min(frames);
        for t in lo..hi {
            let w = if t < s {
                1.0 - (s - t) as f32 / (config.blend + 1) as f32
            } else if t >= e {
                1.0 - (t + 1 - e) as f32 / (config.blend + 1) as f32
            } else {
                1.0
            };
            // The run's own frames hold it (w = 1); in the fades, the shift
            // its nearer edge frame needs, faded, and the nearer run wins.
            if w > weight[t] {
                weight[t] = w;
                shift[t] = (spot - horizontal(toe[t.clamp(s, e - 1)])) * w;
            }
        }
    }
    for (t, f) in fixed.iter().enumerate() {
        if *f {
            shift[t] = Vec3::ZERO;
        }
    }
    shift
}

/// Two-bone IK: the global rotations of thigh and shin (`upper`, `lower`)
/// turned so that the ankle moves from `ankle` to `target`, the knee in its
/// bending plane. Positions `hip`, `knee`, `ankle` in metres.
fn reach(
    hip: Vec3,
    knee: Vec3,
    ankle: Vec3,
    target: Vec3,
    upper: Quat,
    lower: Quat,
) -> Option<(Quat, Quat)> {
    let (a, b) = ((knee - hip).length(), (ankle - knee).length());
    let to_target = target - hip;
    let d = to_target.length().clamp((a - b).abs() + 1e-4, a + b - 1e-4);
    let u = to_target.try_normalize()?;
    // The bend: the knee's offset across the hip–ankle line, kept.
    let bend = (knee - hip) - u * (knee - hip).dot(u);
    let w = bend
        .try_normalize()
        .or_else(|| u.any_orthonormal_vector().try_normalize())?;
    let cos = ((a * a + d * d - b * b) / (2.0 * a * d)).clamp(-1.0, 1.0);
    let new_knee = hip + a * (cos * u + (1.0 - cos * cos).max(0.0).sqrt() * w);
    let q1 = Quat::from_rotation_arc(
        (knee - hip).try_normalize()?,
        (new_knee - hip).try_normalize()?,
    );
    let shin = q1 * (ankle - knee);
    let want = hip + u * d - new_knee;
    let q2 = Quat::from_rotation_arc(shin.try_normalize()?, want.try_normalize()?);
    Some(((q1 * upper).normalize(), (q2 * q1 * lower).normalize()))
}

/// Holds the feet of `motion` (canonical skeleton) where they are planted;
/// frames marked in `fixed` (`[frames]`, e.g. keys) are left bit for bit.
/// Returns how many (frame, leg) poses changed.
pub fn plant_feet(motion: &mut Motion, fixed: &[bool], config: &PlantConfig) -> usize {
    let frames = motion.frames();
    if frames < 2 || motion.joints() != JOINTS || fixed.len() != frames {
        return 0;
    }
    let positions = motion.global_positions();
    let globals = motion.global_rotations();
    let mut changed = 0;
    for leg in LEGS {
        let [thigh, shin, foot, toe] = leg;
        let hips = canonical::PARENTS[thigh].expect("the thigh hangs from the Hips");
        let toe_path: Vec<Vec3> = (0..frames).map(|t| positions[t * JOINTS + toe]).collect();
        let shifts = toe_shifts(&toe_path, fixed, config);
        for (t, shift) in shifts.into_iter().enumerate() {
            if shift.length_squared() < 1e-10 {
                continue;
            }
            let p = |j: usize| positions[t * JOINTS + j];
            let g = |j: usize| globals[t * JOINTS + j];
            let Some((upper, lower)) = reach(
                p(thigh),
                p(shin),
                p(foot),
                p(foot) + shift,
                g(thigh),
                g(shin),
            ) else {
                continue;
            };
            let k = t * JOINTS;
            motion.rotations[k + thigh] = (g(hips).inverse() * upper).normalize();
            motion.rotations[k + shin] = (upper.inverse() * lower).normalize();
            motion.rotations[k + foot] = (lower.inverse() * g(foot)).normalize();
            changed += 1;
        }
    }
    changed
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A body with bent knees gliding along +X at 5 cm/frame, slowing to
    /// 0.8 cm/frame over frames 11..21, its toes at the floor throughout.
    fn gliding() -> Motion {
        let mut m = Motion::rest(canonical::skeleton(), 30.0, 30);
        for t in 0..30 {
            for [thigh, shin, _, _] in LEGS {
                m.rotations[t * JOINTS + thigh] = Quat::from_rotation_x(-0.5);
                m.rotations[t * JOINTS + shin] = Quat::from_rotation_x(1.0);
            }
            let x = if t < 10 {
                0.05 * t as f32
            } else if t < 20 {
                0.5 + 0.008 * (t - 10) as f32
            } else {
                0.58 + 0.05 * (t - 20) as f32
            };
            m.translations[t * JOINTS] += Vec3::new(x, 0.0, 0.0);
        }
        m
    }

    #[test]
    fn a_slow_toe_at_the_floor_is_held_still_with_bones_kept() {
        let mut m = gliding();
        let before = m.global_positions();
        let fixed = vec![false; 30];
        let changed = plant_feet(&mut m, &fixed, &PlantConfig::default());
        assert!(changed > 0);
        let after = m.global_positions();
        let toe = 16;
        for t in 12..21 {
            let step = horizontal(after[t * JOINTS + toe] - after[(t - 1) * JOINTS + toe]).length();
            let was =
                horizontal(before[t * JOINTS + toe] - before[(t - 1) * JOINTS + toe]).length();
            assert!(
                step < 1e-3 && was > 5e-3,
                "frame {t}: toe step {step} m (was {was})"
            );
        }
        // Bone lengths hold (FK), and the Hips and upper body are untouched.
        for t in 0..30 {
            for j in 0..13 {
                assert!((after[t * JOINTS + j] - before[t * JOINTS + j]).length() < 1e-6);
            }
        }
    }

    #[test]
    fn fixed_frames_stay_bit_for_bit_and_fast_feet_are_left_alone() {
        let mut m = gliding();
        let orig = m.clone();
        let mut fixed = vec![false; 30];
        fixed[15] = true;
        plant_feet(&mut m, &fixed, &PlantConfig::default());
        for j in 0..JOINTS {
            assert_eq!(m.rotation(15, j), orig.rotation(15, j));
        }
        // The run holds on the key's spot: its neighbours' toes come to it.
        let (a, k) = (m.global_positions(), orig.global_positions());
        let spot = horizontal(k[15 * JOINTS + 16]);
        assert!((horizontal(a[14 * JOINTS + 16]) - spot).length() < 1e-3);
        // Frames 0..8 move at 5 cm/frame, before the run's fade: untouched.
        for t in 0..8 {
            for j in 0..JOINTS {
                assert_eq!(m.rotation(t, j), orig.rotation(t, j));
            }
        }
    }

    #[test]
    fn a_toe_that_glides_far_is_not_planted() {
        // The gliding body's slow run travels 8 cm: planted unless the limit is below that.
        let tight = PlantConfig {
            max_travel: 0.05,
            ..PlantConfig::default()
        };
        let mut m = gliding();
        assert_eq!(plant_feet(&mut m, &vec![false; 30], &tight), 0);
        let loose = PlantConfig {
            max_travel: 0.1,
            ..PlantConfig::default()
        };
        assert!(plant_feet(&mut m, &vec![false; 30], &loose) > 0);
    }
}
