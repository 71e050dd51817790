//! The classical fill the network's output is a residual over: per joint,
//! its local rotation SLERPed through the frames where it is observed (held
//! before the first and after the last), the root position LERPed through
//! its observed frames; a joint observed at no frame takes the rest pose
//! (identity). With whole poses observed at keys this is exactly
//! [`phasemp_motion::keyed::interpolate`]; with every frame observed it is the
//! input itself.

use glam::{Quat, Vec3};
use phasemp_motion::rotation::{lerp, slerp};
use phasemp_motion::Motion;

use crate::observed::{Observed, JOINTS};

/// For one series of `frames` entries with an observed mask, the pairs
/// `(a, b, t)` per frame: blend of observed frames `a` and `b` with weight
/// `t` of `b`. `None` when nothing is observed.
fn spans(seen: impl Fn(usize) -> bool, frames: usize) -> Option<Vec<(usize, usize, f32)>> {
    let observed: Vec<usize> = (0..frames).filter(|&f| seen(f)).collect();
    let (&first, &last) = (observed.first()?, observed.last()?);
    let mut out = Vec::with_capacity(frames);
    let mut next = 0usize; // index into `observed` of the first observed frame ≥ f
    for f in 0..frames {
        while next < observed.len() && observed[next] < f {
            next += 1;
        }
        out.push(if f <= first {
            (first, first, 0.0)
        } else if f >= last {
            (last, last, 0.0)
        } else if observed[next] == f {
            (f, f, 0.0)
        } else {
            let (a, b) = (observed[next - 1], observed[next]);
            (a, b, (f - a) as f32 / (b - a) as f32)
        });
    }
    Some(out)
}

/// The classical fill of `obs` (same skeleton, frames and rate); observed
/// entries come back unchanged.
pub fn classical_fill(obs: &Observed) -> Motion {
    let m = &obs.motion;
    let frames = m.frames();
    let mut out = Motion::rest(m.skeleton.clone(), m.fps, frames);
    if let Some(root) = spans(|f| obs.root_seen[f], frames) {
        for (f, &(a, b, t)) in root.iter().enumerate() {
            out.translations[f * JOINTS] = if a == b {
                m.translation(a, 0)
            } else {
                lerp(m.translation(a, 0), m.translation(b, 0), t)
            };
        }
    } else {
        for f in 0..frames {
            out.translations[f * JOINTS] = Vec3::ZERO;
        }
    }
    for j in 0..JOINTS {
        let Some(s) = spans(|f| obs.rotation_seen[f * JOINTS + j], frames) else {
            continue; // rest pose
        };
        for (f, &(a, b, t)) in s.iter().enumerate() {
            out.rotations[f * JOINTS + j] = if a == b {
                m.rotation(a, j)
            } else {
                slerp(m.rotation(a, j), m.rotation(b, j), t)
            };
        }
    }
    out
}

/// Frames since the last and until the next frame whose root is observed,
/// `[frames]` each (`frames` where there is none).
pub fn distances_to_observed(obs: &Observed) -> (Vec<usize>, Vec<usize>) {
    let n = obs.frames();
    let mut before = vec![n; n];
    let mut after = vec![n; n];
    let mut last: Option<usize> = None;
    for f in 0..n {
        if obs.root_seen[f] {
            last = Some(f);
        }
        if let Some(l) = last {
            before[f] = f - l;
        }
    }
    let mut next: Option<usize> = None;
    for f in (0..n).rev() {
        if obs.root_seen[f] {
            next = Some(f);
        }
        if let Some(x) = next {
            after[f] = x - f;
        }
    }
    (before, after)
}

/// Unit quaternions in one hemisphere over time, per joint (so that 6D
/// features of consecutive frames are close).
pub fn continuous(rotations: &mut [Quat]) {
    phasemp_motion::rotation::make_continuous(rotations, JOINTS);
}

#[cfg(test)]
mod tests {
    use super::*;
    use phasemp_motion::keyed;
    use phasemp_motion::retarget::canonical;

    fn moving(frames: usize) -> Motion {
        let mut m = Motion::rest(canonical::skeleton(), 30.0, frames);
        for f in 0..frames {
            m.translations[f * JOINTS] = Vec3::new(f as f32 * 0.05, 0.9, 0.0);
            for j in 0..JOINTS {
                m.rotations[f * JOINTS + j] = Quat::from_rotation_x(0.03 * (f + j) as f32);
            }
        }
        m
    }

    #[test]
    fn with_whole_poses_at_keys_the_fill_is_the_key_curve() {
        let m = moving(31);
        let known: Vec<bool> = (0..31).map(|f| f % 10 == 0).collect();
        let fill = classical_fill(&Observed::keys(m.clone(), &known));
        let curve = keyed::interpolate(&m, &[0, 10, 20, 30]);
        for f in 0..31 {
            assert!((fill.translation(f, 0) - curve.translation(f, 0)).length() < 1e-6);
            for j in 0..JOINTS {
                assert!(fill.rotation(f, j).dot(curve.rotation(f, j)).abs() > 1.0 - 1e-6);
            }
        }
    }

    #[test]
    fn a_joint_never_seen_rests_and_a_joint_seen_twice_runs_between() {
        let m = moving(11);
        let mut obs = Observed::noisy(m.clone());
        for f in 0..11 {
            obs.rotation_seen[f * JOINTS + 3] = false;
            obs.rotation_seen[f * JOINTS + 5] = f == 2 || f == 8;
        }
        let fill = classical_fill(&obs);
        assert_eq!(fill.rotation(4, 3), Quat::IDENTITY);
        assert_eq!(fill.rotation(0, 5), m.rotation(2, 5));
        assert_eq!(fill.rotation(10, 5), m.rotation(8, 5));
        let mid = slerp(m.rotation(2, 5), m.rotation(8, 5), 0.5);
        assert!(fill.rotation(5, 5).dot(mid).abs() > 1.0 - 1e-6);
        assert_eq!(fill.rotation(7, 1), m.rotation(7, 1));
        let (before, after) = distances_to_observed(&Observed::keys(
            m,
            &[
                true, false, false, true, false, false, false, false, false, false, false,
            ],
        ));
        assert_eq!(before[2], 2);
        assert_eq!(after[2], 1);
        assert_eq!(after[5], 11);
    }
}
