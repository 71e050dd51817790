//! How far the network moved what was observed. Where the observation is
//! noisy the network should move it by about the noise; far more means the
//! window lies outside what it learned (another capture's rotations, a rig
//! mapped oddly), and a caller should fall back to the classical method.

use phasemp_motion::Motion;

use crate::observed::{Observed, JOINTS};

/// Mean distance (metres) between the joints of `out` (a completion of
/// `obs`, same frames) and the noisy observation: at frames whose whole pose
/// is observed as noisy rotations, every joint against the observed pose's;
/// at noisy observed positions, the joint against it. `None` when nothing
/// noisy is observed (keys and context are exact and come back as given).
pub fn observed_displacement(obs: &Observed, out: &Motion) -> Option<f32> {
    let frames = obs.frames();
    if out.frames() != frames || out.joints() != JOINTS {
        return None;
    }
    let done = out.global_positions();
    let seen_pose = obs.motion.global_positions();
    let (mut sum, mut n) = (0f64, 0usize);
    for f in (0..frames).filter(|&f| obs.noisy[f]) {
        let whole = obs.root_seen[f]
            && obs.rotation_seen[f * JOINTS..(f + 1) * JOINTS]
                .iter()
                .all(|&s| s);
        let no_positions = !obs.position_seen[f * JOINTS..(f + 1) * JOINTS]
            .iter()
            .any(|&s| s);
        for j in 0..JOINTS {
            let i = f * JOINTS + j;
            let target = if obs.position_seen[i] {
                obs.positions[i]
            } else if whole && no_positions {
                seen_pose[i]
            } else {
                continue;
            };
            sum += (done[i] - target).length() as f64;
            n += 1;
        }
    }
    (n > 0).then(|| (sum / n as f64) as f32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;
    use phasemp_motion::retarget::canonical;

    #[test]
    fn the_displacement_is_the_shift_of_the_noisy_observation() {
        let m = Motion::rest(canonical::skeleton(), 30.0, 10);
        let obs = Observed::noisy(m.clone());
        let mut moved = m.clone();
        for f in 0..10 {
            moved.translations[f * JOINTS] += Vec3::new(0.0, 0.05, 0.0);
        }
        let d = observed_displacement(&obs, &moved).unwrap();
        assert!((d - 0.05).abs() < 1e-4, "{d}");
        // Exact keys: nothing noisy to compare with.
        assert!(observed_displacement(&Observed::keys(m.clone(), &[true; 10]), &moved).is_none());
    }
}
