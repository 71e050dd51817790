//! `--mode fast|quality` and `--model DIR` of the fitting subcommands: the
//! same learned code from the command line, which start won in the JSON, and
//! typed errors for a mode or a model folder that does not exist.

use std::path::{Path, PathBuf};

mod common;
use common::{phasemp, text};

fn sample() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../samples/bandai/dataset-1_walk_proud_001.bvh.gz")
        .to_string_lossy()
        .into_owned()
}

fn folder(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

#[test]
fn fast_and_quality_inbetween_report_their_start() {
    let dir = folder("phasemp-modes");
    for mode in ["fast", "quality"] {
        let out_bvh = dir.join(format!("{mode}.bvh"));
        let out_json = dir.join(format!("{mode}.json"));
        let run = phasemp(
            &[
                "inbetween",
                &sample(),
                "--every",
                "30",
                "--mode",
                mode,
                "--iterations",
                "3",
                "-o",
                out_bvh.to_str().unwrap(),
                "--json",
                out_json.to_str().unwrap(),
            ],
            None,
        );
        assert!(run.status.success(), "{}", text(&run));
        assert!(text(&run).contains(&format!("({mode}:")), "{}", text(&run));
        let v = json(&out_json);
        let candidates = v["candidates"].as_array().unwrap();
        if mode == "fast" {
            assert_eq!(v["start"], "network");
            assert!(candidates.is_empty());
            assert!(v["clips"].as_array().unwrap().is_empty());
        } else {
            assert_eq!(candidates.len(), 2, "{v}");
            let best = candidates
                .iter()
                .min_by(|a, b| {
                    a["energy"]
                        .as_f64()
                        .unwrap()
                        .total_cmp(&b["energy"].as_f64().unwrap())
                })
                .unwrap();
            assert_eq!(v["start"], best["start"]);
            assert!(!v["clips"].as_array().unwrap().is_empty());
        }
        assert!(out_bvh.is_file());
    }
}

#[test]
fn an_unknown_mode_or_a_missing_model_is_refused_before_the_fit() {
    let dir = folder("phasemp-modes-errors");
    let out_bvh = dir.join("out.bvh");
    let run = phasemp(
        &[
            "denoise",
            &sample(),
            "--mode",
            "best",
            "-o",
            out_bvh.to_str().unwrap(),
        ],
        None,
    );
    assert!(!run.status.success());
    assert!(text(&run).contains("unknown mode 'best'"), "{}", text(&run));
    let run = phasemp(
        &[
            "denoise",
            &sample(),
            "--model",
            dir.join("no-such-network").to_str().unwrap(),
            "-o",
            out_bvh.to_str().unwrap(),
        ],
        None,
    );
    assert!(!run.status.success());
    assert!(
        text(&run).contains("loading the completion network"),
        "{}",
        text(&run)
    );
    assert!(!out_bvh.exists());
}
