//! What a training window shows the network: an observation drawn from
//! every protocol family of BENCHMARKS.md and beyond it — keys every K and at
//! irregular frames, transition context and target, temporal gaps, joints
//! never seen (lower body, upper body, arms, random), jitter and spike noise,
//! and, for networks that read positions, 3D joint positions with joints
//! hidden (the lower body, six trackers…), with gaps, or with the slow heavy
//! noise and dropped points of a pose lifted from video. Only the observation
//! is drawn here; the window itself comes from [`crate::data`].

use glam::{Quat, Vec3};
use phasemp_motion::Motion;
use rand::Rng;
use rand_distr::{Distribution, Normal, UnitSphere};

use crate::observed::{Observed, JOINTS};

/// Leg joints of the canonical skeleton (UpperLeg … Toes, both sides).
pub const LEGS: [usize; 8] = [13, 14, 15, 16, 17, 18, 19, 20];
/// Spine, neck, head, shoulders and arms.
pub const UPPER: [usize; 12] = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12];
/// Shoulders and arms.
pub const ARMS: [usize; 8] = [5, 6, 7, 8, 9, 10, 11, 12];

/// The families an observation is drawn from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Family {
    /// Whole poses every K frames (K from 4 to 120).
    RegularKeys,
    /// Whole poses at irregular frames 3 to 60 apart.
    IrregularKeys,
    /// 1–10 context frames, then 5–60 missing frames, then one target pose.
    Transition,
    /// Every frame observed with jitter (and sometimes spike) noise.
    Noise,
    /// A set of joints never observed; the others with light noise.
    HiddenJoints,
    /// Every joint unobserved for 5–60 frames; the others with light noise.
    Gap,
    /// 3D positions of every joint but a hidden set (legs, upper body, arms,
    /// random joints), or of six trackers (Hips, Head, hands, feet) only.
    PositionsHidden,
    /// 3D positions of every joint, none for 5–60 frames.
    PositionsGap,
    /// 3D positions of every joint with slowly varying noise of several
    /// centimetres and 5 % of the points dropped (a pose lifted from video).
    PositionsNoisy,
}

impl Family {
    pub const ALL: [Family; 9] = [
        Family::RegularKeys,
        Family::IrregularKeys,
        Family::Transition,
        Family::Noise,
        Family::HiddenJoints,
        Family::Gap,
        Family::PositionsHidden,
        Family::PositionsGap,
        Family::PositionsNoisy,
    ];

    /// The family observes 3D positions rather than rotations.
    pub fn observes_positions(self) -> bool {
        matches!(
            self,
            Family::PositionsHidden | Family::PositionsGap | Family::PositionsNoisy
        )
    }

    /// Share of training windows (of a network that reads positions; the
    /// rotation families' shares are scaled up to 1 for one that does not).
    pub fn share(self) -> f32 {
        match self {
            Family::RegularKeys => 0.2,
            Family::IrregularKeys => 0.08,
            Family::Transition => 0.13,
            Family::Noise => 0.14,
            Family::HiddenJoints => 0.06,
            Family::Gap => 0.06,
            Family::PositionsHidden => 0.17,
            Family::PositionsGap => 0.09,
            Family::PositionsNoisy => 0.07,
        }
    }

    /// A family by its share; `positions`: position families too.
    pub fn draw(rng: &mut impl Rng, positions: bool) -> Family {
        let usable = || {
            Family::ALL
                .into_iter()
                .filter(move |f| positions || !f.observes_positions())
        };
        let total: f32 = usable().map(Family::share).sum();
        let mut u: f32 = rng.random::<f32>() * total;
        for f in usable() {
            u -= f.share();
            if u <= 0.0 {
                return f;
            }
        }
        Family::RegularKeys
    }
}

/// Six trackers: Hips, Head, both hands, both feet (BENCHMARKS.md's `sparse`).
pub const TRACKERS: [usize; 6] = [0, 4, 8, 12, 15, 19];

/// `clean`'s global positions with N(0, σ) noise per axis.
pub fn noisy_positions(clean: &Motion, sigma: f32, rng: &mut impl Rng) -> Vec<Vec3> {
    let normal = Normal::new(0.0, sigma).expect("σ ≥ 0");
    clean
        .global_positions()
        .into_iter()
        .map(|p| p + Vec3::new(normal.sample(rng), normal.sample(rng), normal.sample(rng)))
        .collect()
}

/// Offsets varying slowly over `frames`: N(0, σ) per axis at knots every
/// `every` frames, linear between.
fn slow_offsets(frames: usize, every: usize, sigma: f32, rng: &mut impl Rng) -> Vec<Vec3> {
    let normal = Normal::new(0.0, sigma).expect("σ ≥ 0");
    let knots: Vec<Vec3> = (0..frames / every + 2)
        .map(|_| Vec3::new(normal.sample(rng), normal.sample(rng), normal.sample(rng)))
        .collect();
    (0..frames)
        .map(|f| {
            let (k, t) = (f / every, (f % every) as f32 / every as f32);
            knots[k].lerp(knots[k + 1], t)
        })
        .collect()
}

/// A rotation of uniformly random axis and angle drawn from N(0, σ).
pub fn random_turn(rng: &mut impl Rng, sigma: f32) -> Quat {
    let axis: [f32; 3] = UnitSphere.sample(rng);
    let angle = Normal::new(0.0, sigma).expect("σ ≥ 0").sample(rng);
    Quat::from_axis_angle(Vec3::from_array(axis), angle)
}

/// Every local rotation turned by N(0, `rot_deg`) and the root moved by
/// N(0, `root_m`) per axis; with `spikes`, 1 % of (frame, joint) pairs also get
/// a 45° turn held 1–3 frames (BENCHMARKS.md's `jitter` and `spikes`).
pub fn add_noise(m: &mut Motion, rng: &mut impl Rng, rot_deg: f32, root_m: f32, spikes: bool) {
    let n = m.joints();
    let frames = m.frames();
    let root = Normal::new(0.0, root_m).expect("σ ≥ 0");
    for f in 0..frames {
        m.translations[f * n] += Vec3::new(root.sample(rng), root.sample(rng), root.sample(rng));
        for j in 0..n {
            let q = random_turn(rng, rot_deg.to_radians()) * m.rotations[f * n + j];
            m.rotations[f * n + j] = q.normalize();
        }
    }
    if spikes {
        for f in 0..frames {
            for j in 0..n {
                if rng.random::<f32>() < 0.01 {
                    let axis: [f32; 3] = UnitSphere.sample(rng);
                    let turn = Quat::from_axis_angle(Vec3::from_array(axis), 45f32.to_radians());
                    let hold = rng.random_range(1..=3);
                    for g in f..(f + hold).min(frames) {
                        m.rotations[g * n + j] = (turn * m.rotations[g * n + j]).normalize();
                    }
                }
            }
        }
    }
}

fn log_uniform(rng: &mut impl Rng, lo: f32, hi: f32) -> f32 {
    (lo.ln() + rng.random::<f32>() * (hi.ln() - lo.ln())).exp()
}

/// Whole poses at `known` frames.
fn with_known(clean: &Motion, known: Vec<bool>) -> Observed {
    Observed::keys(clean.clone(), &known)
}

/// Draws an observation of `clean` (canonical skeleton, at least 64 frames)
/// from `family`.
pub fn observe(clean: &Motion, family: Family, rng: &mut impl Rng) -> Observed {
    let frames = clean.frames();
    match family {
        Family::RegularKeys => {
            let k = log_uniform(rng, 4.0, 120.0)
                .round()
                .clamp(2.0, (frames - 1) as f32) as usize;
            let first = if rng.random::<f32>() < 0.7 {
                0
            } else {
                rng.random_range(0..k)
            };
            let last_key = rng.random::<f32>() < 0.5;
            let known = (0..frames)
                .map(|f| (f >= first && (f - first) % k == 0) || (last_key && f + 1 == frames))
                .collect();
            with_known(clean, known)
        }
        Family::IrregularKeys => {
            let mut known = vec![false; frames];
            let mut f = rng.random_range(0..4usize.min(frames));
            while f < frames {
                known[f] = true;
                f += rng.random_range(3..=60);
            }
            with_known(clean, known)
        }
        Family::Transition => {
            let context = rng.random_range(1..=10usize);
            let length = rng.random_range(5..=60usize).min(frames - context - 1);
            let start = rng.random_range(0..=(frames - context - length - 1).min(10));
            let known = (0..frames)
                .map(|f| (start..start + context).contains(&f) || f == start + context + length)
                .collect();
            with_known(clean, known)
        }
        Family::Noise => {
            let mut m = clean.clone();
            let rot = log_uniform(rng, 1.0, 8.0);
            let root = log_uniform(rng, 0.003, 0.02);
            let spikes = rng.random::<f32>() < 0.4;
            add_noise(&mut m, rng, rot, root, spikes);
            Observed::noisy(m)
        }
        Family::PositionsHidden | Family::PositionsGap | Family::PositionsNoisy => {
            observe_positions(clean, family, rng)
        }
        Family::HiddenJoints | Family::Gap => {
            let mut m = clean.clone();
            let light = rng.random::<f32>() < 0.7;
            if light {
                let rot = log_uniform(rng, 0.5, 4.0);
                add_noise(&mut m, rng, rot, 0.005, false);
            }
            let mut obs = Observed::noisy(m);
            obs.noisy = vec![light; frames];
            if family == Family::HiddenJoints {
                let hidden: Vec<usize> = match rng.random_range(0..4) {
                    0 | 1 => LEGS.to_vec(),
                    2 => {
                        if rng.random::<bool>() {
                            UPPER.to_vec()
                        } else {
                            ARMS.to_vec()
                        }
                    }
                    _ => (1..JOINTS).filter(|_| rng.random::<f32>() < 0.3).collect(),
                };
                for f in 0..frames {
                    for &j in &hidden {
                        obs.rotation_seen[f * JOINTS + j] = false;
                    }
                }
            } else {
                let g = rng.random_range(5..=60usize).min(frames - 2);
                let start = rng.random_range(1..frames - g);
                for f in start..start + g {
                    obs.root_seen[f] = false;
                    for j in 0..JOINTS {
                        obs.rotation_seen[f * JOINTS + j] = false;
                    }
                }
            }
            obs
        }
    }
}

/// An observation of `clean`'s 3D joint positions from a position family.
fn observe_positions(clean: &Motion, family: Family, rng: &mut impl Rng) -> Observed {
    let frames = clean.frames();
    let fps = clean.fps;
    let mut seen = vec![true; frames * JOINTS];
    let (positions, noisy) = match family {
        Family::PositionsNoisy => {
            let white = log_uniform(rng, 0.005, 0.03);
            let slow = log_uniform(rng, 0.01, 0.08);
            let mut p = noisy_positions(clean, white, rng);
            let body = slow_offsets(frames, 15, log_uniform(rng, 0.005, 0.15), rng);
            for j in 0..JOINTS {
                let own = slow_offsets(frames, 10, slow, rng);
                for f in 0..frames {
                    p[f * JOINTS + j] += own[f] + body[f];
                }
            }
            for s in seen.iter_mut() {
                *s = rng.random::<f32>() >= 0.05;
            }
            (p, true)
        }
        _ => {
            let sigma = if rng.random::<f32>() < 0.3 {
                0.0
            } else {
                log_uniform(rng, 0.003, 0.03)
            };
            (noisy_positions(clean, sigma, rng), sigma > 0.0)
        }
    };
    if family == Family::PositionsHidden {
        let visible: Vec<bool> = match rng.random_range(0..10) {
            0..=3 => (0..JOINTS).map(|j| !LEGS.contains(&j)).collect(),
            4..=6 => (0..JOINTS).map(|j| TRACKERS.contains(&j)).collect(),
            7 => (0..JOINTS).map(|j| !UPPER.contains(&j)).collect(),
            8 => (0..JOINTS).map(|j| !ARMS.contains(&j)).collect(),
            _ => (0..JOINTS)
                .map(|j| j == 0 || rng.random::<f32>() >= 0.3)
                .collect(),
        };
        for f in 0..frames {
            seen[f * JOINTS..(f + 1) * JOINTS].copy_from_slice(&visible);
        }
    } else if family == Family::PositionsGap {
        let g = rng.random_range(5..=60usize).min(frames - 2);
        let start = rng.random_range(1..frames - g);
        seen[start * JOINTS..(start + g) * JOINTS].fill(false);
    }
    if !seen.iter().step_by(JOINTS).any(|&s| s) {
        seen[0] = true; // something must place the body
    }
    Observed::positions(positions, seen, fps, noisy)
}

#[cfg(test)]
mod tests {
    use super::*;
    use phasemp_motion::retarget::canonical;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn every_family_observes_something_and_hides_something() {
        let clean = Motion::rest(canonical::skeleton(), 30.0, 121);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for family in Family::ALL {
            for _ in 0..20 {
                let obs = observe(&clean, family, &mut rng);
                obs.validate(121).unwrap();
                let seen = obs.rotation_seen.iter().filter(|&&s| s).count();
                match family {
                    Family::Noise => assert!(obs.noisy.iter().all(|&n| n)),
                    _ => assert!(seen < 121 * JOINTS, "{family:?} hides nothing"),
                }
            }
        }
    }
}
