//! Loading the bundled sample split through the cache.

use std::path::PathBuf;

use phasemp_motion::dataset::{cut_windows, load_clips, LoadOptions};

fn samples() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../samples/bandai")
}

#[test]
fn loads_samples_collapses_root_and_caches() {
    let cache = std::env::temp_dir().join(format!("phasemp-cache-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&cache);
    let opts = LoadOptions {
        cache_dir: Some(cache.clone()),
        ..LoadOptions::default()
    };
    let dir = samples();
    let fresh = load_clips(&dir, &dir.join("list.txt"), &opts).unwrap();
    assert_eq!(fresh.len(), 2);
    assert_eq!(fresh[0].name, "dataset-1_walk_proud_001.bvh.gz");
    assert_eq!(fresh[0].labels.as_ref().unwrap().content, "walk");
    let m = &fresh[0].motion;
    assert_eq!(m.frames(), 331);
    assert_eq!(m.joints(), 21, "joint_Root is folded into Hips");
    assert_eq!(m.skeleton.joints[0].name, "Hips");
    assert_eq!(m.fps, 30.0);
    // Hips height of a standing adult, metres.
    let y = m.translation(0, 0).y;
    assert!((0.8..1.1).contains(&y), "hips height {y}");

    // The cache file exists now and gives the same clips.
    let files: Vec<_> = std::fs::read_dir(&cache).unwrap().collect();
    assert_eq!(files.len(), 1);
    let cached = load_clips(&dir, &dir.join("list.txt"), &opts).unwrap();
    for (a, b) in fresh.iter().zip(&cached) {
        assert_eq!(a.name, b.name);
        assert_eq!(a.motion, b.motion);
    }

    // Windows: 331 frames, 120 long, step 120 → 2; 141 frames → 1.
    let w = cut_windows(&fresh, 120, 120, None);
    assert_eq!(w.len(), 3);
    assert_eq!((w[2].clip, w[2].start), (1, 0));
    assert_eq!(cut_windows(&fresh, 120, 120, Some(2)).len(), 2);
    let _ = std::fs::remove_dir_all(&cache);
}

#[test]
fn missing_clip_names_the_file() {
    let dir = std::env::temp_dir().join(format!("phasemp-missing-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("list.txt"), "nope.bvh\n").unwrap();
    let e = load_clips(&dir, &dir.join("list.txt"), &LoadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("nope.bvh"), "{e}");
}
