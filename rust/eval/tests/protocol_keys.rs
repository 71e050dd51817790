//! The `keys` variants of BENCHMARKS.md: their windows and key frames,
//! long gaps (K = 60, 120) included.

use phasemp_eval::protocol::{observe, windows, Variant};
use phasemp_eval::task::{Observation, TaskKind};
use phasemp_motion::dataset::Clip;
use phasemp_motion::retarget::canonical;
use phasemp_motion::Motion;

fn clip(frames: usize) -> Clip {
    Clip {
        name: "synthetic.bvh".into(),
        labels: None,
        motion: Motion::rest(canonical::skeleton(), 30.0, frames),
    }
}

fn keys_of(variant: Variant, motion: &Motion) -> Vec<usize> {
    match observe(variant, motion, 0, 0).unwrap() {
        Observation::Poses { known, .. } => (0..known.len()).filter(|&f| known[f]).collect(),
        _ => panic!("keys observe full poses"),
    }
}

#[test]
fn long_key_gaps_use_121_frame_windows_with_keys_at_both_ends() {
    let clips = vec![clip(400)];
    for (every, expected) in [(60, vec![0, 60, 120]), (120, vec![0, 120])] {
        let v = Variant::Keys { every };
        assert_eq!(v.window(), (121, 120));
        let w = windows(&clips, v, None);
        // Starts 0, 120, 240 fit in 400 frames; 360 does not.
        assert_eq!(w.len(), 3, "K={every}");
        assert!(w.iter().all(|w| w.frames == 121));
        let m = clips[0].motion.slice(0, 121).unwrap();
        assert_eq!(keys_of(v, &m), expected, "K={every}");
    }
}

#[test]
fn short_key_gaps_keep_91_frame_windows() {
    let clips = vec![clip(200)];
    for every in [10, 15, 30] {
        let v = Variant::Keys { every };
        assert_eq!(v.window(), (91, 90));
        let m = clips[0].motion.slice(0, 91).unwrap();
        let keys = keys_of(v, &m);
        assert_eq!(keys.first(), Some(&0));
        assert_eq!(keys.last(), Some(&90));
        assert_eq!(keys.len(), 90 / every + 1);
    }
    let names: Vec<String> = Variant::all(TaskKind::Keys)
        .into_iter()
        .map(|v| v.name())
        .collect();
    assert_eq!(names, ["10", "15", "30", "60", "120"]);
}
