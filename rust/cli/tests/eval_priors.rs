//! `phasemp eval --prior DIR / --nophase-prior DIR`: the learned methods run
//! with a trained prior folder in place of the embedded one (tuning a new
//! prior on val before shipping it), and a folder of the wrong kind is refused.

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;
use common::text;

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

fn eval(extra: &[&str]) -> Output {
    let samples = repo("samples/bandai");
    let mut args = vec![
        "eval",
        "denoise",
        "--data",
        samples.to_str().unwrap(),
        "--list",
        "list.txt",
        "--variant",
        "jitter",
    ];
    args.extend_from_slice(&["--limit", "1", "--no-cache"]);
    args.extend_from_slice(extra);
    common::phasemp(&args, None)
}

#[test]
fn a_prior_folder_of_the_wrong_kind_is_refused() {
    let nophase = repo("rust/prior/model/nophase");
    let run = eval(&["--method", "phasemp", "--prior", nophase.to_str().unwrap()]);
    assert!(!run.status.success());
    assert!(
        text(&run).contains("holds a no-phase prior"),
        "{}",
        text(&run)
    );
    let missing = repo("rust/prior/model/none-here");
    let run = eval(&[
        "--method",
        "nophase",
        "--nophase-prior",
        missing.to_str().unwrap(),
    ]);
    assert!(!run.status.success());
    assert!(
        text(&run).contains("loading the prior from"),
        "{}",
        text(&run)
    );
}

#[test]
fn a_prior_folder_replaces_the_embedded_prior() {
    let nophase = repo("rust/prior/model/nophase");
    let run = eval(&[
        "--method",
        "nophase",
        "--nophase-prior",
        nophase.to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", text(&run));
    assert!(text(&run).contains("nophase"), "{}", text(&run));
}
