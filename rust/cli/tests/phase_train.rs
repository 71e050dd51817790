//! `phasemp phase` and `phasemp train pae`, run as a user runs them.

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;
use common::text;

use phasemp_motion::bvh::{self, ReadOptions, WriteOptions};

fn samples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../samples/bandai")
}

/// A fresh scratch folder for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("phasemp-cli-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn phasemp(args: &[&str], cache: &Path) -> Output {
    // Keep the clip cache of training runs out of the user's cache.
    common::phasemp(args, Some(cache))
}

/// Each of `shift`, `frequency`, `amplitude`, `offset` as `[frames][channels]`.
fn param(json: &serde_json::Value, name: &str) -> Vec<Vec<f64>> {
    json[name]
        .as_array()
        .unwrap_or_else(|| panic!("no '{name}' array"))
        .iter()
        .map(|row| {
            row.as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().expect("a number"))
                .collect()
        })
        .collect()
}

fn check_phase_json(path: &Path, frames: usize, smoothed: bool) {
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    assert_eq!(json["frames"], frames);
    assert_eq!(json["channels"], 8);
    assert_eq!(json["fps"], 30.0);
    assert_eq!(json["smoothed"], smoothed);
    for name in ["shift", "frequency", "amplitude", "offset"] {
        let rows = param(&json, name);
        assert_eq!(rows.len(), frames, "{name}");
        assert!(
            rows.iter()
                .all(|r| r.len() == 8 && r.iter().all(|v| v.is_finite())),
            "{name}"
        );
    }
    assert!(param(&json, "frequency")
        .iter()
        .flatten()
        .all(|f| *f >= 0.0));
    assert!(param(&json, "amplitude")
        .iter()
        .flatten()
        .all(|a| *a >= 0.0));
    assert!(param(&json, "shift")
        .iter()
        .flatten()
        .all(|s| (0.0..1.0).contains(s)));
}

#[test]
fn phase_of_a_sample_clip_as_json_and_png() {
    let dir = scratch("phase");
    let clip = samples().join("dataset-1_walk_proud_001.bvh.gz");
    let frames = bvh::read_file(&clip, &ReadOptions { scale: 0.01 })
        .unwrap()
        .frames();
    let (json, png) = (dir.join("walk.json"), dir.join("walk.png"));
    let out = phasemp(
        &[
            "phase",
            clip.to_str().unwrap(),
            "--json",
            json.to_str().unwrap(),
            "--plot",
            png.to_str().unwrap(),
        ],
        &dir,
    );
    assert!(out.status.success(), "{}", text(&out));
    assert!(
        text(&out).contains(&format!("{frames} frames at 30 fps, 8 phase channels")),
        "{}",
        text(&out)
    );
    check_phase_json(&json, frames, false);
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));

    // A walk has a gait: the mean frequency of some channel is about that of
    // the steps (0.5–3 Hz), not zero.
    let json_v: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let f = param(&json_v, "frequency");
    let mean = |c: usize| f.iter().map(|r| r[c]).sum::<f64>() / f.len() as f64;
    assert!(
        (0..8).any(|c| (0.5..3.0).contains(&mean(c))),
        "{:?}",
        (0..8).map(mean).collect::<Vec<_>>()
    );

    let smoothed = dir.join("walk-smooth.json");
    let out = phasemp(
        &[
            "phase",
            clip.to_str().unwrap(),
            "--smooth",
            "--json",
            smoothed.to_str().unwrap(),
        ],
        &dir,
    );
    assert!(out.status.success(), "{}", text(&out));
    check_phase_json(&smoothed, frames, true);
}

#[test]
fn a_clip_shorter_than_one_window_fails_naming_the_minimum() {
    let dir = scratch("short");
    let raw = bvh::read_file(
        &samples().join("dataset-1_run_proud_001.bvh.gz"),
        &ReadOptions { scale: 1.0 },
    )
    .unwrap();
    let short = dir.join("short.bvh");
    bvh::write_file(
        &short,
        &raw.slice(0, 10).unwrap(),
        &WriteOptions {
            scale: 1.0,
            ..WriteOptions::default()
        },
    )
    .unwrap();
    let out = phasemp(&["phase", short.to_str().unwrap()], &dir);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("10 frames at 30 fps") && err.contains("needs at least 61"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn phase_of_a_missing_file_or_model_fails_cleanly() {
    let dir = scratch("missing");
    let out = phasemp(&["phase", dir.join("nope.bvh").to_str().unwrap()], &dir);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    assert!(String::from_utf8_lossy(&out.stderr).contains("nope.bvh"));
    let clip = samples().join("dataset-1_walk_proud_001.bvh.gz");
    let out = phasemp(
        &[
            "phase",
            clip.to_str().unwrap(),
            "--model",
            dir.to_str().unwrap(),
        ],
        &dir,
    );
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("loading the PAE model"),
        "{}",
        text(&out)
    );
}

#[test]
fn train_pae_help_lists_the_options_and_defaults() {
    let dir = scratch("help");
    let out = phasemp(&["train", "pae", "--help"], &dir);
    assert!(out.status.success(), "{}", text(&out));
    let help = String::from_utf8_lossy(&out.stdout);
    for flag in [
        "--data",
        "--out",
        "--epochs",
        "--windows",
        "--batch",
        "--lr",
        "--seed",
        "--val-stride",
        "--resume",
        "--max-epochs",
        "--limit-clips",
        "--train-group",
        "--val-group",
    ] {
        assert!(help.contains(flag), "{flag} missing from\n{help}");
    }
    assert!(
        help.contains("[default: 12288]") && help.contains("[default: 40]"),
        "{help}"
    );
    let out = phasemp(&["train", "--help"], &dir);
    assert!(out.status.success() && String::from_utf8_lossy(&out.stdout).contains("pae"));
    let out = phasemp(&["train", "pae", "--train-group", "C"], &dir);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown group 'C'"));
}

#[test]
fn train_pae_on_two_sample_clips_stops_resumes_and_writes_a_usable_model() {
    let dir = scratch("train");
    let data = dir.join("data");
    std::fs::create_dir_all(&data).unwrap();
    let walk = samples().join("dataset-1_walk_proud_001.bvh.gz");
    let run = samples().join("dataset-1_run_proud_001.bvh.gz");
    // Absolute paths in the lists: the clips stay where they are.
    std::fs::write(
        data.join("train.txt"),
        format!("{}\n{}\n", run.display(), walk.display()),
    )
    .unwrap();
    std::fs::write(data.join("val.txt"), format!("{}\n", walk.display())).unwrap();
    let out_dir = dir.join("run");
    let (data_s, out_s) = (data.to_str().unwrap(), out_dir.to_str().unwrap());
    let args = [
        "train",
        "pae",
        "--data",
        data_s,
        "--out",
        out_s,
        "--epochs",
        "2",
        "--windows",
        "64",
        "--batch",
        "32",
        "--limit-clips",
        "1",
        "--train-group",
        "A",
    ];

    // One epoch of two, then the rest with --resume.
    let first = phasemp(&[&args[..], &["--max-epochs", "1"]].concat(), &dir);
    assert!(first.status.success(), "{}", text(&first));
    let log = text(&first);
    assert!(
        log.contains("data: 1 train clips (141 frames, 0 too short), 1 val clips (331 frames)"),
        "{log}"
    );
    assert!(
        log.contains("epoch 0 train ") && log.contains("stopped after 1 of 2 epochs"),
        "{log}"
    );
    assert!(!out_dir.join("model_card.json").exists());

    let second = phasemp(&[&args[..], &["--resume"]].concat(), &dir);
    assert!(second.status.success(), "{}", text(&second));
    let log = text(&second);
    assert!(
        log.contains("start at epoch 1/2 (2 steps each), resumed")
            && log.contains("epoch 1 train "),
        "{log}"
    );

    let card = phasemp_pae::ModelCard::read(&out_dir.join("model_card.json")).unwrap();
    assert_eq!(card.command, format!("phasemp {} --resume", args.join(" ")));
    assert_eq!(
        (
            card.config.epochs,
            card.config.windows_per_epoch,
            card.config.batch_size
        ),
        (2, 64, 32)
    );
    assert_eq!(card.history.len(), 2);
    assert_eq!(
        (
            card.data.train_clips,
            card.data.val_clips,
            card.data.val_frames
        ),
        (1, 1, 331)
    );
    assert_eq!(card.data.train_group.as_deref(), Some("A"));
    assert_eq!(
        (card.data.val_group, card.data.limit_clips),
        (None, Some(1))
    );
    assert_eq!(card.validation.all_frames.windows, 331);
    assert!(card.validation.mean.is_finite() && card.validation.all_frames.mean.is_finite());

    // The best weights give a phase.
    let json = dir.join("phase.json");
    let best = out_dir.join("best");
    let out = phasemp(
        &[
            "phase",
            walk.to_str().unwrap(),
            "--model",
            best.to_str().unwrap(),
            "--json",
            json.to_str().unwrap(),
        ],
        &dir,
    );
    assert!(out.status.success(), "{}", text(&out));
    check_phase_json(&json, 331, false);
}
