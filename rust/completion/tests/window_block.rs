//! The window-wide block: its span matrices average and spread as they say,
//! a network grown by it computes what it did until trained, the block is
//! live once its last layer is, and configs saved before it existed load.

mod common;

use burn::prelude::*;
use phasemp_completion::config::with_added_fields;
use phasemp_completion::model::span_matrices;
use phasemp_completion::{CompletionConfig, CompletionNet};

use common::{assert_same_output, keys_input, live_net, max_abs_diff, raw_output};

#[test]
fn the_span_matrices_average_each_span_and_spread_between_centres() {
    for (frames, spans) in [(121, 16), (65, 16), (10, 16), (1, 4), (91, 7)] {
        let (pool, spread) = span_matrices(frames, spans);
        for s in 0..spans {
            let row: f32 = pool[s * frames..(s + 1) * frames].iter().sum();
            assert!(
                (row - 1.0).abs() < 1e-5,
                "{frames}/{spans}: span {s} sums to {row}"
            );
        }
        for f in 0..frames {
            let row = &spread[f * spans..(f + 1) * spans];
            assert!((row.iter().sum::<f32>() - 1.0).abs() < 1e-5);
            assert!(row.iter().all(|&w| w >= 0.0));
        }
    }
    // 121 frames in 16 spans: span 0 is frames 0..7 (centre 3), span 1 frames 7..15 (centre 10.5).
    let (pool, spread) = span_matrices(121, 16);
    assert!((pool[0] - 1.0 / 7.0).abs() < 1e-6 && pool[7] == 0.0);
    assert_eq!(
        spread[3 * 16],
        1.0,
        "a span's centre takes that span's value"
    );
    assert_eq!(
        spread[0], 1.0,
        "frames before the first centre take the first span's"
    );
    let w = &spread[7 * 16..8 * 16];
    assert!((w[0] - 3.5 / 7.5).abs() < 1e-5 && (w[1] - 4.0 / 7.5).abs() < 1e-5);
}

#[test]
fn a_network_grown_by_a_window_block_computes_what_it_did() {
    let device = phasemp_pae::default_device();
    let plain = CompletionConfig::no_phase()
        .with_width(16)
        .with_hidden(16)
        .with_observed_positions(true);
    let grown = plain
        .clone()
        .with_window_spans(8)
        .with_window_span_width(4)
        .with_window_hidden(24);
    let net = live_net(&plain, 5);
    let input = keys_input(65);
    let run = |net: &CompletionNet| raw_output(net, &input, 65, plain.input());
    let before = run(&net);
    let mut widened = net.widened(&plain, &grown).unwrap();
    widened.check_signature(&grown).unwrap();
    assert_same_output(&before, &run(&widened));
    // Live once its last layer is: the output changes.
    let window = widened.window.as_mut().expect("a window block");
    let [a, b] = window.widen.weight.dims();
    let w: Vec<f32> = (0..a * b).map(|k| ((k % 3) as f32 - 1.0) * 0.1).collect();
    window.widen.weight = burn::module::Param::from_data(TensorData::new(w, [a, b]), &device);
    let live = run(&widened);
    let moved = max_abs_diff(&before, &live);
    assert!(moved > 1e-4, "{moved}");
    // The plain network's signature does not fit the grown config.
    assert!(plain.init(&device).check_signature(&grown).is_err());
}

#[test]
fn a_config_saved_before_the_window_block_reads_as_none() {
    let mut old = serde_json::json!({
        "phase_features": 24, "width": 128, "hidden": 256,
        "dilations": [1, 2, 4, 8, 16, 32, 1, 4], "fps": 30.0, "max_frames": 121,
        "observed_positions": true
    });
    assert!(serde_json::from_value::<CompletionConfig>(old.clone()).is_err());
    with_added_fields(&mut old);
    let config: CompletionConfig = serde_json::from_value(old).unwrap();
    assert_eq!(config.window_spans, 0);
    assert_eq!(
        config,
        CompletionConfig::new().with_observed_positions(true)
    );
}
