//! The ASF/AMC reader against a BVH conversion of the same CMU take
//! (`../shared/data/foreign/cmu_01.asf`, `cmu_01_01.amc.gz` and the repository's
//! copy of `cmu_01_01.bvh`), and its errors on malformed files.
//!
//! The BVH has one more frame than the AMC (its first is an extra rest pose),
//! so AMC frame `f` is BVH frame `f + 1`. The conversion keeps the ASF's
//! length unit. It sets the neck's and the clavicles' offsets and those of
//! the hand's children to zero, so positions are compared on the hips, legs
//! and spine, and rotations on every joint.

use std::path::{Path, PathBuf};

use phasemp_motion::asf;
use phasemp_motion::bvh::{self, ReadOptions};
use phasemp_motion::formats;
use phasemp_motion::retarget::{self, canonical, Preset};
use phasemp_motion::MotionError;

fn crate_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `../shared/data/foreign` beside the project root, if present.
fn foreign() -> Option<PathBuf> {
    let root = crate_dir().join("../..");
    [
        root.join("../shared/data/foreign"),
        root.join("shared/data/foreign"),
    ]
    .into_iter()
    .find(|p| p.join("cmu_01.asf").is_file() && p.join("cmu_01_01.amc.gz").is_file())
}

fn bvh_fixture() -> PathBuf {
    crate_dir().join("tests/fixtures/cmu_01_01.bvh")
}

/// (ASF bone, BVH joint) pairs of CMU subject 01.
const NAMES: [(&str, &str); 31] = [
    ("root", "Hips"),
    ("lhipjoint", "LHipJoint"),
    ("lfemur", "LeftUpLeg"),
    ("ltibia", "LeftLeg"),
    ("lfoot", "LeftFoot"),
    ("ltoes", "LeftToeBase"),
    ("rhipjoint", "RHipJoint"),
    ("rfemur", "RightUpLeg"),
    ("rtibia", "RightLeg"),
    ("rfoot", "RightFoot"),
    ("rtoes", "RightToeBase"),
    ("lowerback", "LowerBack"),
    ("upperback", "Spine"),
    ("thorax", "Spine1"),
    ("lowerneck", "Neck"),
    ("upperneck", "Neck1"),
    ("head", "Head"),
    ("lclavicle", "LeftShoulder"),
    ("lhumerus", "LeftArm"),
    ("lradius", "LeftForeArm"),
    ("lwrist", "LeftHand"),
    ("lhand", "LeftFingerBase"),
    ("lfingers", "LFingers"),
    ("lthumb", "LThumb"),
    ("rclavicle", "RightShoulder"),
    ("rhumerus", "RightArm"),
    ("rradius", "RightForeArm"),
    ("rwrist", "RightHand"),
    ("rhand", "RightFingerBase"),
    ("rfingers", "RFingers"),
    ("rthumb", "RThumb"),
];

/// Joints whose global positions the conversion leaves where the ASF puts them.
const SAME_POSITION: [&str; 14] = [
    "root",
    "lhipjoint",
    "lfemur",
    "ltibia",
    "lfoot",
    "ltoes",
    "rhipjoint",
    "rfemur",
    "rtibia",
    "rfoot",
    "rtoes",
    "lowerback",
    "upperback",
    "thorax",
];

#[test]
fn amc_agrees_with_the_bvh_conversion() {
    let Some(dir) = foreign() else {
        eprintln!("skipped: no cmu_01.asf / cmu_01_01.amc.gz in ../shared/data/foreign");
        return;
    };
    let raw = ReadOptions { scale: 1.0 };
    let amc_path = dir.join("cmu_01_01.amc.gz");
    let (amc, skel) = asf::read_take(&amc_path, &dir.join("cmu_01.asf"), &raw).unwrap();
    let bvh = bvh::read_file(&bvh_fixture(), &raw).unwrap();
    assert_eq!(amc.frames(), 2751);
    assert_eq!(bvh.frames(), 2752);
    assert_eq!(amc.fps, 120.0);
    assert_eq!(amc.joints(), 31);
    assert!((skel.metres_per_unit() - Preset::Cmu.default_scale()).abs() < 1e-9);

    let pairs: Vec<(usize, usize)> = NAMES
        .iter()
        .map(|(a, b)| {
            (
                amc.skeleton.index_of(a).unwrap(),
                bvh.skeleton.index_of(b).unwrap(),
            )
        })
        .collect();
    let mut worst_rot = (0.0f64, 0usize, "");
    let mut worst_pos = (0.0f64, 0usize, "");
    for f in 0..amc.frames() {
        let ga = amc.global_pose(f).positions;
        let gb = bvh.global_pose(f + 1).positions;
        for (k, &(ia, ib)) in pairs.iter().enumerate() {
            let qa = amc.rotation(f, ia).as_dquat();
            let qb = bvh.rotation(f + 1, ib).as_dquat();
            let deg = (2.0 * qa.dot(qb).abs().min(1.0).acos()).to_degrees();
            if deg > worst_rot.0 {
                worst_rot = (deg, f, NAMES[k].0);
            }
            if SAME_POSITION.contains(&NAMES[k].0) {
                let d = f64::from((ga[ia] - gb[ib]).length());
                if d > worst_pos.0 {
                    worst_pos = (d, f, NAMES[k].0);
                }
            }
        }
    }
    let unit_mm = f64::from(Preset::Cmu.default_scale()) * 1000.0;
    println!(
        "largest local rotation difference: {:.5}° (frame {}, {}); largest position difference (hips, legs, spine): {:.6} units = {:.4} mm (frame {}, {})",
        worst_rot.0,
        worst_rot.1 + 1,
        worst_rot.2,
        worst_pos.0,
        worst_pos.0 * unit_mm,
        worst_pos.1 + 1,
        worst_pos.2
    );
    assert!(worst_rot.0 < 0.1, "{worst_rot:?}");
    // The BVH prints offsets to 5 decimals and positions to 4.
    assert!(worst_pos.0 < 1e-3, "{worst_pos:?}");
}

#[test]
fn an_amc_take_reads_everywhere_a_bvh_does() {
    let Some(dir) = foreign() else {
        eprintln!("skipped: no ASF/AMC fixture in ../shared/data/foreign");
        return;
    };
    let amc_path = dir.join("cmu_01_01.amc.gz");
    // The CMU layout: cmu_01.asf beside cmu_01_01.amc.gz.
    assert_eq!(
        asf::skeleton_beside(&amc_path).unwrap(),
        dir.join("cmu_01.asf")
    );
    let m = bvh::read_file(&amc_path, &ReadOptions { scale: 1.0 }).unwrap();
    assert_eq!(m.frames(), 2751);
    let r = formats::read(&amc_path, None, &ReadOptions { scale: 1.0 }).unwrap();
    assert_eq!(r.unit, Some(0.0254 / 0.45));
    // The CMU preset maps the ASF bones, and the take retargets.
    assert_eq!(Preset::detect(&m.skeleton), Some(Preset::Cmu));
    let map = Preset::Cmu.bone_map_for(&m.skeleton);
    assert_eq!(map.source_of("Hips"), Some("root"));
    assert_eq!(map.source_of("Toes_L"), Some("ltoes"));
    assert_eq!(map.source_of("Hand_R"), Some("rwrist"));
    let (metres, preset) = formats::read_in_metres(&amc_path, None, None).unwrap();
    assert_eq!(preset, Some(Preset::Cmu));
    let on_canonical = retarget::retarget(&metres, &map, canonical::skeleton()).unwrap();
    assert_eq!(on_canonical.frames(), 2751);
    // The same take from its BVH conversion lands on the same canonical poses
    // (the neck and shoulders sit a little differently).
    let (b, bp) = formats::read_in_metres(&bvh_fixture(), None, None).unwrap();
    let b = retarget::retarget(
        &b,
        &bp.unwrap().bone_map_for(&b.skeleton),
        canonical::skeleton(),
    )
    .unwrap();
    let hips = canonical::skeleton().index_of("Hips").unwrap();
    let d = (on_canonical.global_pose(100).positions[hips] - b.global_pose(101).positions[hips])
        .length();
    assert!(d < 1e-3, "hips {d} m apart");
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("phasemp-asf-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const SMALL_ASF: &str = ":units\n  length 1\n  angle deg\n:root\n  order TX TY TZ RX RY RZ\n  axis XYZ\n  position 0 0 0\n  orientation 0 0 0\n:bonedata\n  begin\n    name lfemur\n    direction 0 -1 0\n    length 10\n    axis 0 0 0 XYZ\n    dof rx\n  end\n:hierarchy\n  begin\n    root lfemur\n  end\n";

fn expect_asf_error(e: MotionError, file: &Path, line: usize, says: &str) {
    match &e {
        MotionError::Asf {
            path: Some(p),
            line: l,
            message,
        } => {
            assert_eq!(p, file, "{e}");
            assert_eq!(*l, line, "{e}");
            assert!(message.contains(says), "{e}");
        }
        other => panic!("expected an ASF error, got {other:?}"),
    }
    let text = e.to_string();
    assert!(
        text.contains(&file.display().to_string()) && text.contains(&format!("line {line}")),
        "{text}"
    );
}

#[test]
fn malformed_asf_and_amc_name_the_file_and_line() {
    let dir = scratch("bad");
    let asf_path = dir.join("01.asf");
    let amc_path = dir.join("01_01.amc");
    let raw = ReadOptions { scale: 1.0 };

    std::fs::write(&asf_path, SMALL_ASF).unwrap();
    std::fs::write(&amc_path, "1\r\nroot 0 0 0 0 0 0\r\nlfemur 12 7\r\n").unwrap();
    let e = bvh::read_file(&amc_path, &raw).unwrap_err();
    expect_asf_error(e, &amc_path, 3, "1 degrees of freedom");

    std::fs::write(&amc_path, "1\nroot 0 0 0 0 0 0\nlfemur 12\n").unwrap();
    let ok = bvh::read_file(&amc_path, &raw).unwrap();
    assert_eq!(ok.frames(), 1);

    std::fs::write(&asf_path, SMALL_ASF.replace("length 10", "length ten")).unwrap();
    let e = bvh::read_file(&amc_path, &raw).unwrap_err();
    expect_asf_error(e, &asf_path, 13, "expected a number");

    // Gzip-compressed, and cut short.
    let gz = dir.join("01_02.amc.gz");
    {
        use std::io::Write;
        let mut enc = flate2::write::GzEncoder::new(
            std::fs::File::create(&gz).unwrap(),
            flate2::Compression::default(),
        );
        enc.write_all(b"1\nroot 0 0 0 0 0 0\nlfemur 12\n2\nlfemur 1e999\n")
            .unwrap();
        enc.finish().unwrap();
    }
    std::fs::write(&asf_path, SMALL_ASF).unwrap();
    let e = formats::read(&gz, None, &raw).unwrap_err();
    expect_asf_error(e, &gz, 5, "expected a number");

    // No skeleton beside the take: the error says how to name one.
    let lonely = scratch("lonely");
    let take = lonely.join("05_01.amc");
    std::fs::write(&take, "1\n").unwrap();
    let e = bvh::read_file(&take, &raw).unwrap_err().to_string();
    assert!(e.contains("05.asf") && e.contains("--skeleton"), "{e}");
    // …and with one named, it reads.
    let m = formats::read(&take, Some(&asf_path), &raw).unwrap();
    assert_eq!(m.motion.frames(), 1);
    assert_eq!(m.skeleton.as_deref(), Some(asf_path.as_path()));
}
