//! A user's own data, as a user runs it: a folder of BVH files on another rig
//! (CMU's, 31 joints) at another frame rate (120 fps) goes through
//! `phasemp data`, `eval`, a one-epoch `train prior` and `train pae`, and
//! `phasemp batch denoise`, each one command.

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;
use common::text;

use phasemp_motion::bvh::{self, ReadOptions};
use phasemp_motion::retarget::Preset;

fn cmu_fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../motion/tests/fixtures/cmu_01_01.bvh")
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("phasemp-user-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn phasemp(args: &[&str], cache: &Path) -> Output {
    common::phasemp(args, Some(cache))
}

/// A library of five CMU takes (copies of 01_01 under four content names, one
/// in a sub-folder) and one corrupt file.
fn library(root: &Path) -> PathBuf {
    let lib = root.join("library");
    std::fs::create_dir_all(lib.join("sub")).unwrap();
    let first_600 = {
        // 5 s at 120 fps keeps the test quick.
        let text = std::fs::read_to_string(cmu_fixture()).unwrap();
        let (head, motion) = text.split_once("MOTION").unwrap();
        let lines: Vec<&str> = motion.lines().collect();
        let frames: Vec<&str> = lines[3..603].to_vec();
        format!(
            "{head}MOTION\nFrames: 600\n{}\n{}\n",
            lines[2],
            frames.join("\n")
        )
    };
    for name in [
        "walk_01.bvh",
        "walk_02.bvh",
        "run_01.bvh",
        "jump_01.bvh",
        "sub/kick_03.bvh",
    ] {
        std::fs::write(lib.join(name), &first_600).unwrap();
    }
    std::fs::write(lib.join("broken.bvh"), "HIERARCHY\nROOT Hips\n{\n").unwrap();
    lib
}

fn list(dir: &Path, name: &str) -> Vec<String> {
    std::fs::read_to_string(dir.join(name))
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(str::to_string)
        .collect()
}

#[test]
fn a_folder_of_another_rig_prepares_evaluates_trains_and_batches() {
    let root = scratch("flow");
    let cache = root.join("cache");
    let lib = library(&root);
    let lib_s = lib.to_str().unwrap();

    // Prepare: every usable take listed once, the corrupt one left out with why.
    let out = phasemp(&["data", lib_s], &cache);
    assert!(out.status.success(), "{}", text(&out));
    assert!(text(&out).contains("left out broken.bvh"), "{}", text(&out));
    let (train, val, test) = (
        list(&lib, "train.txt"),
        list(&lib, "val.txt"),
        list(&lib, "test.txt"),
    );
    assert!(!train.is_empty() && !val.is_empty(), "{train:?} {val:?}");
    let mut all: Vec<String> = [train.clone(), val.clone(), test].concat();
    all.sort();
    assert_eq!(
        all,
        [
            "jump_01.bvh",
            "run_01.bvh",
            "sub/kick_03.bvh",
            "walk_01.bvh",
            "walk_02.bvh"
        ]
    );
    // Takes of one content stay together.
    let walks: Vec<bool> = ["walk_01.bvh", "walk_02.bvh"]
        .iter()
        .map(|w| train.iter().any(|t| t == w))
        .collect();
    assert_eq!(walks[0], walks[1]);
    // The same folder gives the same lists again.
    let again = phasemp(&["data", lib_s], &cache);
    assert!(again.status.success(), "{}", text(&again));
    assert_eq!(list(&lib, "train.txt"), train);
    // A hand-made list is not replaced without --force.
    let own = root.join("own");
    std::fs::create_dir_all(&own).unwrap();
    std::fs::copy(lib.join("walk_01.bvh"), own.join("a.bvh")).unwrap();
    std::fs::write(own.join("train.txt"), "a.bvh\n").unwrap();
    let refused = phasemp(&["data", own.to_str().unwrap()], &cache);
    assert!(!refused.status.success());
    assert!(text(&refused).contains("--force"), "{}", text(&refused));
    assert_eq!(
        std::fs::read_to_string(own.join("train.txt")).unwrap(),
        "a.bvh\n"
    );

    // Eval on the folder directly: the learned fit against interpolation.
    let json = root.join("eval.json");
    let out = phasemp(
        &[
            "eval",
            "keys",
            "--data",
            lib_s,
            "--variant",
            "30",
            "--method",
            "interp,phasemp",
            "--limit",
            "2",
            "--iterations",
            "5",
            "--json",
            json.to_str().unwrap(),
        ],
        &cache,
    );
    assert!(out.status.success(), "{}", text(&out));
    let rows: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let mpjpe = |m: &str| {
        rows.as_array()
            .unwrap()
            .iter()
            .find(|r| r["method"] == m)
            .unwrap_or_else(|| panic!("no {m} row"))["metrics"]["mpjpe"]
            .as_f64()
            .unwrap()
    };
    let (interp, learned) = (mpjpe("interp"), mpjpe("phasemp"));
    // The take is retargeted and resampled: errors of a human motion, in mm,
    // and the fit no worse than the curve it starts from.
    assert!(interp > 5.0 && interp < 400.0, "interp {interp}");
    assert!(
        learned < 1.1 * interp,
        "phasemp {learned} against interp {interp}"
    );

    // One-epoch training runs on the folder (phase model, then prior).
    let pae = root.join("pae");
    let out = phasemp(
        &[
            "train",
            "pae",
            "--data",
            lib_s,
            "--out",
            pae.to_str().unwrap(),
            "--epochs",
            "1",
            "--windows",
            "32",
        ],
        &cache,
    );
    assert!(out.status.success(), "{}", text(&out));
    assert!(pae.join("model_card.json").exists());
    let prior = root.join("prior");
    let out = phasemp(
        &[
            "train",
            "prior",
            "--data",
            lib_s,
            "--out",
            prior.to_str().unwrap(),
            "--epochs",
            "1",
            "--sequences",
            "32",
            "--batch",
            "16",
        ],
        &cache,
    );
    assert!(out.status.success(), "{}", text(&out));
    assert!(prior.join("best").join("prior.json").exists());

    // Batch denoise: every good take written at its own rate on its own rig;
    // the corrupt one reported, not stopping the others.
    let cleaned = root.join("cleaned");
    let report = root.join("report.json");
    let batch = |extra: &[&str]| {
        let mut args = vec![
            "batch",
            "denoise",
            lib_s,
            cleaned.to_str().unwrap(),
            "--iterations",
            "3",
            "--report",
            report.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        phasemp(&args, &cache)
    };
    let out = batch(&[]);
    assert!(
        !out.status.success(),
        "a failed take gives a failing exit status"
    );
    // Named as it fails, also when stderr is a log rather than a terminal.
    assert!(text(&out).contains("failed broken.bvh"), "{}", text(&out));
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    assert_eq!(
        (r["done"].as_u64(), r["failed"].as_u64()),
        (Some(5), Some(1)),
        "{r}"
    );
    let broken = r["results"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["take"] == "broken.bvh")
        .unwrap();
    assert_eq!(broken["status"], "failed");
    assert!(broken["error"].as_str().unwrap().contains("broken.bvh"));
    let scale = Preset::Cmu.default_scale();
    let read = |p: &Path| bvh::read_file(p, &ReadOptions { scale }).unwrap();
    let original = read(&lib.join("sub/kick_03.bvh"));
    let denoised = read(&cleaned.join("sub/kick_03.bvh"));
    assert_eq!(denoised.skeleton.len(), original.skeleton.len());
    assert_eq!(
        (denoised.frames(), denoised.fps),
        (original.frames(), original.fps)
    );
    // Close to the take it cleans (the fixture is clean mocap): the hips and
    // the feet within a few centimetres on average.
    for joint in ["Hips", "LeftFoot", "RightFoot"] {
        let j = original.skeleton.index_of(joint).unwrap();
        let mean = (0..original.frames())
            .map(|f| {
                original.global_pose(f).positions[j].distance(denoised.global_pose(f).positions[j])
            })
            .sum::<f32>()
            / original.frames() as f32;
        assert!(mean < 0.05, "{joint} moved {mean} m on average");
    }
    // A second run resumes: written takes are skipped, the input untouched.
    let before = std::fs::read(cleaned.join("walk_01.bvh")).unwrap();
    let out = batch(&[]);
    assert!(text(&out).contains("0 done, 5 skipped"), "{}", text(&out));
    assert_eq!(std::fs::read(cleaned.join("walk_01.bvh")).unwrap(), before);
    assert!(lib.join("walk_01.bvh").exists() && !lib.join("phasemp-batch.json").exists());
}

/// `phasemp batch inbetween` keeps each take's own keys (its `.keys` file)
/// exactly, and a take with neither a key file nor `--every` fails with why.
#[test]
fn batch_inbetween_keeps_each_take_s_own_keys() {
    let root = scratch("keys");
    let lib = root.join("takes");
    std::fs::create_dir_all(&lib).unwrap();
    let sample = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../samples/bandai/dataset-1_walk_proud_001.bvh.gz");
    std::fs::copy(&sample, lib.join("walk.bvh.gz")).unwrap();
    std::fs::copy(&sample, lib.join("unkeyed.bvh.gz")).unwrap();
    let keys = [0usize, 17, 45, 70];
    std::fs::write(lib.join("walk.keys"), "# blocking\n0, 17 45\n70\n").unwrap();
    let out_dir = root.join("filled");
    let out = phasemp(
        &[
            "batch",
            "inbetween",
            lib.to_str().unwrap(),
            out_dir.to_str().unwrap(),
            "--iterations",
            "2",
        ],
        &root.join("cache"),
    );
    assert!(!out.status.success(), "{}", text(&out));
    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("phasemp-batch.json")).unwrap())
            .unwrap();
    let line = |take: &str| {
        r["results"]
            .as_array()
            .unwrap()
            .iter()
            .find(|t| t["take"] == take)
            .unwrap()
            .clone()
    };
    assert_eq!(line("walk.bvh.gz")["status"], "done", "{r}");
    let unkeyed = line("unkeyed.bvh.gz");
    assert_eq!(unkeyed["status"], "failed");
    let why = unkeyed["error"].as_str().unwrap();
    assert!(
        why.contains("unkeyed.keys") && why.contains("--every"),
        "{why}"
    );

    let read = |p: &Path| bvh::read_file(p, &ReadOptions { scale: 0.01 }).unwrap();
    let original = read(&lib.join("walk.bvh.gz"));
    let filled = read(&out_dir.join("walk.bvh.gz"));
    assert_eq!(filled.frames(), original.frames());
    // On the take's own skeleton: Bandai's root bone above the hips is kept.
    let names = |m: &phasemp_motion::Motion| {
        m.skeleton
            .joints
            .iter()
            .map(|j| j.name.clone())
            .collect::<Vec<_>>()
    };
    assert_eq!(names(&filled), names(&original));
    let gap = |f: usize| {
        let (a, b) = (original.global_pose(f), filled.global_pose(f));
        a.positions
            .iter()
            .zip(&b.positions)
            .map(|(p, q)| p.distance(*q))
            .fold(0.0f32, f32::max)
    };
    for &k in &keys {
        assert!(gap(k) < 2e-3, "key {k} moved {} m", gap(k));
    }
    // Between the keys the prior fills the motion: it is not the input's.
    assert!(
        gap(30) > 2e-3,
        "frame 30 is the input's: the keys file was not read"
    );
    // ... and it stays near the capture it replaces (keys up to 28 frames apart;
    // val's MPJPE at K = 30 is about 6 cm): a unit slip or a misplaced root is
    // metres off.
    let mean: f32 = (0..=70)
        .map(|f| {
            let (a, b) = (original.global_pose(f), filled.global_pose(f));
            a.positions
                .iter()
                .zip(&b.positions)
                .map(|(p, q)| p.distance(*q))
                .sum::<f32>()
                / a.positions.len() as f32
        })
        .sum::<f32>()
        / 71.0;
    assert!(
        mean < 0.1,
        "frames 0–70 are {mean} m from the capture on average"
    );
}
