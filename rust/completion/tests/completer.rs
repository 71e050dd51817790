//! The completer's contract on small inputs: typed errors for windows it
//! cannot complete, keys back bit for bit, the same output for the same
//! input, long motions in overlapping windows. An untrained (zero-output)
//! network keeps these fast; the shipped network's quality is checked in
//! `shipped.rs`.

mod common;

use glam::Quat;
use phasemp_completion::stats::InputStats;
use phasemp_completion::store::ModelMeta;
use phasemp_completion::{Completer, CompletionConfig, CompletionError, Observed, JOINTS};
use phasemp_motion::retarget::canonical;
use phasemp_motion::Motion;

use common::walk;

fn completer() -> Completer {
    let config = CompletionConfig::no_phase().with_width(16).with_hidden(16);
    let device = phasemp_pae::default_device();
    let net = config.init(&device);
    let stats = InputStats {
        mean: vec![0.0; config.input()],
        std: vec![1.0; config.input()],
    };
    Completer::new(net, ModelMeta::new(config, stats)).unwrap()
}

fn observation_error(r: Result<Vec<Motion>, CompletionError>) -> String {
    match r {
        Err(CompletionError::Observation(m)) => m,
        other => panic!("expected an observation error, got {other:?}"),
    }
}

#[test]
fn windows_it_cannot_complete_get_typed_errors() {
    let c = completer();
    // An empty window.
    let empty = Observed::keys(Motion::rest(canonical::skeleton(), 30.0, 0), &[]);
    assert!(observation_error(c.complete_windows(&[empty])).contains("no frames"));
    // NaN where something is observed.
    let mut m = walk(91);
    m.rotations[30 * JOINTS + 4] = Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0);
    let known: Vec<bool> = (0..91).map(|f| f % 30 == 0).collect();
    let msg = observation_error(c.complete_windows(&[Observed::keys(m, &known)]));
    assert!(msg.contains("frame 30") && msg.contains("Head"), "{msg}");
    // Longer than the network's window.
    let long = Observed::keys(walk(200), &vec![true; 200]);
    assert!(observation_error(c.complete_windows(&[long])).contains("at most 121"));
    // A mask that observes nothing.
    let nothing = Observed::keys(walk(91), &[false; 91]);
    assert!(observation_error(c.complete_windows(&[nothing])).contains("no frame"));
    // Another frame rate.
    let mut slow = walk(91);
    slow.fps = 24.0;
    assert!(observation_error(c.complete_windows(&[Observed::keys(slow, &known)])).contains("fps"));
}

#[test]
fn keys_come_back_bit_for_bit_and_the_same_input_gives_the_same_output() {
    let c = completer();
    let m = walk(91);
    let known: Vec<bool> = (0..91).map(|f| f % 30 == 0).collect();
    let obs = Observed::keys(m.clone(), &known);
    let a = c.complete(&obs).unwrap();
    let b = c.complete(&obs).unwrap();
    assert_eq!(a, b);
    for k in [0, 30, 60, 90] {
        assert_eq!(a.frame_translations(k), m.frame_translations(k));
        assert_eq!(a.frame_rotations(k), m.frame_rotations(k));
    }
    // Between the keys an untrained network returns the classical curve.
    let curve = phasemp_motion::keyed::interpolate(&m, &[0, 30, 60, 90]);
    for f in [7, 45, 83] {
        assert!((a.translation(f, 0) - curve.translation(f, 0)).length() < 1e-4);
        assert!(a.rotation(f, 9).dot(curve.rotation(f, 9)).abs() > 1.0 - 1e-5);
    }
}

#[test]
fn a_long_motion_is_completed_in_overlapping_windows() {
    let c = completer();
    let m = walk(400);
    let obs = Observed::noisy(m.clone());
    let out = c.complete(&obs).unwrap();
    assert_eq!(out.frames(), 400);
    // The untrained network returns its input: no seam at the window joins.
    for f in 0..400 {
        assert!(
            (out.translation(f, 0) - m.translation(f, 0)).length() < 1e-4,
            "frame {f}"
        );
    }
}
