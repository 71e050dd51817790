//! Retargeting on real clips: Bandai → canonical keeps every global joint
//! position; CMU and LAFAN1 are detected and land on the floor.
//!
//! The clips are read from the shared data folder (`../../shared/data` relative
//! to this crate, see `shared/data/README.md`); a test whose file is absent says
//! so and passes. CMU 01_01 is read from `tests/fixtures/` when it is there.

use std::path::{Path, PathBuf};

use phasemp_motion::bvh::{self, ReadOptions};
use phasemp_motion::dataset::fold_root_into_child;
use phasemp_motion::retarget::{canonical, from_canonical, to_canonical, Preset, RetargetPlan};
use phasemp_motion::Motion;

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data")
}

fn read(path: &Path, scale: f32) -> Option<Motion> {
    if !path.exists() {
        eprintln!("SKIPPED: {} is not there", path.display());
        return None;
    }
    Some(bvh::read_file(path, &ReadOptions { scale }).expect("the clip reads"))
}

fn bandai(name: &str) -> Option<Motion> {
    read(
        &data_dir().join("bandai").join(name),
        Preset::Bandai.default_scale(),
    )
}

fn cmu() -> Option<Motion> {
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/cmu_01_01.bvh");
    let path = if fixture.exists() {
        fixture
    } else {
        data_dir().join("foreign/cmu_01_01.bvh")
    };
    read(&path, Preset::Cmu.default_scale())
}

/// Largest distance (metres) between each canonical joint and the source joint
/// of the same name, over every frame.
fn max_position_error(source: &Motion, canon: &Motion) -> f32 {
    assert_eq!(source.frames(), canon.frames());
    let idx: Vec<usize> = canonical::JOINT_NAMES
        .iter()
        .map(|n| source.skeleton.index_of(n).unwrap())
        .collect();
    let mut worst = 0.0f32;
    for f in 0..source.frames() {
        let ps = source.global_pose(f).positions;
        let pc = canon.global_pose(f).positions;
        for (j, &s) in idx.iter().enumerate() {
            worst = worst.max(ps[s].distance(pc[j]));
        }
    }
    worst
}

#[test]
fn bandai_to_canonical_keeps_global_positions() {
    for name in [
        "dataset-1/dataset-1_dance-short_normal_001.bvh.gz",
        "dataset-2/dataset-2_run_normal_001.bvh.gz",
    ] {
        let Some(m) = bandai(name) else { continue };
        assert_eq!(Preset::detect(&m.skeleton), Some(Preset::Bandai));
        let c = to_canonical(&m).unwrap();
        assert!(std::sync::Arc::ptr_eq(&c.skeleton, &canonical::skeleton()));
        assert_eq!(c.fps, m.fps);
        let err = max_position_error(&m, &c);
        eprintln!(
            "{name}: {} frames, max position error {:.3e} m",
            m.frames(),
            err
        );
        assert!(err <= 1e-3, "{name}: max error {err} m");

        // The same with joint_Root folded into Hips (as the data set loader does).
        let folded = fold_root_into_child(&m).unwrap();
        assert_eq!(folded.skeleton.joints[0].name, "Hips");
        let c2 = to_canonical(&folded).unwrap();
        let err2 = max_position_error(&folded, &c2);
        assert!(err2 <= 1e-3, "{name} (folded root): max error {err2} m");
    }
}

/// Height statistics of a canonical clip.
struct Legs {
    ordered: f32,
    min_ankle: f32,
    min_toe: f32,
}

/// [`Legs`] of a canonical clip (`preset` None) or of a source clip, whose joints
/// are found through `preset`'s map.
fn legs(c: &Motion, preset: Option<Preset>) -> Legs {
    let s = &c.skeleton;
    let map = preset.map(|p| p.bone_map_for(s));
    let ix = |n: &str| {
        let name = match &map {
            Some(m) => m.source_of(n).unwrap(),
            None => n,
        };
        s.index_of(name).unwrap()
    };
    let (hips, head) = (ix("Hips"), ix("Head"));
    let mut ordered = 0;
    let (mut min_ankle, mut min_toe) = (f32::MAX, f32::MAX);
    for f in 0..c.frames() {
        let p = c.global_pose(f).positions;
        let mut ok = p[head].y > p[hips].y;
        for side in ["L", "R"] {
            let (knee, ankle, toe) = (
                p[ix(&format!("LowerLeg_{side}"))].y,
                p[ix(&format!("Foot_{side}"))].y,
                p[ix(&format!("Toes_{side}"))].y,
            );
            ok &= ankle < knee && knee < p[hips].y;
            min_ankle = min_ankle.min(ankle);
            min_toe = min_toe.min(toe);
        }
        ordered += ok as usize;
    }
    Legs {
        ordered: ordered as f32 / c.frames() as f32,
        min_ankle,
        min_toe,
    }
}

#[test]
fn cmu_is_detected_and_lands_on_the_floor() {
    let Some(m) = cmu() else { return };
    assert_eq!(m.joints(), 31);
    assert_eq!(Preset::detect(&m.skeleton), Some(Preset::Cmu));
    let c = to_canonical(&m).unwrap();
    assert_eq!(c.frames(), m.frames());
    let l = legs(&c, None);
    let src = legs(&m, Some(Preset::Cmu));
    eprintln!(
        "CMU 01_01: ordered {:.3}, min ankle {:.3} m, min toe {:.3} m; → canonical: ordered {:.3}, min ankle {:.3} m, min toe {:.3} m",
        src.ordered, src.min_ankle, src.min_toe, l.ordered, l.min_ankle, l.min_toe
    );
    // Head above hips above knees above ankles in (nearly) every frame.
    assert!(
        l.ordered > 0.95,
        "legs ordered in only {:.1} % of frames",
        100.0 * l.ordered
    );
    assert_plausible_feet(&l, &src);
}

#[test]
fn cmu_round_trip_puts_the_hips_back_where_they_were() {
    // Onto the canonical skeleton the root is scaled by the legs' ratio; on the
    // way back (a rig with its own names) it must be scaled by the inverse, or
    // a fitted take lands with canonical-sized steps on the user's rig.
    let Some(m) = cmu() else { return };
    let m = m.slice(0, 240).unwrap();
    let map = Preset::Cmu.bone_map_for(&m.skeleton);
    let forward = RetargetPlan::new(m.skeleton.clone(), &map, canonical::skeleton()).unwrap();
    let back =
        RetargetPlan::new(canonical::skeleton(), &map.inverse(), m.skeleton.clone()).unwrap();
    assert!(
        (forward.scale() * back.scale() - 1.0).abs() < 1e-3,
        "forward {} · back {}",
        forward.scale(),
        back.scale()
    );
    assert!(
        (forward.scale() - 1.0).abs() > 0.02,
        "CMU legs differ from canonical ones"
    );
    let again = from_canonical(&to_canonical(&m).unwrap(), m.skeleton.clone()).unwrap();
    let hips = m.skeleton.index_of("Hips").unwrap();
    let worst = (0..m.frames())
        .map(|f| m.global_pose(f).positions[hips].distance(again.global_pose(f).positions[hips]))
        .fold(0.0f32, f32::max);
    assert!(worst < 0.005, "hips {worst} m away after the round trip");
}

#[test]
fn lafan1_is_detected_and_lands_on_the_floor() {
    // The LAFAN1 clip stays in the shared folder: its licence forbids copies.
    let Some(m) = read(
        &data_dir().join("foreign/lafan1_format_example.bvh"),
        Preset::Lafan1.default_scale(),
    ) else {
        return;
    };
    assert_eq!(Preset::detect(&m.skeleton), Some(Preset::Lafan1));
    let c = to_canonical(&m).unwrap();
    let l = legs(&c, None);
    let src = legs(&m, Some(Preset::Lafan1));
    eprintln!(
        "LAFAN1: ordered {:.3}, min ankle {:.3} m, min toe {:.3} m; → canonical: ordered {:.3}, min ankle {:.3} m, min toe {:.3} m",
        src.ordered, src.min_ankle, src.min_toe, l.ordered, l.min_ankle, l.min_toe
    );
    // This clip kneels and crawls: the legs are out of order in a quarter of its
    // frames, in the source as in the result.
    assert!(
        (l.ordered - src.ordered).abs() < 0.03,
        "legs ordered in {:.1} % of frames, the source's in {:.1} %",
        100.0 * l.ordered,
        100.0 * src.ordered
    );
    assert_plausible_feet(&l, &src);
}

/// The lowest ankle and toe are near the floor, and within 3 cm of the source's.
fn assert_plausible_feet(l: &Legs, src: &Legs) {
    assert!(
        l.min_ankle > 0.0 && l.min_ankle < 0.2,
        "min ankle height {}",
        l.min_ankle
    );
    assert!(
        l.min_toe > -0.05 && l.min_toe < 0.2,
        "min toe height {}",
        l.min_toe
    );
    assert!(
        (l.min_ankle - src.min_ankle).abs() < 0.03,
        "min ankle {} vs source {}",
        l.min_ankle,
        src.min_ankle
    );
    assert!(
        (l.min_toe - src.min_toe).abs() < 0.03,
        "min toe {} vs source {}",
        l.min_toe,
        src.min_toe
    );
}
