//! An ASF skeleton and AMC frames as a [`Skeleton`] and a [`Motion`], in the
//! BVH convention every other part of the crate uses.
//!
//! One joint per ASF bone, plus `root` first: a joint sits where its bone
//! starts (the end of its parent bone), its rest offset is the parent bone's
//! `direction × length` (zero below the root) and the axes of every joint's
//! frame are the world's at rest. A bone's local rotation is then
//! `C · M · C⁻¹`: `C` is the bone's `axis` frame and `M` the frame's `dof`
//! rotation, both composed in the bone's axis order (`XYZ`: `Rz · Ry · Rx`).
//! The root is the same with `C` from its `orientation` and the root's `axis`
//! order; its translation is the frame's `TX TY TZ` (the ASF `position` on an
//! axis the `order` lacks). Bone translations (`tx ty tz`) move the joint in
//! the bone's axis frame; `l` lengthens the bone, moving its children.

use std::sync::Arc;

use glam::{DQuat, DVec3, Vec3};

use super::motion_file::{AmcFrames, Layout};
use super::skeleton_file::{Asf, AxisOrder, Dof};
use crate::error::{MotionError, Result};
use crate::motion::Motion;
use crate::skeleton::{Channel, Joint, Skeleton};

/// The frame rate of AMC files (they do not state one): CMU's 120 fps.
pub const AMC_FPS: f32 = 120.0;

fn axis_rotation(axis: usize, angle: f64) -> DQuat {
    match axis {
        0 => DQuat::from_rotation_x(angle),
        1 => DQuat::from_rotation_y(angle),
        _ => DQuat::from_rotation_z(angle),
    }
}

/// `angles` (x, y, z, radians) applied in `order`: the first axis first.
fn compose(order: AxisOrder, angles: [f64; 3]) -> DQuat {
    let [a, b, c] = order.0;
    axis_rotation(c, angles[c]) * axis_rotation(b, angles[b]) * axis_rotation(a, angles[a])
}

fn vec3(v: [f64; 3]) -> DVec3 {
    DVec3::new(v[0], v[1], v[2])
}

fn scaled(v: DVec3, scale: f64) -> Result<Vec3> {
    let out = (v * scale).as_vec3();
    if out.is_finite() {
        Ok(out)
    } else {
        Err(MotionError::Invalid(format!(
            "a length of {v} is out of range once scaled"
        )))
    }
}

/// The skeleton of `asf`, lengths × `scale`.
pub fn skeleton(asf: &Asf, scale: f32) -> Result<Skeleton> {
    let scale = f64::from(scale);
    let bone_vec = |i: usize| vec3(asf.bones[i].direction) * asf.bones[i].length;
    let mut has_child = vec![false; asf.bones.len()];
    for b in &asf.bones {
        if let Some(p) = b.parent {
            has_child[p] = true;
        }
    }
    let mut joints = Vec::with_capacity(asf.bones.len() + 1);
    joints.push(Joint {
        name: "root".into(),
        parent: None,
        offset: scaled(vec3(asf.root.position), scale)?,
        channels: vec![
            Channel::Xposition,
            Channel::Yposition,
            Channel::Zposition,
            Channel::Zrotation,
            Channel::Yrotation,
            Channel::Xrotation,
        ],
        end_site: None,
    });
    for (i, b) in asf.bones.iter().enumerate() {
        let offset = match b.parent {
            Some(p) => scaled(bone_vec(p), scale)?,
            None => Vec3::ZERO,
        };
        let mut channels = Vec::new();
        if b.dof
            .iter()
            .any(|d| matches!(d, Dof::Tx | Dof::Ty | Dof::Tz))
        {
            channels.extend([Channel::Xposition, Channel::Yposition, Channel::Zposition]);
        }
        if b.dof
            .iter()
            .any(|d| matches!(d, Dof::Rx | Dof::Ry | Dof::Rz))
        {
            channels.extend([Channel::Zrotation, Channel::Yrotation, Channel::Xrotation]);
        }
        joints.push(Joint {
            name: b.name.clone(),
            parent: Some(b.parent.map_or(0, |p| p + 1)),
            offset,
            channels,
            end_site: if has_child[i] {
                None
            } else {
                Some(scaled(bone_vec(i), scale)?)
            },
        });
    }
    Skeleton::new(joints)
}

/// The motion of `frames` on the skeleton of `asf`, lengths × `scale`, at
/// [`AMC_FPS`].
pub fn motion(asf: &Asf, frames: &AmcFrames, scale: f32) -> Result<Motion> {
    let skeleton = Arc::new(skeleton(asf, scale)?);
    let layout = Layout::of(asf);
    let scale = f64::from(scale);
    let skel_angle = asf.units.angle.radians();
    let amc_angle = frames.angle.radians();
    let n = asf.bones.len() + 1;

    // Per joint: its axis frame C and C⁻¹; the root's from its orientation.
    let frame_of = |order: AxisOrder, angles: [f64; 3]| {
        let c = compose(order, angles.map(|a| a * skel_angle));
        (c, c.inverse())
    };
    let mut axes = Vec::with_capacity(n);
    axes.push(frame_of(asf.root.axis, asf.root.orientation));
    for b in &asf.bones {
        axes.push(frame_of(b.axis_order, b.axis));
    }
    let order_of = |j: usize| {
        if j == 0 {
            asf.root.axis
        } else {
            asf.bones[j - 1].axis_order
        }
    };
    let dofs_of = |j: usize| -> &[Dof] {
        if j == 0 {
            &asf.root.order
        } else {
            &asf.bones[j - 1].dof
        }
    };

    let mut translations = Vec::with_capacity(frames.frames * n);
    let mut rotations = Vec::with_capacity(frames.frames * n);
    let mut stretch = vec![0.0f64; n];
    for f in 0..frames.frames {
        let row = &frames.values[f * layout.width..(f + 1) * layout.width];
        for (j, s) in stretch.iter_mut().enumerate() {
            *s = 0.0;
            let start = layout.start[j];
            for (k, d) in dofs_of(j).iter().enumerate() {
                if *d == Dof::L {
                    *s = row[start + k];
                }
            }
        }
        for j in 0..n {
            let start = layout.start[j];
            let mut angles = [0.0f64; 3];
            let mut t = [0.0f64; 3];
            let mut has_t = [false; 3];
            for (k, d) in dofs_of(j).iter().enumerate() {
                let v = row[start + k];
                match d {
                    Dof::Rx => angles[0] = v * amc_angle,
                    Dof::Ry => angles[1] = v * amc_angle,
                    Dof::Rz => angles[2] = v * amc_angle,
                    Dof::Tx => (t[0], has_t[0]) = (v, true),
                    Dof::Ty => (t[1], has_t[1]) = (v, true),
                    Dof::Tz => (t[2], has_t[2]) = (v, true),
                    Dof::L => {}
                }
            }
            let (c, c_inv) = axes[j];
            let m = compose(order_of(j), angles);
            let q = (c * m * c_inv).normalize().as_quat();
            let translation = if j == 0 {
                let p = asf.root.position;
                let root = DVec3::new(
                    if has_t[0] { t[0] } else { p[0] },
                    if has_t[1] { t[1] } else { p[1] },
                    if has_t[2] { t[2] } else { p[2] },
                );
                scaled(root, scale)?
            } else {
                let bone = &asf.bones[j - 1];
                let base = match bone.parent {
                    Some(p) => {
                        let pb = &asf.bones[p];
                        vec3(pb.direction) * (pb.length + stretch[p + 1])
                    }
                    None => DVec3::ZERO,
                };
                scaled(base + c * vec3(t), scale)?
            };
            if !q.is_finite() {
                return Err(MotionError::Invalid(format!(
                    "frame {}: bone '{}' has an angle out of range",
                    f + 1,
                    skeleton.joints[j].name
                )));
            }
            translations.push(translation);
            rotations.push(q);
        }
    }
    Motion::new(skeleton, AMC_FPS, translations, rotations)
}
