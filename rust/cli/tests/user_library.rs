//! A user's library as it comes (issue 27): one CMU subject's folder with its
//! own ASF/AMC takes (`01.asf`, `01_NN.amc[.gz]`, CRLF line ends), five short
//! BVH pieces of one take, and files of formats that are not read. Every take
//! falls in one content group, so `phasemp data` splits take by take; every
//! AMC take is read, val is not empty, and `phasemp eval` runs the variants
//! whose windows fit the short takes and skips the others.
//!
//! The ASF/AMC fixture is read from `../shared/data/foreign` (see
//! `shared/data/README.md`); without it the test says so and passes.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Output;

mod common;
use common::text;

fn foreign() -> Option<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    [
        root.join("../shared/data/foreign"),
        root.join("shared/data/foreign"),
    ]
    .into_iter()
    .find(|p| p.join("cmu_01.asf").is_file() && p.join("cmu_01_01.amc.gz").is_file())
}

fn cmu_bvh() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../motion/tests/fixtures/cmu_01_01.bvh")
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("phasemp-library-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn phasemp(args: &[&str], cache: &Path) -> Output {
    common::phasemp(args, Some(cache))
}

fn gunzip(path: &Path) -> String {
    use std::io::Read;
    let mut s = String::new();
    flate2::read::GzDecoder::new(std::fs::File::open(path).unwrap())
        .read_to_string(&mut s)
        .unwrap();
    s
}

/// Frames `start..start + n` of an AMC text, renumbered from 1, CRLF line ends.
fn amc_piece(text: &str, start: usize, n: usize) -> String {
    let mut header = Vec::new();
    let mut frames: Vec<Vec<&str>> = Vec::new();
    for line in text.lines() {
        let l = line.trim_end_matches('\r');
        if !l.is_empty() && l.bytes().all(|b| b.is_ascii_digit()) {
            frames.push(Vec::new());
        } else if let Some(f) = frames.last_mut() {
            f.push(l);
        } else {
            header.push(l);
        }
    }
    let mut out = header.join("\r\n") + "\r\n";
    for (k, f) in frames[start..start + n].iter().enumerate() {
        out.push_str(&format!("{}\r\n{}\r\n", k + 1, f.join("\r\n")));
    }
    out
}

/// Frames `start..start + n` of the CMU BVH fixture.
fn bvh_piece(text: &str, start: usize, n: usize) -> String {
    let (head, motion) = text.split_once("MOTION").unwrap();
    let lines: Vec<&str> = motion.lines().collect();
    // lines[0] is empty (after MOTION), [1] Frames, [2] Frame Time.
    format!(
        "{head}MOTION\nFrames: {n}\n{}\n{}\n",
        lines[2],
        lines[3 + start..3 + start + n].join("\n")
    )
}

fn list(dir: &Path, name: &str) -> Vec<String> {
    std::fs::read_to_string(dir.join(name))
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(str::to_string)
        .collect()
}

/// `lib/01/`: 01.asf, three 400-frame AMC takes (one gzip), five 400-frame
/// BVH pieces, and a scene, a marker file and a note.
fn library(root: &Path, foreign: &Path) -> PathBuf {
    let lib = root.join("lib");
    let subject = lib.join("01");
    std::fs::create_dir_all(&subject).unwrap();
    std::fs::copy(foreign.join("cmu_01.asf"), subject.join("01.asf")).unwrap();
    let amc = gunzip(&foreign.join("cmu_01_01.amc.gz"));
    std::fs::write(subject.join("01_01.amc"), amc_piece(&amc, 0, 400)).unwrap();
    std::fs::write(subject.join("01_02.amc"), amc_piece(&amc, 800, 400)).unwrap();
    let mut gz = flate2::write::GzEncoder::new(
        std::fs::File::create(subject.join("01_03.amc.gz")).unwrap(),
        flate2::Compression::default(),
    );
    gz.write_all(amc_piece(&amc, 1600, 400).as_bytes()).unwrap();
    gz.finish().unwrap();
    let bvh = std::fs::read_to_string(cmu_bvh()).unwrap();
    for k in 0..5 {
        std::fs::write(
            subject.join(format!("01_{:02}.bvh", 4 + k)),
            bvh_piece(&bvh, 1 + 400 * k, 400),
        )
        .unwrap();
    }
    std::fs::write(subject.join("walk.fbx"), b"Kaydara FBX Binary  \x00").unwrap();
    std::fs::write(subject.join("session.c3d"), b"\x02\x50").unwrap();
    std::fs::write(subject.join("notes.txt"), "subject 01\n").unwrap();
    lib
}

#[test]
fn a_cmu_subject_folder_reads_every_amc_take_fills_val_and_evaluates() {
    let Some(foreign) = foreign() else {
        eprintln!("skipped: no cmu_01.asf / cmu_01_01.amc.gz in ../shared/data/foreign");
        return;
    };
    let root = scratch("cmu");
    let cache = root.join("cache");
    let lib = library(&root, &foreign);
    let lib_s = lib.to_str().unwrap();

    // One take on its own: info finds 01.asf beside it, the CMU preset maps it.
    let out = phasemp(
        &["info", lib.join("01/01_02.amc").to_str().unwrap()],
        &cache,
    );
    assert!(out.status.success(), "{}", text(&out));
    let t = text(&out);
    assert!(t.contains("400 frames at 120 fps"), "{t}");
    assert!(t.contains("bone-map preset: cmu"), "{t}");

    let out = phasemp(&["data", lib_s], &cache);
    let t = text(&out);
    assert!(out.status.success(), "{t}");
    // Every file it does not use is named with the reason.
    assert!(
        t.contains("not used 01/walk.fbx") && t.contains("export BVH"),
        "{t}"
    );
    assert!(t.contains("not used 01/session.c3d"), "{t}");
    assert!(t.contains("not used 01/notes.txt"), "{t}");
    assert!(!t.contains("not used 01/01.asf"), "{t}");
    // One content group: said plainly, and split take by take.
    assert!(t.contains("split take by take"), "{t}");
    assert!(t.contains("one content group (01/01)"), "{t}");
    let (train, val, test) = (
        list(&lib, "train.txt"),
        list(&lib, "val.txt"),
        list(&lib, "test.txt"),
    );
    assert!(!val.is_empty() && !train.is_empty(), "{train:?} {val:?}");
    let mut all: Vec<String> = [train, val.clone(), test].concat();
    all.sort();
    assert_eq!(
        all,
        [
            "01/01_01.amc",
            "01/01_02.amc",
            "01/01_03.amc.gz",
            "01/01_04.bvh",
            "01/01_05.bvh",
            "01/01_06.bvh",
            "01/01_07.bvh",
            "01/01_08.bvh",
        ]
    );
    assert!(t.contains("8 clips usable (5 BVH, 3 AMC)"), "{t}");
    let next = t
        .lines()
        .find(|l| l.starts_with("next: "))
        .expect("a next step");
    assert!(
        next.contains(&format!("phasemp eval keys --data {lib_s}")),
        "{next}"
    );

    // The printed next step runs: the takes are 100 frames at 30 fps, so
    // K = 10, 15, 30 (91-frame windows) run and K = 60, 120 (121) are skipped.
    let json = root.join("eval.json");
    let out = phasemp(
        &[
            "eval",
            "keys",
            "--data",
            lib_s,
            "--method",
            "interp",
            "--json",
            json.to_str().unwrap(),
        ],
        &cache,
    );
    let t = text(&out);
    assert!(out.status.success(), "{t}");
    let skipped: Vec<&str> = t.lines().filter(|l| l.starts_with("skipped")).collect();
    assert_eq!(skipped.len(), 1, "{t}");
    assert!(
        skipped[0].contains("60 (121 frames)") && skipped[0].contains("120 (121 frames)"),
        "{t}"
    );
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let variants: Vec<&str> = results
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["variant"].as_str().unwrap())
        .collect();
    assert_eq!(variants, ["10", "15", "30"], "{results}");
    for r in results.as_array().unwrap() {
        assert!(r["n_windows"].as_u64().unwrap() >= 1, "{r}");
        let gt = r["metrics"]["foot_skating_gt"].as_f64().unwrap();
        assert!(gt.is_finite() && gt >= 0.0, "{r}");
    }
    // Only variants that fit nowhere: a plain error.
    let out = phasemp(
        &[
            "eval",
            "keys",
            "--data",
            lib_s,
            "--method",
            "interp",
            "--variant",
            "120",
        ],
        &cache,
    );
    assert!(!out.status.success());
    assert!(text(&out).contains("no window"), "{}", text(&out));
}
