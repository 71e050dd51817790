//! BVH round trips (write → read reproduces the motion) for the three file styles
//! the project meets: Bandai Namco (6 channels everywhere, ZXY), LAFAN1 (6 on the
//! root, 3 ZYX elsewhere) and CMU (the same layout, 120 fps), plus CRLF input,
//! `.bvh.gz` files and odd channel layouts.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use phasemp_motion::bvh::{self, ReadOptions, WriteOptions};
use phasemp_motion::skeleton::Channel;
use phasemp_motion::{Joint, Motion, Quat, Skeleton, Vec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use Channel::*;

const BANDAI_CHANNELS: [Channel; 6] = [
    Xposition, Yposition, Zposition, Zrotation, Xrotation, Yrotation,
];
const ROOT_ZYX: [Channel; 6] = [
    Xposition, Yposition, Zposition, Zrotation, Yrotation, Xrotation,
];
const ZYX: [Channel; 3] = [Zrotation, Yrotation, Xrotation];

trait AngleTo {
    fn angle_to(self, other: Quat) -> f32;
}

impl AngleTo for Quat {
    fn angle_to(self, other: Quat) -> f32 {
        rotation_angle(self, other)
    }
}

fn crate_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The shared data folder (`../shared/data` beside the project root), if present.
fn shared_data() -> Option<PathBuf> {
    let root = crate_dir().join("../..");
    [root.join("../shared/data"), root.join("shared/data")]
        .into_iter()
        .find(|p| p.is_dir())
}

fn temp_path(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("phasemp-bvh-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// One joint: name, parent name, offset in metres, channels, has an end site.
type JointSpec<'a> = (&'a str, Option<&'a str>, [f32; 3], &'a [Channel], bool);

/// Builds a skeleton from joint specs (parents first).
fn skeleton(spec: &[JointSpec<'_>]) -> Skeleton {
    let mut joints: Vec<Joint> = Vec::new();
    for (name, parent, off, ch, end) in spec {
        let parent = parent.map(|p| {
            joints
                .iter()
                .position(|j| j.name == p)
                .expect("parent first")
        });
        joints.push(Joint {
            name: name.to_string(),
            parent,
            offset: Vec3::from(*off),
            channels: ch.to_vec(),
            end_site: end.then_some(Vec3::new(0.0, 0.07, 0.01)),
        });
    }
    Skeleton::new(joints).unwrap()
}

fn bandai_skeleton() -> Skeleton {
    let c: &[Channel] = &BANDAI_CHANNELS;
    skeleton(&[
        ("joint_Root", None, [0.0, 0.0, 0.0], c, false),
        ("Hips", Some("joint_Root"), [0.0, 0.94, 0.0], c, false),
        ("Spine", Some("Hips"), [0.157, 0.0, 0.0], c, false),
        ("Chest", Some("Spine"), [0.09, -0.004, 0.0], c, false),
        ("Neck", Some("Chest"), [0.164, 0.0, 0.0], c, false),
        ("Head", Some("Neck"), [0.065, 0.0, 0.0], c, true),
        ("Shoulder_L", Some("Chest"), [0.12, 0.03, 0.05], c, false),
        ("UpperArm_L", Some("Shoulder_L"), [0.1, 0.0, 0.0], c, false),
        ("LowerArm_L", Some("UpperArm_L"), [0.27, 0.0, 0.0], c, false),
        ("Hand_L", Some("LowerArm_L"), [0.24, 0.0, 0.0], c, true),
        ("Shoulder_R", Some("Chest"), [0.12, 0.03, -0.05], c, false),
        ("UpperArm_R", Some("Shoulder_R"), [0.1, 0.0, 0.0], c, false),
        ("LowerArm_R", Some("UpperArm_R"), [0.27, 0.0, 0.0], c, false),
        ("Hand_R", Some("LowerArm_R"), [0.24, 0.0, 0.0], c, true),
        ("UpperLeg_L", Some("Hips"), [-0.05, 0.0, 0.09], c, false),
        ("LowerLeg_L", Some("UpperLeg_L"), [0.42, 0.0, 0.0], c, false),
        ("Foot_L", Some("LowerLeg_L"), [0.41, 0.0, 0.0], c, false),
        ("Toes_L", Some("Foot_L"), [0.08, -0.1, 0.0], c, true),
        ("UpperLeg_R", Some("Hips"), [-0.05, 0.0, -0.09], c, false),
        ("LowerLeg_R", Some("UpperLeg_R"), [0.42, 0.0, 0.0], c, false),
        ("Foot_R", Some("LowerLeg_R"), [0.41, 0.0, 0.0], c, false),
        ("Toes_R", Some("Foot_R"), [0.08, -0.1, 0.0], c, true),
    ])
}

fn lafan_skeleton() -> Skeleton {
    let r: &[Channel] = &ROOT_ZYX;
    let c: &[Channel] = &ZYX;
    skeleton(&[
        ("Hips", None, [0.0, 0.9, 0.0], r, false),
        ("LeftUpLeg", Some("Hips"), [0.001, -0.02, 0.1], c, false),
        ("LeftLeg", Some("LeftUpLeg"), [0.435, 0.0, 0.0], c, false),
        ("LeftFoot", Some("LeftLeg"), [0.424, 0.0, 0.0], c, false),
        ("LeftToe", Some("LeftFoot"), [0.173, 0.0, 0.0], c, true),
        ("RightUpLeg", Some("Hips"), [0.001, -0.02, -0.1], c, false),
        ("RightLeg", Some("RightUpLeg"), [0.435, 0.0, 0.0], c, false),
        ("RightFoot", Some("RightLeg"), [0.424, 0.0, 0.0], c, false),
        ("RightToe", Some("RightFoot"), [0.173, 0.0, 0.0], c, true),
        ("Spine", Some("Hips"), [0.069, 0.1, 0.0], c, false),
        ("Spine1", Some("Spine"), [0.102, 0.0, 0.0], c, false),
        ("Spine2", Some("Spine1"), [0.102, 0.0, 0.0], c, false),
        ("Neck", Some("Spine2"), [0.168, 0.0, 0.0], c, false),
        ("Head", Some("Neck"), [0.092, 0.0, 0.0], c, true),
        (
            "LeftShoulder",
            Some("Spine2"),
            [0.091, 0.03, 0.05],
            c,
            false,
        ),
        ("LeftArm", Some("LeftShoulder"), [0.122, 0.0, 0.0], c, false),
        ("LeftForeArm", Some("LeftArm"), [0.283, 0.0, 0.0], c, false),
        ("LeftHand", Some("LeftForeArm"), [0.232, 0.0, 0.0], c, true),
        (
            "RightShoulder",
            Some("Spine2"),
            [0.091, 0.03, -0.05],
            c,
            false,
        ),
        (
            "RightArm",
            Some("RightShoulder"),
            [0.122, 0.0, 0.0],
            c,
            false,
        ),
        (
            "RightForeArm",
            Some("RightArm"),
            [0.283, 0.0, 0.0],
            c,
            false,
        ),
        (
            "RightHand",
            Some("RightForeArm"),
            [0.232, 0.0, 0.0],
            c,
            true,
        ),
    ])
}

fn random_quat(rng: &mut impl Rng) -> Quat {
    let v = Vec3::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
    );
    Quat::from_scaled_axis(v * 3.0)
}

/// A random but smooth-ish motion: joints with all three position channels move,
/// the others stay at their offsets.
fn random_motion(skel: Skeleton, frames: usize, fps: f32, seed: u64) -> Motion {
    random_motion_spin(skel, frames, fps, seed, 0.1)
}

/// As [`random_motion`], each joint turning by up to `spin` × 5 rad per frame.
fn random_motion_spin(skel: Skeleton, frames: usize, fps: f32, seed: u64, spin: f32) -> Motion {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = skel.len();
    let base: Vec<Quat> = (0..n).map(|_| random_quat(&mut rng)).collect();
    let spin: Vec<Quat> = (0..n)
        .map(|_| Quat::from_scaled_axis(random_quat(&mut rng).to_scaled_axis() * spin))
        .collect();
    let mut rotations = Vec::with_capacity(frames * n);
    let mut translations = Vec::with_capacity(frames * n);
    for f in 0..frames {
        for (j, joint) in skel.joints.iter().enumerate() {
            // Each joint keeps turning: angles wrap past ±180° over the clip.
            let mut q = base[j];
            for _ in 0..f {
                q = spin[j] * q;
            }
            rotations.push(q.normalize());
            let moving = joint.channels.iter().filter(|c| !c.is_rotation()).count() == 3;
            translations.push(if moving {
                joint.offset
                    + Vec3::new(
                        rng.random_range(-3.0..3.0),
                        rng.random_range(-0.1..0.1),
                        rng.random_range(-3.0..3.0),
                    )
            } else {
                joint.offset
            });
        }
    }
    Motion::new(Arc::new(skel), fps, translations, rotations).unwrap()
}

/// The angle (radians) of the rotation between `a` and `b`; precise for small
/// angles (unlike `acos` of the dot product in `f32`).
fn rotation_angle(a: Quat, b: Quat) -> f32 {
    let d = a.conjugate() * b;
    2.0 * d.xyz().length().atan2(d.w.abs())
}

/// Asserts that two motions agree: same skeleton (names, parents, channels, end
/// sites), offsets and translations within `tol_t` metres, rotations within 1e-4 rad.
fn assert_same(a: &Motion, b: &Motion, tol_t: f32) {
    assert_eq!(a.joints(), b.joints());
    assert_eq!(a.frames(), b.frames());
    assert!(
        (a.fps - b.fps).abs() <= 1e-6 * a.fps,
        "fps {} vs {}",
        a.fps,
        b.fps
    );
    for (ja, jb) in a.skeleton.joints.iter().zip(&b.skeleton.joints) {
        assert_eq!(ja.name, jb.name);
        assert_eq!(ja.parent, jb.parent, "{}", ja.name);
        assert_eq!(ja.channels, jb.channels, "{}", ja.name);
        assert!(
            (ja.offset - jb.offset).abs().max_element() <= tol_t,
            "{}",
            ja.name
        );
        match (ja.end_site, jb.end_site) {
            (None, None) => {}
            (Some(x), Some(y)) => assert!((x - y).abs().max_element() <= tol_t, "{}", ja.name),
            other => panic!("end site of {} differs: {other:?}", ja.name),
        }
    }
    let n = a.joints();
    let mut worst_r = 0.0f32;
    for (i, (qa, qb)) in a.rotations.iter().zip(&b.rotations).enumerate() {
        let e = rotation_angle(*qa, *qb);
        worst_r = worst_r.max(e);
        assert!(
            e < 1e-4,
            "frame {} joint {}: rotations differ by {e} rad",
            i / n,
            i % n
        );
    }
    for (i, (ta, tb)) in a.translations.iter().zip(&b.translations).enumerate() {
        let e = (*ta - *tb).abs().max_element();
        assert!(
            e <= tol_t,
            "frame {} joint {}: translations differ by {e} m",
            i / n,
            i % n
        );
    }
    eprintln!("worst rotation difference {worst_r:.2e} rad");
}

fn round_trip(m: &Motion) -> Motion {
    let text = bvh::write_string(m, &WriteOptions::default());
    bvh::parse(&text, &ReadOptions::default()).unwrap()
}

#[test]
fn bandai_style_round_trip() {
    let m = random_motion(bandai_skeleton(), 120, 30.0, 1);
    let back = round_trip(&m);
    assert_eq!(back.fps, 30.0);
    assert_same(&m, &back, 1e-5);
}

#[test]
fn lafan_style_round_trip() {
    let m = random_motion(lafan_skeleton(), 120, 30.0, 2);
    let text = bvh::write_string(&m, &WriteOptions::default());
    assert!(text.contains("CHANNELS 3 Zrotation Yrotation Xrotation"));
    let back = bvh::parse(&text, &ReadOptions::default()).unwrap();
    assert_same(&m, &back, 1e-5);
}

#[test]
fn euler_curves_are_continuous() {
    // Spinning joints must not jump by 360° (or flip through the other Euler
    // solution) between frames.
    let m = random_motion_spin(lafan_skeleton(), 600, 30.0, 3, 0.01);
    let text = bvh::write_string(&m, &WriteOptions::default());
    let frames: Vec<Vec<f64>> = text
        .lines()
        .skip_while(|l| !l.starts_with("Frame Time"))
        .skip(1)
        .map(|l| l.split_whitespace().map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(frames.len(), 600);
    let mut wrapped_past_180 = false;
    for w in frames.windows(2) {
        for (k, (a, b)) in w[0].iter().zip(&w[1]).enumerate().skip(3) {
            wrapped_past_180 |= b.abs() > 180.0;
            if (a - b).abs() < 45.0 {
                continue;
            }
            // Only close to gimbal lock (middle angle near ±90°) may the outer
            // angles of a slowly turning joint move fast; never by a 360° wrap.
            let mid = k - k % 3 + 1;
            let near_lock = |f: &Vec<f64>| f[mid].to_radians().cos().abs() < 0.1;
            assert!(
                mid != k && near_lock(&w[0]) && near_lock(&w[1]) && (a - b).abs() < 180.0,
                "channel {k} jumps from {a} to {b}"
            );
        }
    }
    assert!(wrapped_past_180, "the test motion should spin past ±180°");
}

#[test]
fn cmu_fixture_reads_and_round_trips() {
    let path = crate_dir().join("tests/fixtures/cmu_01_01.bvh");
    let m = bvh::read_file(&path, &ReadOptions::default()).unwrap();
    assert_eq!(m.joints(), 31);
    assert_eq!(m.frames(), 2752);
    assert_eq!(m.fps, 120.0);
    let s = &m.skeleton;
    assert_eq!(s.joints[0].name, "Hips");
    assert_eq!(s.joints[0].channels, ROOT_ZYX);
    assert!(s.joints[1..].iter().all(|j| j.channels == ZYX));
    // First frame: "9.3722 17.8693 -17.3198 ..." in file units.
    let t = m.translation(0, 0);
    assert!(
        (t - Vec3::new(0.093722, 0.178693, -0.173198))
            .abs()
            .max_element()
            < 1e-6,
        "{t}"
    );
    let head = s.index_of("Head").unwrap();
    assert!(
        (s.joints[head].end_site.unwrap() - Vec3::new(0.000372, 0.0177044, -0.0006241)).length()
            < 1e-7
    );
    assert_eq!(s.joints.iter().filter(|j| j.end_site.is_some()).count(), 7);
    let back = round_trip(&m);
    assert_same(&m, &back, 1e-5);
}

#[test]
fn crlf_parses_like_lf() {
    let text = std::fs::read_to_string(crate_dir().join("tests/fixtures/cmu_01_01.bvh")).unwrap();
    let lf = text.replace("\r\n", "\n");
    let crlf = lf.replace('\n', "\r\n");
    let a = bvh::parse(&lf, &ReadOptions::default()).unwrap();
    let b = bvh::parse(&crlf, &ReadOptions::default()).unwrap();
    assert_eq!(a, b);
    // Tabs → runs of spaces, blank lines, lower-case "End site", a trailing comment.
    let messy = lf
        .replace('\t', "   ")
        .replace("End Site", "End site")
        .replace("MOTION\n", "\n\nMOTION   # the data\n\n")
        + "\n\n";
    assert_eq!(bvh::parse(&messy, &ReadOptions::default()).unwrap(), a);
}

#[test]
fn gzip_file_round_trip() {
    let m = random_motion(bandai_skeleton(), 30, 30.0, 4);
    let gz = temp_path("clip.bvh.gz");
    bvh::write_file(&gz, &m, &WriteOptions::default()).unwrap();
    let raw = std::fs::read(&gz).unwrap();
    assert_eq!(&raw[..2], &[0x1f, 0x8b], "a .gz name must give a gzip file");
    let back = bvh::read_file(&gz, &ReadOptions::default()).unwrap();
    assert_same(&m, &back, 1e-5);
    // A plain file reads the same, and the gzip magic wins over the name.
    let plain = temp_path("clip.bvh");
    bvh::write_file(&plain, &m, &WriteOptions::default()).unwrap();
    assert!(std::fs::read(&plain).unwrap().starts_with(b"HIERARCHY"));
    assert_eq!(
        bvh::read_file(&plain, &ReadOptions::default()).unwrap(),
        back
    );
    let renamed = temp_path("gzip-inside.bvh");
    std::fs::copy(&gz, &renamed).unwrap();
    assert_eq!(
        bvh::read_file(&renamed, &ReadOptions::default()).unwrap(),
        back
    );
    for p in [gz, plain, renamed] {
        let _ = std::fs::remove_file(p);
    }
}

#[test]
fn other_scales_and_precision() {
    let m = random_motion(lafan_skeleton(), 10, 24.0, 5);
    // Millimetres in the file, 8 decimals.
    let text = bvh::write_string(
        &m,
        &WriteOptions {
            scale: 1000.0,
            precision: 8,
        },
    );
    let back = bvh::parse(&text, &ReadOptions { scale: 0.001 }).unwrap();
    assert_eq!(back.fps, 24.0);
    assert_same(&m, &back, 1e-5);
    // Metres in the file.
    let text = bvh::write_string(
        &m,
        &WriteOptions {
            scale: 1.0,
            precision: 7,
        },
    );
    let back = bvh::parse(&text, &ReadOptions { scale: 1.0 }).unwrap();
    assert_same(&m, &back, 1e-5);
}

#[test]
fn non_integer_frame_rate_round_trips() {
    let m = random_motion(lafan_skeleton(), 3, 29.97, 6);
    assert_eq!(round_trip(&m).fps, 29.97);
}

#[test]
fn code_built_skeleton_gets_default_channels() {
    // Empty channel lists: the writer uses 6 channels on the root and ZXY elsewhere.
    let mut skel = lafan_skeleton();
    for j in &mut skel.joints {
        j.channels.clear();
    }
    let m = random_motion(skel, 5, 30.0, 7);
    let text = bvh::write_string(&m, &WriteOptions::default());
    assert!(text.contains("CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"));
    assert_eq!(
        text.matches("CHANNELS 3 Zrotation Xrotation Yrotation")
            .count(),
        21
    );
    let back = bvh::parse(&text, &ReadOptions::default()).unwrap();
    assert_eq!(back.skeleton.joints[0].channels, BANDAI_CHANNELS);
    for (a, b) in m.rotations.iter().zip(&back.rotations) {
        assert!(rotation_angle(*a, *b) < 1e-4);
    }
    for (a, b) in m.translations.iter().zip(&back.translations) {
        assert!((*a - *b).abs().max_element() < 1e-5);
    }
}

const MIXED: &str = "HIERARCHY
ROOT Root
{
\tOFFSET 0 100 0
\tCHANNELS 3 Zposition Xposition Yrotation
\tJOINT A
\t{
\t\tOFFSET 0 10 0
\t\tCHANNELS 0
\t\tJOINT B {
\t\t\tOFFSET 5 0 0
\t\t\tCHANNELS 2 Xrotation Zrotation
\t\t\tEnd Site
\t\t\t{
\t\t\t\tOFFSET 1 0 0
\t\t\t}
\t\t}
\t}
\tJOINT C
\t{
\t\tOFFSET 0 -10 0
\t\tCHANNELS 4 Yposition Xrotation Yrotation Zrotation
\t}
}
MOTION
Frames: 2
Frame Time: 0.05
1 2 30 10 20 50 0 0 0
-1 -2 -30 -10 -20 -50 0 0 45
";

#[test]
fn mixed_channel_layouts() {
    let m = bvh::parse(MIXED, &ReadOptions::default()).unwrap();
    assert_eq!(m.fps, 20.0);
    let s = &m.skeleton;
    assert_eq!(s.names().collect::<Vec<_>>(), ["Root", "A", "B", "C"]);
    assert_eq!(s.joints[0].channels, [Zposition, Xposition, Yrotation]);
    assert!(s.joints[1].channels.is_empty());
    // Root: Z = 1, X = 2 from the channels, Y = 100 from the OFFSET.
    assert!((m.translation(0, 0) - Vec3::new(0.02, 1.0, 0.01)).length() < 1e-6);
    assert!(
        (m.rotation(0, 0)
            .angle_to(Quat::from_rotation_y(30f32.to_radians())))
            < 1e-5
    );
    assert_eq!(m.translation(0, 1), Vec3::new(0.0, 0.1, 0.0));
    assert_eq!(m.rotation(0, 1), Quat::IDENTITY);
    let want_b =
        Quat::from_rotation_x(10f32.to_radians()) * Quat::from_rotation_z(20f32.to_radians());
    assert!(m.rotation(0, 2).angle_to(want_b) < 1e-5);
    // C: Y position from the channel, X and Z from the OFFSET.
    assert!((m.translation(1, 3) - Vec3::new(0.0, -0.5, 0.0)).length() < 1e-6);
    assert!((m.translation(0, 3) - Vec3::new(0.0, 0.5, 0.0)).length() < 1e-6);
    assert!(
        m.rotation(1, 3)
            .angle_to(Quat::from_rotation_z(45f32.to_radians()))
            < 1e-5
    );
    assert_eq!(s.joints[2].end_site, Some(Vec3::new(0.01, 0.0, 0.0)));

    // These rotations are what the channels can carry, so they round-trip
    // (joint A, with no channels, is written with three rotation channels).
    let back = round_trip(&m);
    for (a, b) in m.rotations.iter().zip(&back.rotations) {
        assert!(rotation_angle(*a, *b) < 1e-4);
    }
    for (a, b) in m.translations.iter().zip(&back.translations) {
        assert!((*a - *b).abs().max_element() < 1e-6);
    }
    assert_eq!(back.skeleton.joints[2].channels, [Xrotation, Zrotation]);
    assert_eq!(
        back.skeleton.joints[1].channels,
        [Zrotation, Xrotation, Yrotation]
    );
}

fn bandai_clip(data: &Path) -> Option<PathBuf> {
    let p = data.join("bandai/dataset-1/dataset-1_bow_active_001.bvh.gz");
    if p.is_file() {
        return Some(p);
    }
    let dir = data.join("bandai/dataset-1");
    std::fs::read_dir(dir)
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| p.to_string_lossy().ends_with(".bvh.gz"))
}

#[test]
fn real_bandai_clip_if_present() {
    let Some(path) = shared_data().and_then(|d| bandai_clip(&d)) else {
        eprintln!("skipped: no Bandai data in ../shared/data");
        return;
    };
    let m = bvh::read_file(&path, &ReadOptions::default()).unwrap();
    assert_eq!(m.joints(), 22);
    assert_eq!(m.fps, 30.0);
    assert!(m
        .skeleton
        .joints
        .iter()
        .all(|j| j.channels == BANDAI_CHANNELS));
    assert_eq!(m.skeleton.joints[1].name, "Hips");

    // Known value: frame 0's Hips translation is the file's values / 100.
    let mut text = String::new();
    std::io::Read::read_to_string(
        &mut flate2::read::GzDecoder::new(std::fs::File::open(&path).unwrap()),
        &mut text,
    )
    .unwrap();
    let first: Vec<f32> = text
        .lines()
        .skip_while(|l| !l.starts_with("Frame Time"))
        .nth(1)
        .unwrap()
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    let hips = m.translation(0, 1);
    assert_eq!(
        hips,
        Vec3::new(first[6] / 100.0, first[7] / 100.0, first[8] / 100.0)
    );

    let back = round_trip(&m);
    assert_same(&m, &back, 1e-5);
}

#[test]
fn lafan1_example_if_present() {
    let Some(path) = shared_data()
        .map(|d| d.join("foreign/lafan1_format_example.bvh"))
        .filter(|p| p.is_file())
    else {
        eprintln!("skipped: no LAFAN1 example in ../shared/data/foreign");
        return;
    };
    let m = bvh::read_file(&path, &ReadOptions::default()).unwrap();
    assert_eq!(m.joints(), 22);
    assert_eq!(m.frames(), 3066);
    assert_eq!(m.fps, 30.0);
    assert_eq!(m.skeleton.joints[0].name, "Hips"); // "ROOT Hips #0": the comment is dropped
    assert_eq!(m.skeleton.joints[0].channels, ROOT_ZYX);
    assert!(m.skeleton.joints[1..].iter().all(|j| j.channels == ZYX));
    let back = round_trip(&m);
    assert_same(&m, &back, 1e-5);
}

#[test]
fn names_with_spaces_round_trip() {
    let text = MIXED.replace("JOINT C", "JOINT Left \t Hand");
    let m = bvh::parse(&text, &ReadOptions::default()).unwrap();
    assert_eq!(m.skeleton.joints[3].name, "Left Hand");
    let back = round_trip(&m);
    assert_eq!(back.skeleton.joints[3].name, "Left Hand");
}
