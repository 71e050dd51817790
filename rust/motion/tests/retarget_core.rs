//! Retargeting on synthetic skeletons: the canonical rest, the identity, the
//! Bandai corrections, preset detection and bone-map errors.

use std::sync::Arc;

use phasemp_motion::retarget::{canonical, retarget, to_canonical, BoneMap, Preset, RetargetPlan};
use phasemp_motion::{Joint, Motion, MotionError, Quat, Skeleton, Vec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn joint(name: &str, parent: Option<usize>, offset: Vec3) -> Joint {
    Joint {
        name: name.into(),
        parent,
        offset,
        channels: vec![],
        end_site: None,
    }
}

/// A random clip on `skeleton`: every joint turns up to ~70° about a random axis,
/// the root wanders within a few metres.
fn random_motion(skeleton: Arc<Skeleton>, frames: usize, seed: u64) -> Motion {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = skeleton.len();
    let mut translations = Vec::with_capacity(frames * n);
    let mut rotations = Vec::with_capacity(frames * n);
    for _ in 0..frames {
        for (j, joint) in skeleton.joints.iter().enumerate() {
            let axis = Vec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            rotations.push(Quat::from_scaled_axis(axis * 0.7));
            translations.push(if j == 0 {
                Vec3::new(
                    rng.random_range(-3.0..3.0),
                    rng.random_range(0.5..1.5),
                    rng.random_range(-3.0..3.0),
                )
            } else {
                joint.offset
            });
        }
    }
    Motion::new(skeleton, 30.0, translations, rotations).unwrap()
}

fn same_rotation(a: Quat, b: Quat, tol: f32) -> bool {
    a.dot(b).abs() > 1.0 - tol
}

/// A skeleton with the canonical geometry whose joints carry `preset`'s source
/// names (after `rename`), plus the preset's unmapped standard joints as small
/// leaves under the root.
fn preset_skeleton(
    preset: Preset,
    extra: &[&str],
    rename: impl Fn(&str) -> String,
) -> Arc<Skeleton> {
    let canon = canonical::skeleton();
    let map = preset.bone_map();
    let mut joints: Vec<Joint> = canon
        .joints
        .iter()
        .map(|j| {
            let src = map
                .pairs()
                .iter()
                .find(|(_, t)| *t == j.name)
                .unwrap()
                .0
                .as_str();
            Joint {
                name: rename(src),
                ..j.clone()
            }
        })
        .collect();
    for e in extra {
        joints.push(joint(&rename(e), Some(0), Vec3::new(0.0, 0.01, 0.0)));
    }
    Arc::new(Skeleton::new(joints).unwrap())
}

/// `s` without the leaf joints whose names satisfy `drop`.
fn without(s: &Skeleton, drop: impl Fn(&str) -> bool) -> Skeleton {
    let mut new_index = vec![None; s.len()];
    let mut joints = Vec::new();
    for (i, j) in s.joints.iter().enumerate() {
        if drop(&j.name) {
            assert!(s.children(i).next().is_none(), "{} is not a leaf", j.name);
            continue;
        }
        new_index[i] = Some(joints.len());
        joints.push(Joint {
            parent: j.parent.map(|p| new_index[p].unwrap()),
            ..j.clone()
        });
    }
    Skeleton::new(joints).unwrap()
}

fn keep(s: &str) -> String {
    s.to_string()
}

#[test]
fn canonical_rest_is_a_t_pose() {
    let s = canonical::skeleton();
    assert_eq!(s.len(), 21);
    assert!(s.names().eq(canonical::JOINT_NAMES.iter().copied()));
    let p = s.rest_positions();
    let at = |n: &str| p[s.index_of(n).unwrap()];
    // Left arm along +X, right along −X, level with each other.
    assert!(at("Hand_L").x > at("LowerArm_L").x && at("LowerArm_L").x > at("UpperArm_L").x);
    assert!(at("UpperArm_L").x > at("Shoulder_L").x && at("Shoulder_L").x > 0.0);
    assert!(at("Hand_R").x < at("LowerArm_R").x && at("LowerArm_R").x < at("UpperArm_R").x);
    assert!(at("UpperArm_R").x < at("Shoulder_R").x && at("Shoulder_R").x < 0.0);
    for n in ["LowerArm_L", "Hand_L"] {
        assert!(
            (at(n).y - at("UpperArm_L").y).abs() < 1e-6,
            "{n} is not level"
        );
    }
    for n in ["LowerArm_R", "Hand_R"] {
        assert!(
            (at(n).y - at("UpperArm_R").y).abs() < 1e-6,
            "{n} is not level"
        );
    }
    // Bandai's shoulders differ by 3 µm.
    assert!((at("UpperArm_L").y - at("UpperArm_R").y).abs() < 1e-5);
    // Spine up, head on top.
    assert!(at("Head").y > at("Neck").y && at("Neck").y > at("Chest").y);
    assert!(at("Chest").y > at("Spine").y && at("Spine").y > at("Hips").y);
    assert!(at("Head").x.abs() < 1e-6 && at("Head").z.abs() < 1e-6);
    // Legs straight down, left at +X, feet forward.
    for side in ["L", "R"] {
        let f = |b: &str| at(&format!("{b}_{side}"));
        assert!(
            f("UpperLeg").y < at("Hips").y
                && f("LowerLeg").y < f("UpperLeg").y
                && f("Foot").y < f("LowerLeg").y
        );
        assert!((f("Foot").x - f("UpperLeg").x).abs() < 1e-6);
        assert!(f("Toes").z > f("Foot").z && (f("Toes").y - f("Foot").y).abs() < 1e-6);
        assert!(
            f("Foot").y > 0.0 && f("Foot").y < 0.2,
            "ankle height {}",
            f("Foot").y
        );
    }
    assert!(at("UpperLeg_L").x > 0.0 && at("UpperLeg_R").x < 0.0);
    // End sites where the brief asks for them.
    for n in ["Head", "Hand_L", "Hand_R", "Toes_L", "Toes_R"] {
        assert!(
            s.joints[s.index_of(n).unwrap()].end_site.is_some(),
            "{n} has no end site"
        );
    }
    // Bone lengths are Bandai's.
    let b = canonical::bandai_skeleton();
    for (j, joint) in s.joints.iter().enumerate().skip(1) {
        let bj = &b.joints[b.index_of(&joint.name).unwrap()];
        assert!(
            (joint.offset.length() - bj.offset.length()).abs() < 1e-7,
            "{}",
            joint.name
        );
        assert_eq!(joint.parent, canonical::PARENTS[j]);
    }
}

#[test]
fn identity_map_is_the_identity() {
    let cmu_like = Arc::new(
        Skeleton::new(vec![
            joint("root", None, Vec3::ZERO),
            joint("a", Some(0), Vec3::new(0.1, 0.0, 0.0)),
            joint("b", Some(1), Vec3::new(0.0, 0.3, 0.1)),
            joint("c", Some(0), Vec3::ZERO),
            joint("d", Some(3), Vec3::new(-0.2, 0.0, 0.0)),
            joint("e", Some(2), Vec3::new(0.0, 0.0, 0.2)),
        ])
        .unwrap(),
    );
    for (k, s) in [
        canonical::skeleton(),
        canonical::bandai_skeleton(),
        cmu_like,
    ]
    .into_iter()
    .enumerate()
    {
        let m = random_motion(s.clone(), 20, k as u64);
        let plan = RetargetPlan::new(s.clone(), &BoneMap::identity(&s), s.clone()).unwrap();
        assert!((plan.scale() - 1.0).abs() < 1e-6);
        for c in plan.corrections() {
            assert!(same_rotation(*c, Quat::IDENTITY, 1e-7), "{c}");
        }
        let r = retarget(&m, &BoneMap::identity(&s), s.clone()).unwrap();
        assert_eq!(r.frames(), m.frames());
        for (a, b) in r.rotations.iter().zip(&m.rotations) {
            assert!(same_rotation(*a, *b, 1e-6), "{a} vs {b}");
        }
        for (a, b) in r.global_positions().iter().zip(m.global_positions()) {
            assert!(a.distance(b) < 1e-5, "{a} vs {b}");
        }
    }
}

#[test]
fn bandai_corrections_keep_positions() {
    let c = canonical::bandai_corrections();
    // Hips: canonical +Y (the spine) is Bandai's +X, a −90° turn about Z.
    assert!(
        same_rotation(
            c[0],
            Quat::from_rotation_z(-std::f32::consts::FRAC_PI_2),
            1e-7
        ),
        "{}",
        c[0]
    );
    assert!((c[0] * Vec3::Y - Vec3::X).length() < 1e-6);
    // Leaves take their parent's.
    for (leaf, parent) in [(4, 3), (8, 7), (12, 11), (16, 15), (20, 19)] {
        assert!(
            same_rotation(c[leaf], c[parent], 1e-7),
            "{}",
            canonical::JOINT_NAMES[leaf]
        );
    }
    // Every canonical bone vector is the Bandai one turned by C of its parent.
    let canon = canonical::skeleton();
    let bandai = canonical::bandai_skeleton();
    for (j, joint) in canon.joints.iter().enumerate().skip(1) {
        let p = canonical::PARENTS[j].unwrap();
        let b = bandai.joints[j + 1].offset;
        assert!((c[p] * joint.offset - b).length() < 1e-6, "{}", joint.name);
    }

    // The root translation is not scaled.
    let plan =
        RetargetPlan::new(bandai.clone(), &Preset::Bandai.bone_map(), canon.clone()).unwrap();
    assert!((plan.scale() - 1.0).abs() < 1e-7, "{}", plan.scale());

    // So on any Bandai motion every global joint position is kept.
    let m = random_motion(bandai.clone(), 30, 7);
    let r = to_canonical(&m).unwrap();
    for f in 0..m.frames() {
        let ps = m.global_pose(f).positions;
        let pr = r.global_pose(f).positions;
        for j in 0..21 {
            let d = ps[j + 1].distance(pr[j]);
            assert!(
                d < 1e-5,
                "frame {f}, {}: {} vs {} ({d} m)",
                canonical::JOINT_NAMES[j],
                ps[j + 1],
                pr[j]
            );
        }
    }
}

#[test]
fn presets_are_detected() {
    let cases: Vec<(Preset, Arc<Skeleton>)> = vec![
        (Preset::Bandai, canonical::bandai_skeleton()),
        (Preset::Bandai, canonical::skeleton()),
        (
            Preset::Lafan1,
            preset_skeleton(Preset::Lafan1, &["Spine"], keep),
        ),
        (
            Preset::Cmu,
            preset_skeleton(
                Preset::Cmu,
                &[
                    "LHipJoint",
                    "RHipJoint",
                    "LowerBack",
                    "Neck1",
                    "LeftFingerBase",
                    "LFingers",
                    "LThumb",
                ],
                keep,
            ),
        ),
        // CMU without the hand and hip-joint extras still is CMU.
        (Preset::Cmu, preset_skeleton(Preset::Cmu, &[], keep)),
        (
            Preset::Mixamo,
            preset_skeleton(Preset::Mixamo, &["mixamorig:Spine"], keep),
        ),
        (
            Preset::Mixamo,
            preset_skeleton(Preset::Mixamo, &["mixamorig:Spine"], |s| {
                s.replace("mixamorig:", "mixamorig1:")
            }),
        ),
        (
            Preset::Mixamo,
            preset_skeleton(Preset::Mixamo, &["mixamorig:Spine"], |s| {
                s.replace("mixamorig:", "Armature:")
            }),
        ),
        (
            Preset::Mixamo,
            preset_skeleton(Preset::Mixamo, &["mixamorig:Spine"], |s| {
                s.replace("mixamorig:", "")
            }),
        ),
        (
            Preset::Rigify,
            preset_skeleton(
                Preset::Rigify,
                &[
                    "DEF-spine.001",
                    "DEF-spine.005",
                    "DEF-upper_arm.L.001",
                    "DEF-thigh.L.001",
                ],
                keep,
            ),
        ),
        (
            Preset::Smpl,
            preset_skeleton(Preset::Smpl, &["spine1", "left_hand", "right_hand"], keep),
        ),
    ];
    for (want, s) in &cases {
        let got = Preset::detect(s);
        assert_eq!(
            got,
            Some(*want),
            "{:?} for {:?}",
            got,
            s.names().take(4).collect::<Vec<_>>()
        );
    }

    // A Mixamo rig without toes ties with LAFAN1; its prefix settles it.
    let toeless = without(&preset_skeleton(Preset::Mixamo, &[], keep), |n| {
        n.ends_with("ToeBase")
    });
    assert_eq!(toeless.len(), 19);
    assert_eq!(Preset::detect(&toeless), Some(Preset::Mixamo));
    // … and it retargets, the toes following the feet.
    let r = to_canonical(&random_motion(Arc::new(toeless), 3, 5)).unwrap();
    assert!(same_rotation(
        r.rotation(2, canonical::index_of("Toes_L").unwrap()),
        Quat::IDENTITY,
        1e-6
    ));

    // Nothing like a human.
    let other = Skeleton::new(vec![
        joint("base", None, Vec3::ZERO),
        joint("arm", Some(0), Vec3::Y),
    ])
    .unwrap();
    assert_eq!(Preset::detect(&other), None);
    let err = to_canonical(&Motion::rest(Arc::new(other), 30.0, 2)).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, MotionError::BoneMap(_)));
    for p in Preset::ALL {
        assert!(msg.contains(p.name()), "{msg}");
    }
}

#[test]
fn every_preset_retargets_its_own_geometry_exactly() {
    // A source with the canonical geometry under another preset's names must
    // come out unchanged: all corrections identity, scale 1.
    for p in Preset::ALL {
        let s = preset_skeleton(p, &[], keep);
        let m = random_motion(s.clone(), 10, 3);
        let r = to_canonical(&m).unwrap();
        let map = p.bone_map_for(&s);
        for f in 0..m.frames() {
            let ps = m.global_pose(f).positions;
            let pr = r.global_pose(f).positions;
            for (src, tgt) in map.pairs() {
                let (a, b) = (
                    ps[s.index_of(src).unwrap()],
                    pr[canonical::index_of(tgt).unwrap()],
                );
                assert!(a.distance(b) < 1e-5, "{p}: {tgt} {a} vs {b}");
            }
        }
    }
}

#[test]
fn preset_names_parse() {
    for p in Preset::ALL {
        assert_eq!(Preset::parse(p.name()), Some(p));
        assert_eq!(p.name().to_uppercase().parse::<Preset>().unwrap(), p);
        assert_eq!(p.bone_map().len(), 21);
        // Every preset maps onto canonical names only.
        assert!(p
            .bone_map()
            .validate(&preset_skeleton(p, &[], keep), &canonical::skeleton())
            .is_ok());
    }
    assert!(matches!(
        "biped".parse::<Preset>(),
        Err(MotionError::BoneMap(_))
    ));
    assert!(Preset::Cmu.default_scale() > 0.05 && Preset::Cmu.default_scale() < 0.06);
}

/// A source whose rest differs from the canonical one: arms hang down (an
/// "I-pose"), legs and spine as canonical, lengths doubled.
fn i_pose() -> Arc<Skeleton> {
    let canon = canonical::skeleton();
    let joints = canon
        .joints
        .iter()
        .map(|j| {
            let mut j = j.clone();
            if matches!(
                j.name.as_str(),
                "UpperArm_L" | "LowerArm_L" | "Hand_L" | "UpperArm_R" | "LowerArm_R" | "Hand_R"
            ) {
                j.offset = Vec3::NEG_Y * j.offset.length();
            }
            j.offset *= 2.0;
            j
        })
        .collect();
    Arc::new(Skeleton::new(joints).unwrap())
}

#[test]
fn corrections_follow_the_source_rest() {
    let s = i_pose();
    let plan = RetargetPlan::new(s.clone(), &BoneMap::identity(&s), canonical::skeleton()).unwrap();
    assert!((plan.scale() - 0.5).abs() < 1e-6);
    // The source at rest has its arms down; so has the result, at half the height.
    let m = Motion::rest(s.clone(), 30.0, 1);
    let r = plan.apply(&m).unwrap();
    let p = r.global_pose(0).positions;
    let at = |n: &str| p[canonical::index_of(n).unwrap()];
    for side in ["L", "R"] {
        let up = at(&format!("UpperArm_{side}"));
        let hand = at(&format!("Hand_{side}"));
        assert!(
            (up.x - hand.x).abs() < 1e-5 && hand.y < up.y - 0.4,
            "{side}: {up} {hand}"
        );
    }
    assert!((at("Hips").y - s.joints[0].offset.y * 0.5).abs() < 1e-6);
    // Bone lengths are the target's.
    let canon = canonical::skeleton();
    let rp = canon.rest_positions();
    for (j, joint) in canon.joints.iter().enumerate().skip(1) {
        let q = joint.parent.unwrap();
        assert!(((p[j] - p[q]).length() - (rp[j] - rp[q]).length()).abs() < 1e-5);
    }
}

#[test]
fn unmapped_optional_joints_follow_their_parent() {
    let s = canonical::skeleton();
    let m = random_motion(s.clone(), 5, 11);
    let dropped = ["Neck", "Shoulder_L", "Toes_R"];
    let map = BoneMap::new(
        canonical::JOINT_NAMES
            .iter()
            .filter(|n| !dropped.contains(n))
            .map(|n| (*n, *n)),
    );
    let r = retarget(&m, &map, s.clone()).unwrap();
    for f in 0..r.frames() {
        for n in dropped {
            assert!(same_rotation(
                r.rotation(f, s.index_of(n).unwrap()),
                Quat::IDENTITY,
                1e-6
            ));
        }
        // Mapped joints keep their global rotation.
        let gm = m.global_pose(f).rotations;
        let gr = r.global_pose(f).rotations;
        for n in ["Head", "Hand_L", "Foot_R"] {
            let j = s.index_of(n).unwrap();
            assert!(same_rotation(gm[j], gr[j], 1e-5), "{n}");
        }
    }
}

#[test]
fn bone_map_errors_name_the_joints() {
    let source = canonical::bandai_skeleton();
    let target = canonical::skeleton();

    let mut pairs: Vec<(String, String)> = Preset::Bandai.bone_map().pairs().to_vec();
    pairs[4].0 = "Haed".into();
    pairs.push(("Tail".into(), "Tail_01".into()));
    let err = BoneMap::new(pairs).validate(&source, &target).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, MotionError::BoneMap(_)));
    assert!(
        msg.contains("'Haed'") && msg.contains("'Tail'") && msg.contains("'Tail_01'"),
        "{msg}"
    );

    let partial = BoneMap::new(
        Preset::Bandai
            .bone_map()
            .pairs()
            .iter()
            .filter(|(_, t)| !matches!(t.as_str(), "Hand_L" | "Foot_R" | "Toes_L"))
            .cloned(),
    );
    let msg = partial.validate(&source, &target).unwrap_err().to_string();
    assert!(
        msg.contains("'Hand_L'") && msg.contains("'Foot_R'"),
        "{msg}"
    );
    assert!(!msg.contains("Toes_L"), "Toes_L is optional: {msg}");
    // retarget and to_canonical report the same.
    let m = Motion::rest(source.clone(), 30.0, 1);
    assert!(matches!(
        retarget(&m, &partial, target.clone()),
        Err(MotionError::BoneMap(_))
    ));

    let twice = BoneMap::new([("Hips", "Hips"), ("Spine", "Hips")]);
    assert!(twice
        .validate(&source, &target)
        .unwrap_err()
        .to_string()
        .contains("more than once"));

    // A preset applied to a skeleton that lacks required joints names them.
    let mut joints = source.joints.clone();
    joints.truncate(10); // joint_Root … Hand_L: no right arm, no legs
    let cut = Skeleton::new(joints).unwrap();
    let msg = Preset::Bandai
        .bone_map_for(&cut)
        .validate(&cut, &target)
        .unwrap_err()
        .to_string();
    for n in ["UpperArm_R", "Foot_L", "LowerLeg_R"] {
        assert!(msg.contains(&format!("'{n}'")), "{n}: {msg}");
    }
}

#[test]
fn bone_map_json_round_trips() {
    let m = Preset::Mixamo.bone_map();
    let back = BoneMap::from_json(&m.to_json()).unwrap();
    assert_eq!(back, m);
    assert!(matches!(
        BoneMap::from_json("not json"),
        Err(MotionError::BoneMap(_))
    ));
}
