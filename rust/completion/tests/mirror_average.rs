//! Mirror averaging: the mirror of an observation mirrored again is the
//! observation; the shipped network's completion of a mirrored window,
//! mirrored back, is as good as its direct one; and the average of the two
//! is nearer the capture than the direct completion (keys, lower body,
//! trackers on the bundled sample clips, an unseen style).

use phasemp_completion::mirror_average::mirrored_observed;
use phasemp_completion::{embedded, Observed, JOINTS};
use phasemp_motion::mirror::mirrored;
use phasemp_motion::Motion;

mod common;
use common::{mpjpe, sample_clips as samples};

/// Mean joint position error over every frame, mm.
fn mpjpe_all(a: &Motion, b: &Motion) -> f64 {
    mpjpe(a, b, &(0..a.frames()).collect::<Vec<_>>())
}

#[test]
fn an_observation_mirrored_twice_comes_back() {
    let w = samples()[0].slice(0, 70).unwrap();
    let p = w.global_positions();
    let seen: Vec<bool> = (0..p.len())
        .map(|i| i % 3 == 0 || i % JOINTS == 4)
        .collect();
    let obs = Observed::positions(p, seen, 30.0, true);
    let twice = mirrored_observed(&mirrored_observed(&obs).unwrap()).unwrap();
    assert_eq!(twice.rotation_seen, obs.rotation_seen);
    assert_eq!(twice.position_seen, obs.position_seen);
    assert_eq!(twice.positions, obs.positions);
    assert!(mpjpe_all(&twice.motion, &obs.motion) < 1e-3);
    let once = mirrored_observed(&obs).unwrap();
    assert_ne!(
        once.position_seen, obs.position_seen,
        "the mask moves to the partner joints"
    );
}

#[test]
fn the_mirror_average_is_nearer_the_capture_than_one_completion() {
    let net = embedded::default_model().unwrap();
    let legs = phasemp_completion::masks::LEGS;
    let trackers = phasemp_completion::masks::TRACKERS;
    // [direct, mirrored back, averaged] per task, mm summed over windows.
    let mut sums = [[0.0f64; 3]; 3];
    for clip in samples() {
        for start in (0..clip.frames().saturating_sub(121)).step_by(90).take(3) {
            let w = clip.slice(start, start + 91).unwrap();
            let p = w.global_positions();
            let known: Vec<bool> = (0..91).map(|f| f % 30 == 0).collect();
            let keys = Observed::keys(w.clone(), &known);
            let lower = |i: usize| !legs.contains(&(i % JOINTS));
            let sparse = |i: usize| trackers.contains(&(i % JOINTS));
            let positions = |seen: &dyn Fn(usize) -> bool| {
                Observed::positions(p.clone(), (0..p.len()).map(seen).collect(), 30.0, false)
            };
            for (k, obs) in [keys, positions(&lower), positions(&sparse)]
                .iter()
                .enumerate()
            {
                let direct = net.complete(obs).unwrap();
                let back =
                    mirrored(&net.complete(&mirrored_observed(obs).unwrap()).unwrap()).unwrap();
                let averaged = net.complete_mirror_averaged(obs).unwrap();
                // Each rotation on the direct answer's side of the sphere (a fit reads q, −q apart).
                assert!(averaged
                    .rotations
                    .iter()
                    .zip(&direct.rotations)
                    .all(|(x, y)| x.dot(*y) >= 0.0));
                for f in obs.exact_frames() {
                    assert_eq!(averaged.frame_rotations(f), w.frame_rotations(f));
                }
                sums[k][0] += mpjpe_all(&direct, &w);
                sums[k][1] += mpjpe_all(&back, &w);
                sums[k][2] += mpjpe_all(&averaged, &w);
            }
        }
    }
    eprintln!("keys K=30 {:?}, lower body {:?}, trackers {:?} (direct, mirrored back, averaged; mm summed)", sums[0], sums[1], sums[2]);
    for s in sums {
        assert!(
            s[1] < 1.2 * s[0],
            "the mirrored completion is much worse: {s:?}"
        );
        assert!(s[2] < s[0], "the average is no nearer: {s:?}");
    }
}
