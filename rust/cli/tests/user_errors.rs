//! Errors a user meets first: each said once, and before any work is done.

use std::path::Path;
use std::time::Instant;

mod common;
use common::{phasemp, text};

fn sample() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../samples/bandai/dataset-1_walk_proud_001.bvh.gz")
        .to_string_lossy()
        .into_owned()
}

#[test]
fn an_os_error_is_printed_once() {
    let out = phasemp(&["info", "no/such/clip.bvh"], None);
    assert!(!out.status.success());
    let t = text(&out);
    assert_eq!(t.matches("os error 2").count(), 1, "{t}");
    assert!(t.contains("no/such/clip.bvh"), "{t}");
}

#[test]
fn a_missing_output_folder_is_found_before_the_fit() {
    for task in ["denoise", "inbetween"] {
        let started = Instant::now();
        let mut args = vec![task, sample_static(), "-o", "missing/dir/out.bvh"];
        if task == "inbetween" {
            args.extend(["--every", "30"]);
        }
        let out = phasemp(&args, None);
        assert!(!out.status.success());
        let t = text(&out);
        assert!(
            t.contains("missing/dir") && t.contains("does not exist"),
            "{t}"
        );
        // Nothing was fitted: no per-clip energies were printed.
        assert!(!t.contains("energy"), "{t}");
        eprintln!(
            "{task}: refused in {:.2} s",
            started.elapsed().as_secs_f64()
        );
    }
}

fn sample_static() -> &'static str {
    Box::leak(sample().into_boxed_str())
}

#[test]
fn a_batch_output_inside_its_input_is_refused_and_nothing_is_made() {
    let root = Path::new(env!("CARGO_TARGET_TMPDIR")).join("phasemp-batch-inside");
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).unwrap();
    std::fs::copy(sample(), root.join("walk.bvh.gz")).unwrap();
    let out_dir = root.join("cleaned/new");
    let out = phasemp(
        &[
            "batch",
            "convert",
            root.to_str().unwrap(),
            out_dir.to_str().unwrap(),
        ],
        None,
    );
    assert!(!out.status.success());
    assert!(
        text(&out).contains("outside the input folder"),
        "{}",
        text(&out)
    );
    assert!(
        !root.join("cleaned").exists(),
        "a folder was made inside the input"
    );
}
