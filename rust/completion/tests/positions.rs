//! Windows observed as 3D joint positions: the classical fill read off them
//! by swing IK, a widened network (reading positions, or with a wider
//! hidden layer) that computes what it did before it is trained, and typed
//! errors for bad positions.

mod common;

use glam::Vec3;
use phasemp_completion::features::window_arrays;
use phasemp_completion::{CompletionConfig, CompletionError, Observed, JOINTS};

use common::{assert_same_output, keys_input, live_net, raw_output, walk};

#[test]
fn the_fill_of_seen_positions_puts_the_joints_where_they_were_seen() {
    let m = walk(91);
    let p = m.global_positions();
    let mut seen = vec![true; p.len()];
    // The legs never seen, every joint unseen for frames 40..50.
    for f in 0..91 {
        for j in [13, 14, 15, 16, 17, 18, 19, 20] {
            seen[f * JOINTS + j] = false;
        }
    }
    seen[40 * JOINTS..50 * JOINTS].fill(false);
    let obs = Observed::positions(p.clone(), seen.clone(), 30.0, false);
    obs.validate(121).unwrap();
    let fill = phasemp_completion::fill::classical_fill(&obs);
    let q = fill.global_positions();
    let err = |range: std::ops::Range<usize>, joints: &[usize]| {
        let mut s = 0.0;
        let mut n = 0;
        for f in range {
            for &j in joints {
                s += (q[f * JOINTS + j] - p[f * JOINTS + j]).length();
                n += 1;
            }
        }
        s / n as f32
    };
    let upper: Vec<usize> = (0..13).collect();
    assert!(
        err(0..40, &upper) < 0.01,
        "seen upper body: {} m",
        err(0..40, &upper)
    );
    // The legs hang at rest: far from where the walk put them, but placed under the Hips.
    assert!(err(0..40, &[15, 19]) > 0.02);
    // Through the gap, the upper body runs between its sides.
    assert!(err(40..50, &upper) < 0.05, "gap: {} m", err(40..50, &upper));
}

#[test]
fn a_widened_network_reads_positions_and_computes_what_it_did() {
    let device = phasemp_pae::default_device();
    let narrow = CompletionConfig::no_phase().with_width(16).with_hidden(16);
    let wide = narrow.clone().with_observed_positions(true);
    let net = live_net(&narrow, 3);
    let m = walk(65);
    let known: Vec<bool> = (0..65).map(|f| f % 16 == 0).collect();
    let obs = Observed::keys(m, &known);
    let a = window_arrays(&obs, None, false).unwrap();
    let b = window_arrays(&obs, None, true).unwrap();
    assert_eq!(a.input.len() / 65, narrow.input());
    assert_eq!(b.input.len() / 65, wide.input());
    let before = raw_output(&net, &a.input, 65, narrow.input());
    let widened = net.widened(&narrow, &wide).unwrap();
    widened.check_signature(&wide).unwrap();
    let mut input = b.input.clone();
    // Whatever the new inputs hold, they have no effect yet.
    for (i, x) in input.iter_mut().enumerate() {
        if i % wide.input() >= narrow.input() {
            *x = 0.7;
        }
    }
    let after = raw_output(&widened, &input, 65, wide.input());
    assert_same_output(&before, &after);
    // Widening to another shape is refused.
    let other = narrow.clone().with_width(32).with_observed_positions(true);
    assert!(matches!(
        narrow.init(&device).widened(&narrow, &other),
        Err(CompletionError::ConfigMismatch(_))
    ));
}

#[test]
fn a_wider_hidden_layer_computes_what_the_network_did() {
    let device = phasemp_pae::default_device();
    let narrow = CompletionConfig::no_phase()
        .with_width(16)
        .with_hidden(16)
        .with_observed_positions(true);
    let wide = narrow.clone().with_hidden(40);
    let net = live_net(&narrow, 5);
    let input = keys_input(65);
    let before = raw_output(&net, &input, 65, narrow.input());
    let widened = net.widened(&narrow, &wide).unwrap();
    widened.check_signature(&wide).unwrap();
    assert_eq!(widened.blocks[0].mix.weight.dims()[1], 40);
    assert_eq!(widened.blocks[0].project.weight.dims()[0], 40);
    let after = raw_output(&widened, &input, 65, narrow.input());
    assert_same_output(&before, &after);
    // The new units are live: their incoming weights are seeded, not zero
    // (only their outgoing weights start at zero).
    let fresh: f32 = widened.blocks[0]
        .mix
        .weight
        .val()
        .narrow(1, 16, 24)
        .abs()
        .sum()
        .into_scalar();
    assert!(fresh > 0.0);
    // A narrower hidden layer is refused.
    assert!(matches!(
        wide.init(&device).widened(&wide, &narrow),
        Err(CompletionError::ConfigMismatch(_))
    ));
}

#[test]
fn a_non_finite_seen_position_is_a_typed_error() {
    let m = walk(65);
    let mut p = m.global_positions();
    p[10 * JOINTS + 8] = Vec3::new(f32::NAN, 0.0, 0.0);
    let obs = Observed::positions(p, vec![true; 65 * JOINTS], 30.0, true);
    match obs.validate(121) {
        Err(CompletionError::Observation(msg)) => {
            assert!(msg.contains("frame 10") && msg.contains("Hand_L"), "{msg}")
        }
        other => panic!("expected an observation error, got {other:?}"),
    }
}
