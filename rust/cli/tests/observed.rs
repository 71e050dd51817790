//! `phasemp track | fill | lift2d`, run as a user runs them, on observations
//! made from the bundled sample clip.

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;
use common::text;

use phasemp_eval::camera::Camera;
use phasemp_motion::bvh::{self, ReadOptions};
use phasemp_motion::retarget::{canonical, to_canonical};

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("phasemp-cli-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn phasemp(args: &[&str]) -> Output {
    common::phasemp(args, None)
}

/// World positions of the canonical joints of 45 frames of the walk sample.
fn sample_positions() -> Vec<Vec<glam::Vec3>> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../samples/bandai/dataset-1_walk_proud_001.bvh.gz");
    let m = to_canonical(&bvh::read_file(&path, &ReadOptions { scale: 0.01 }).unwrap())
        .unwrap()
        .slice(30, 75)
        .unwrap();
    m.global_positions()
        .chunks(m.joints())
        .map(|c| c.to_vec())
        .collect()
}

#[test]
fn track_fits_sparse_trackers_and_writes_a_bvh() {
    let dir = scratch("track");
    let names = ["Hips", "Head", "Hand_L", "Hand_R", "Foot_L", "Foot_R"];
    let frames: Vec<serde_json::Value> = sample_positions()
        .iter()
        .map(|f| {
            names
                .iter()
                .map(|n| f[canonical::index_of(n).unwrap()].to_array().to_vec())
                .collect()
        })
        .collect();
    let obs = dir.join("trackers.json");
    std::fs::write(
        &obs,
        serde_json::json!({"fps": 30, "joints": names, "frames": frames}).to_string(),
    )
    .unwrap();
    let out = dir.join("tracked.bvh");
    let run = phasemp(&[
        "track",
        obs.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--json",
        dir.join("d.json").to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", text(&run));
    let m = bvh::read_file(&out, &ReadOptions { scale: 0.01 }).unwrap();
    assert_eq!((m.frames(), m.joints()), (45, 21));
    // The written hips follow the tracker (the BVH is in centimetres).
    let hips = sample_positions()[20][0];
    assert!(
        (m.root_positions()[20] - hips).length() < 0.1,
        "{:?} vs {hips:?}",
        m.root_positions()[20]
    );
    // Zero stage-3 iterations is refused before anything is fitted.
    let none = phasemp(&[
        "track",
        obs.to_str().unwrap(),
        "-o",
        dir.join("none.bvh").to_str().unwrap(),
        "--iterations",
        "0",
    ]);
    assert!(!none.status.success());
    assert!(
        text(&none).contains("--iterations must be at least 1"),
        "{}",
        text(&none)
    );
    assert!(!dir.join("none.bvh").exists());
    // An unknown joint name is an error that names the known ones.
    std::fs::write(
        &obs,
        r#"{"fps": 30, "joints": ["Pelvis"], "frames": [[[0, 1, 0]]]}"#,
    )
    .unwrap();
    let bad = phasemp(&[
        "track",
        obs.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--stage1",
    ]);
    assert!(!bad.status.success());
    assert!(
        text(&bad).contains("unknown joint 'Pelvis'") && text(&bad).contains("Hand_L"),
        "{}",
        text(&bad)
    );
}

#[test]
fn lift2d_reads_coco17_keypoints_and_refuses_a_camera_facing_away() {
    let dir = scratch("lift2d");
    let cam = Camera::benchmark();
    // COCO-17 from the canonical joints: joints stand in for keypoints (ears → Head).
    let coco_from = [4, 4, 4, 4, 4, 6, 10, 7, 11, 8, 12, 13, 17, 14, 18, 15, 19];
    let frames: Vec<serde_json::Value> = sample_positions()
        .iter()
        .map(|f| {
            coco_from
                .iter()
                .map(|&j| {
                    let p = cam.project(f[j]).unwrap();
                    vec![p.x, p.y, 0.9]
                })
                .collect()
        })
        .collect();
    let obs = dir.join("keypoints.json");
    std::fs::write(
        &obs,
        serde_json::json!({"fps": 30, "layout": "coco17", "frames": frames}).to_string(),
    )
    .unwrap();
    let out = dir.join("lifted.bvh");
    let run = phasemp(&[
        "lift2d",
        obs.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--stage1",
    ]);
    assert!(run.status.success(), "{}", text(&run));
    assert_eq!(
        bvh::read_file(&out, &ReadOptions { scale: 0.01 })
            .unwrap()
            .frames(),
        45
    );
    // The same keypoints with a camera tilted towards the sky.
    let tilted = serde_json::json!({"fps": 30, "layout": "coco17", "frames": frames,
        "camera": {"focal": 1000, "principal": [960, 540], "size": [1920, 1080], "position": [0, 1.2, 8], "rotation": [0.479, 0, 0, 0.878]}});
    std::fs::write(&obs, tilted.to_string()).unwrap();
    let bad = phasemp(&[
        "lift2d",
        obs.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--stage1",
    ]);
    assert!(!bad.status.success());
    assert!(
        text(&bad).contains("in front of the camera"),
        "{}",
        text(&bad)
    );
}
