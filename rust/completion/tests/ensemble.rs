//! Ensembles: the mean of answers weighs each alike, keys come back bit for
//! bit, and a network averaged with itself answers as it does alone.

use glam::Vec3;
use phasemp_completion::ensemble::{complete_averaged, mean};
use phasemp_completion::{embedded, Observed, JOINTS};

mod common;
use common::{mpjpe, walk};

#[test]
fn the_mean_weighs_every_answer_alike() {
    let answers: Vec<_> = [0.0f32, 0.3, 0.9]
        .iter()
        .map(|&x| {
            let mut m = walk(20);
            for f in 0..20 {
                m.translations[f * JOINTS] += Vec3::new(x, 0.0, 0.0);
            }
            m
        })
        .collect();
    let out = mean(&answers).unwrap();
    let base = walk(20);
    for f in 0..20 {
        let dx = out.translations[f * JOINTS].x - base.translations[f * JOINTS].x;
        assert!((dx - 0.4).abs() < 1e-5, "frame {f}: {dx}");
    }
    assert!(mean(&[]).is_err(), "no answers is an error");
}

#[test]
fn a_network_averaged_with_itself_keeps_its_answer_and_the_keys() {
    let net = embedded::default_model().unwrap();
    let truth = walk(61);
    let known: Vec<bool> = (0..61).map(|f| f % 30 == 0).collect();
    let obs = Observed::keys(truth.clone(), &known);
    let alone = net.complete(&obs).unwrap();
    let both = complete_averaged(&[&net, &net], &obs, |c, o| c.complete(o)).unwrap();
    let all: Vec<usize> = (0..61).collect();
    assert!(mpjpe(&both, &alone, &all) < 1e-3);
    for f in [0, 30, 60] {
        assert_eq!(both.frame_rotations(f), truth.frame_rotations(f));
    }
    // The in-between frames are the network's, not the keys' held.
    assert!(mpjpe(&both, &truth, &[15]) > 0.0);
}
