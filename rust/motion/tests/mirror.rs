//! Left–right mirroring: each joint lands where the reflection puts its partner.

use glam::{Quat, Vec3};
use phasemp_motion::mirror::{mirror_pairs, mirrored};
use phasemp_motion::retarget::canonical;
use phasemp_motion::{Joint, Motion, Skeleton};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_motion(frames: usize, seed: u64) -> Motion {
    let skeleton = canonical::skeleton();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut m = Motion::rest(skeleton.clone(), 30.0, frames);
    let n = skeleton.len();
    for f in 0..frames {
        m.translations[f * n] = Vec3::new(
            rng.random_range(-2.0..2.0),
            rng.random_range(0.8..1.0),
            rng.random_range(-2.0..2.0),
        );
        for j in 0..n {
            let axis = Vec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            )
            .normalize();
            m.rotations[f * n + j] = Quat::from_axis_angle(axis, rng.random_range(-1.5..1.5));
        }
    }
    m
}

#[test]
fn each_joint_stands_where_the_reflection_puts_its_partner() {
    let m = random_motion(5, 7);
    let pairs = mirror_pairs(&m.skeleton);
    let upper_arm_l = canonical::index_of("UpperArm_L").unwrap();
    assert_eq!(
        pairs[upper_arm_l],
        canonical::index_of("UpperArm_R").unwrap()
    );
    assert_eq!(pairs[0], 0);
    let mirror = mirrored(&m).unwrap();
    let (p, q) = (m.global_positions(), mirror.global_positions());
    let n = m.skeleton.len();
    let mut worst = 0.0f32;
    for f in 0..m.frames() {
        for j in 0..n {
            let o = p[f * n + pairs[j]];
            let expected = Vec3::new(-o.x, o.y, o.z);
            worst = worst.max((q[f * n + j] - expected).length());
        }
    }
    // The canonical rest is symmetric to a few micrometres (Bandai's offsets).
    assert!(worst < 1e-4, "worst joint {worst} m from the mirror image");
    // A posed joint really moved: the mirror is not the identity.
    assert!((q[n + upper_arm_l] - p[n + upper_arm_l]).length() > 0.05);
}

#[test]
fn mirroring_twice_gives_the_motion_back() {
    let m = random_motion(3, 11);
    let twice = mirrored(&mirrored(&m).unwrap()).unwrap();
    for (a, b) in m.rotations.iter().zip(&twice.rotations) {
        assert!(a.dot(*b).abs() > 1.0 - 1e-6);
    }
    for (a, b) in m.translations.iter().zip(&twice.translations) {
        assert!((*a - *b).length() < 1e-6);
    }
}

#[test]
fn an_asymmetric_skeleton_is_refused() {
    let mut joints: Vec<Joint> = canonical::skeleton().joints.clone();
    let j = canonical::index_of("UpperLeg_L").unwrap();
    joints[j].offset.y -= 0.05;
    let skeleton = std::sync::Arc::new(Skeleton::new(joints).unwrap());
    let m = Motion::rest(skeleton, 30.0, 2);
    let err = mirrored(&m).unwrap_err().to_string();
    assert!(err.contains("UpperLeg_L"), "{err}");
}
