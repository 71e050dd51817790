//! The shipped network against the capture on a fixed handful of val
//! windows (the two sample clips of `samples/bandai`, both of val's
//! dataset-1 part, the unseen style): keys every 30 frames and a 30-frame
//! transition against the classical curve, jitter noise against its input;
//! the lower body and six trackers from 3D positions against their fill.

use phasemp_completion::masks::add_noise;
use phasemp_completion::{embedded, Observed, JOINTS};
use phasemp_motion::keyed;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

mod common;
use common::{mpjpe, sample_clips as samples};

#[test]
fn the_shipped_network_beats_the_classical_fill_on_val_windows() {
    assert!(
        embedded::is_embedded(),
        "rust/completion/model holds no network"
    );
    let net = embedded::default_model().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let (mut keys, mut transition, mut noise) = ([0.0; 2], [0.0; 2], [0.0; 2]);
    for clip in samples() {
        for start in (0..clip.frames().saturating_sub(121)).step_by(90).take(3) {
            let w = clip.slice(start, start + 91).unwrap();
            // Keys every 30 frames: the network against the key curve; keys exact.
            let known: Vec<bool> = (0..91).map(|f| f % 30 == 0).collect();
            let out = net.complete(&Observed::keys(w.clone(), &known)).unwrap();
            for k in [0, 30, 60, 90] {
                assert_eq!(out.frame_rotations(k), w.frame_rotations(k));
            }
            let between: Vec<usize> = (0..91).filter(|f| f % 30 != 0).collect();
            keys[0] += mpjpe(&out, &w, &between);
            keys[1] += mpjpe(&keyed::interpolate(&w, &[0, 30, 60, 90]), &w, &between);
            // A 30-frame transition after 10 context frames.
            let w = clip.slice(start, start + 65).unwrap();
            let known: Vec<bool> = (0..65).map(|f| f < 10 || f == 40).collect();
            let out = net.complete(&Observed::keys(w.clone(), &known)).unwrap();
            let gap: Vec<usize> = (10..40).collect();
            let mut key_frames: Vec<usize> = (0..10).collect();
            key_frames.push(40);
            transition[0] += mpjpe(&out, &w, &gap);
            transition[1] += mpjpe(&keyed::interpolate(&w, &key_frames), &w, &gap);
            // Jitter: 4° on every rotation, 1 cm on the root.
            let w = clip.slice(start, start + 120).unwrap();
            let mut noisy = w.clone();
            add_noise(&mut noisy, &mut rng, 4.0, 0.01, false);
            let out = net.complete(&Observed::noisy(noisy.clone())).unwrap();
            let all: Vec<usize> = (0..120).collect();
            noise[0] += mpjpe(&out, &w, &all);
            noise[1] += mpjpe(&noisy, &w, &all);
        }
    }
    eprintln!("keys K=30 {keys:?}, transition T=30 {transition:?}, jitter {noise:?} (network, classical; mm summed over windows)");
    assert!(keys[0] < 0.9 * keys[1], "keys: {keys:?}");
    assert!(
        transition[0] < 0.9 * transition[1],
        "transition: {transition:?}"
    );
    assert!(noise[0] < 0.85 * noise[1], "jitter: {noise:?}");
}

#[test]
fn the_shipped_network_reads_positions_better_than_their_fill() {
    let net = embedded::default_model().unwrap();
    assert!(
        net.meta().config.observed_positions,
        "the shipped network reads no observed positions"
    );
    let legs = phasemp_completion::masks::LEGS;
    let trackers = phasemp_completion::masks::TRACKERS;
    let (mut lower, mut sparse) = ([0.0; 2], [0.0; 2]);
    for clip in samples() {
        for start in (0..clip.frames().saturating_sub(121)).step_by(90).take(3) {
            let w = clip.slice(start, start + 120).unwrap();
            let p = w.global_positions();
            let all: Vec<usize> = (0..120).collect();
            for (seen_joint, sums) in [
                (
                    &(|j: usize| !legs.contains(&j)) as &dyn Fn(usize) -> bool,
                    &mut lower,
                ),
                (&|j: usize| trackers.contains(&j), &mut sparse),
            ] {
                let seen: Vec<bool> = (0..p.len()).map(|i| seen_joint(i % JOINTS)).collect();
                let obs = Observed::positions(p.clone(), seen, 30.0, false);
                let out = net.complete(&obs).unwrap();
                let fill = phasemp_completion::fill::classical_fill(&obs);
                sums[0] += mpjpe(&out, &w, &all);
                sums[1] += mpjpe(&fill, &w, &all);
            }
        }
    }
    eprintln!("lower body {lower:?}, sparse {sparse:?} (network, fill read off the positions; mm summed over windows)");
    assert!(lower[0] < 0.8 * lower[1], "lower body: {lower:?}");
    assert!(sparse[0] < 0.8 * sparse[1], "sparse: {sparse:?}");
}
