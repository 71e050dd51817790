//! The JSON files the fitting commands read: 3D joint positions (trackers,
//! mocap with occlusions) and 2D keypoints with a camera (video).
//!
//! 3D positions (`phasemp fill`, `phasemp track`):
//! ```json
//! { "fps": 30, "unit": 1.0,
//!   "joints": ["Hips", "Head", "Hand_L"],
//!   "frames": [ [[0.0, 0.95, 0.0], [0.0, 1.6, 0.05], null], … ] }
//! ```
//! `joints` are canonical joint names ([`canonical::JOINT_NAMES`]); each frame
//! lists one `[x, y, z]` (Y up, in `unit` metres; default 1) per joint, or
//! `null` where the joint was not seen.
//!
//! 2D keypoints (`phasemp lift2d`):
//! ```json
//! { "fps": 30, "layout": "coco17",
//!   "frames": [ [[812.0, 301.5, 0.93], …17 keypoints…], … ],
//!   "camera": { "focal": 1000, "principal": [960, 540], "size": [1920, 1080],
//!               "position": [0, 1.2, 8], "rotation": [0, 0, 0, 1] } }
//! ```
//! Each keypoint is `[u, v, confidence]` in pixels (`v` down), or `null`.
//! `layout` is `"coco17"` (the 17 COCO keypoints in COCO's order, as common 2D
//! detectors write them) or `"canonical"` with a `joints` list as above. The
//! camera (camera-to-world rotation as a quaternion `[x, y, z, w]`; it looks
//! along its −Z, Y up) defaults to the benchmark's camera.
//!
//! COCO-17 onto the canonical joints: hips → UpperLeg, knees → LowerLeg,
//! ankles → Foot, shoulders → UpperArm, elbows → LowerArm, wrists → Hand;
//! Hips is the middle of the two hips, Neck of the two shoulders, Head of the
//! two ears (each with the smaller of the two confidences). Eyes and nose are
//! not used; Spine, Chest, Shoulders and Toes are not observed.

use std::path::Path;

use glam::{Quat, Vec2, Vec3};
use phasemp_eval::camera::Camera;
use phasemp_motion::retarget::canonical;
use phasemp_prior::state::JOINTS;
use serde::Deserialize;

use crate::energy::{Keypoints, Observations};
use crate::error::{FitError, Result};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PositionsFile {
    fps: f32,
    #[serde(default = "one")]
    unit: f32,
    joints: Vec<String>,
    frames: Vec<Vec<Option<[f32; 3]>>>,
}

fn one() -> f32 {
    1.0
}

#[derive(Deserialize)]
#[serde(rename_all = "lowercase")]
enum Layout {
    Coco17,
    Canonical,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraFile {
    focal: f32,
    principal: [f32; 2],
    size: [u32; 2],
    position: [f32; 3],
    #[serde(default = "identity")]
    rotation: [f32; 4],
}

fn identity() -> [f32; 4] {
    [0.0, 0.0, 0.0, 1.0]
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct KeypointsFile {
    fps: f32,
    #[serde(default = "canonical_layout")]
    layout: Layout,
    #[serde(default)]
    joints: Vec<String>,
    frames: Vec<Vec<Option<[f32; 3]>>>,
    camera: Option<CameraFile>,
}

fn canonical_layout() -> Layout {
    Layout::Canonical
}

/// The COCO-17 keypoint names in COCO's order.
pub const COCO17: [&str; 17] = [
    "nose",
    "left_eye",
    "right_eye",
    "left_ear",
    "right_ear",
    "left_shoulder",
    "right_shoulder",
    "left_elbow",
    "right_elbow",
    "left_wrist",
    "right_wrist",
    "left_hip",
    "right_hip",
    "left_knee",
    "right_knee",
    "left_ankle",
    "right_ankle",
];

/// Each observed canonical joint and the COCO-17 keypoints it is the middle of
/// (one index: that keypoint itself).
pub const COCO17_TO_CANONICAL: [(&str, &[usize]); 15] = [
    ("Hips", &[11, 12]),
    ("Neck", &[5, 6]),
    ("Head", &[3, 4]),
    ("UpperArm_L", &[5]),
    ("LowerArm_L", &[7]),
    ("Hand_L", &[9]),
    ("UpperArm_R", &[6]),
    ("LowerArm_R", &[8]),
    ("Hand_R", &[10]),
    ("UpperLeg_L", &[11]),
    ("LowerLeg_L", &[13]),
    ("Foot_L", &[15]),
    ("UpperLeg_R", &[12]),
    ("LowerLeg_R", &[14]),
    ("Foot_R", &[16]),
];

/// One frame of COCO-17 keypoints (`Some((pixel, confidence))` where seen)
/// onto the canonical joints by [`COCO17_TO_CANONICAL`]: a joint fed by two
/// keypoints takes their midpoint and the lower confidence, and is seen only
/// when both are. Joints without a COCO source, or not seen, are left as they are.
///
/// `points` and `confidence` are one frame's `[JOINTS]` slots.
pub fn coco17_to_canonical(
    frame: &[Option<(Vec2, f32)>],
    points: &mut [Vec2],
    confidence: &mut [f32],
) {
    debug_assert_eq!(frame.len(), COCO17.len());
    for (name, sources) in COCO17_TO_CANONICAL {
        let j = canonical::index_of(name).expect("canonical joint");
        let seen: Option<Vec<(Vec2, f32)>> = sources.iter().map(|&s| frame[s]).collect();
        if let Some(seen) = seen {
            points[j] = seen.iter().map(|(p, _)| *p).sum::<Vec2>() / seen.len() as f32;
            confidence[j] = seen.iter().map(|(_, c)| *c).fold(f32::INFINITY, f32::min);
        }
    }
}

fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path)
        .map_err(|e| FitError::Input(format!("reading {}: {e}", path.display())))
}

fn joint_indices(names: &[String]) -> Result<Vec<usize>> {
    names
        .iter()
        .map(|n| {
            canonical::index_of(n).ok_or_else(|| {
                FitError::Input(format!(
                    "unknown joint '{n}' (the joints are: {})",
                    canonical::JOINT_NAMES.join(", ")
                ))
            })
        })
        .collect()
}

fn check_fps(fps: f32) -> Result<()> {
    if !(fps.is_finite() && fps > 0.0) {
        return Err(FitError::Input(format!("fps must be positive, not {fps}")));
    }
    Ok(())
}

fn check_frames<T>(frames: &[Vec<T>], per_frame: usize) -> Result<()> {
    if frames.is_empty() {
        return Err(FitError::Input("the file has no frames".into()));
    }
    if let Some((t, f)) = frames
        .iter()
        .enumerate()
        .find(|(_, f)| f.len() != per_frame)
    {
        return Err(FitError::Input(format!(
            "frame {t} has {} entries, expected {per_frame} (one per joint)",
            f.len()
        )));
    }
    Ok(())
}

/// Parses a 3D positions file (see the module docs): (observations, fps).
pub fn parse_positions(text: &str) -> Result<(Observations, f32)> {
    let file: PositionsFile =
        serde_json::from_str(text).map_err(|e| FitError::Input(format!("positions JSON: {e}")))?;
    check_fps(file.fps)?;
    if !(file.unit.is_finite() && file.unit > 0.0) {
        return Err(FitError::Input(format!(
            "unit must be positive metres per file unit, not {}",
            file.unit
        )));
    }
    let joints = joint_indices(&file.joints)?;
    check_frames(&file.frames, joints.len())?;
    let mut obs = Observations::empty(file.frames.len());
    for (t, frame) in file.frames.iter().enumerate() {
        for (p, &j) in frame.iter().zip(&joints) {
            if let Some(p) = p {
                obs.positions[t * JOINTS + j] = Vec3::from_array(*p) * file.unit;
                obs.weights[t * JOINTS + j] = 1.0;
            }
        }
    }
    Ok((obs, file.fps))
}

/// Parses a 2D keypoints file (see the module docs): (observations, fps).
pub fn parse_keypoints(text: &str) -> Result<(Observations, f32)> {
    let file: KeypointsFile =
        serde_json::from_str(text).map_err(|e| FitError::Input(format!("keypoints JSON: {e}")))?;
    check_fps(file.fps)?;
    let frames = file.frames.len();
    let camera = match &file.camera {
        None => Camera::benchmark(),
        Some(c) => Camera {
            focal: c.focal,
            principal: Vec2::from_array(c.principal),
            size: c.size,
            position: Vec3::from_array(c.position),
            rotation: Quat::from_array(c.rotation).normalize(),
        },
    };
    let mut kp = Keypoints {
        points: vec![Vec2::ZERO; frames * JOINTS],
        confidence: vec![0.0; frames * JOINTS],
        camera,
    };
    let point = |v: &Option<[f32; 3]>| v.map(|[u, v, c]| (Vec2::new(u, v), c));
    match file.layout {
        Layout::Canonical => {
            let joints = joint_indices(&file.joints)?;
            check_frames(&file.frames, joints.len())?;
            for (t, frame) in file.frames.iter().enumerate() {
                for (v, &j) in frame.iter().zip(&joints) {
                    if let Some((p, c)) = point(v) {
                        kp.points[t * JOINTS + j] = p;
                        kp.confidence[t * JOINTS + j] = c;
                    }
                }
            }
        }
        Layout::Coco17 => {
            if !file.joints.is_empty() {
                return Err(FitError::Input(
                    "a coco17 file lists no joints: its keypoints are in COCO's order".into(),
                ));
            }
            check_frames(&file.frames, COCO17.len())?;
            for (t, frame) in file.frames.iter().enumerate() {
                let seen: Vec<Option<(Vec2, f32)>> = frame.iter().map(point).collect();
                let range = t * JOINTS..(t + 1) * JOINTS;
                coco17_to_canonical(
                    &seen,
                    &mut kp.points[range.clone()],
                    &mut kp.confidence[range],
                );
            }
        }
    }
    let mut obs = Observations::empty(frames);
    obs.keypoints = Some(kp);
    Ok((obs, file.fps))
}

/// Reads a 3D positions file.
pub fn read_positions(path: &Path) -> Result<(Observations, f32)> {
    parse_positions(&read_text(path)?).map_err(|e| match e {
        FitError::Input(m) => FitError::Input(format!("{}: {m}", path.display())),
        other => other,
    })
}

/// Reads a 2D keypoints file.
pub fn read_keypoints(path: &Path) -> Result<(Observations, f32)> {
    parse_keypoints(&read_text(path)?).map_err(|e| match e {
        FitError::Input(m) => FitError::Input(format!("{}: {m}", path.display())),
        other => other,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_parse_with_gaps_and_units() {
        let (obs, fps) = parse_positions(r#"{"fps": 30, "unit": 0.01, "joints": ["Hips", "Head"], "frames": [[[0, 95, 0], null], [[1, 95, 0], [0, 160, 5]]]}"#).unwrap();
        assert_eq!((obs.frames(), fps), (2, 30.0));
        assert_eq!(obs.positions[JOINTS], Vec3::new(0.01, 0.95, 0.0));
        let head = canonical::index_of("Head").unwrap();
        assert_eq!(obs.weights[head], 0.0);
        assert_eq!(obs.weights[JOINTS + head], 1.0);
        assert!((obs.positions[JOINTS + head] - Vec3::new(0.0, 1.6, 0.05)).length() < 1e-6);
        for (bad, says) in [
            (
                r#"{"fps": 30, "joints": ["Pelvis"], "frames": [[[0,0,0]]]}"#,
                "unknown joint 'Pelvis'",
            ),
            (
                r#"{"fps": 30, "joints": ["Hips"], "frames": [[[0,0,0], [1,1,1]]]}"#,
                "frame 0 has 2 entries",
            ),
            (
                r#"{"fps": 0, "joints": ["Hips"], "frames": [[[0,0,0]]]}"#,
                "fps must be positive",
            ),
            (
                r#"{"fps": 30, "joints": ["Hips"], "frames": []}"#,
                "no frames",
            ),
        ] {
            match parse_positions(bad) {
                Err(FitError::Input(m)) => assert!(m.contains(says), "{m}"),
                other => panic!("expected an input error, got {:?}", other.map(|o| o.1)),
            }
        }
    }

    #[test]
    fn coco17_keypoints_map_onto_the_canonical_joints() {
        let mut frame: Vec<String> = (0..17)
            .map(|i| format!("[{}, {}, 0.9]", 100 + i, 200 + i))
            .collect();
        frame[12] = "[300, 400, 0.5]".into();
        frame[4] = "null".into();
        let text = format!(
            r#"{{"fps": 30, "layout": "coco17", "frames": [[{}]]}}"#,
            frame.join(", ")
        );
        let (obs, _) = parse_keypoints(&text).unwrap();
        let kp = obs.keypoints.unwrap();
        assert_eq!(kp.camera, Camera::benchmark());
        let at = |n: &str| canonical::index_of(n).unwrap();
        // Hips: the middle of left hip (11) and right hip (12), the lower confidence.
        assert_eq!(
            kp.points[at("Hips")],
            Vec2::new((111.0 + 300.0) / 2.0, (211.0 + 400.0) / 2.0)
        );
        assert_eq!(kp.confidence[at("Hips")], 0.5);
        assert_eq!(kp.points[at("Hand_L")], Vec2::new(109.0, 209.0));
        // Head needs both ears; the right one is missing.
        assert_eq!(kp.confidence[at("Head")], 0.0);
        assert_eq!(kp.confidence[at("Spine")], 0.0);
        assert!(matches!(
            parse_keypoints(r#"{"fps": 30, "layout": "coco17", "frames": [[null]]}"#),
            Err(FitError::Input(_))
        ));
    }
}
