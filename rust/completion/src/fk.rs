//! Forward kinematics of the canonical skeleton on burn tensors, so that the
//! network is scored on joint positions while bone lengths hold by
//! construction.
//!
//! Rotation matrices act on column vectors; their columns are the rotated
//! axes. The 6D representation is the first two columns (as
//! [`phasemp_motion::rotation::to_6d`]).

use burn::prelude::*;
use phasemp_motion::retarget::canonical;

use crate::features::OUTPUT;
use crate::observed::JOINTS;

/// Gram–Schmidt of 6D vectors into rotation matrices.
///
/// # Shapes
/// `six`: `[N, J, 6]` → `[N, J, 3, 3]` (`[.., row, column]`).
pub fn matrices_from_6d(six: Tensor<3>) -> Tensor<4> {
    let eps = 1e-6;
    let a = six.clone().narrow(2, 0, 3);
    let b = six.narrow(2, 3, 3);
    let x = a.clone() / (a.powi_scalar(2).sum_dim(2).sqrt() + eps);
    let b = b.clone() - x.clone() * (x.clone() * b).sum_dim(2);
    let y = b.clone() / (b.powi_scalar(2).sum_dim(2).sqrt() + eps);
    let z = x.clone().cross(y.clone(), 2);
    Tensor::stack(vec![x, y, z], 3)
}

/// The skeleton's rest offsets and parents, for [`Kinematics::positions`].
#[derive(Clone, Debug)]
pub struct Kinematics {
    offsets: Vec<[f32; 3]>,
    parents: Vec<Option<usize>>,
}

impl Default for Kinematics {
    fn default() -> Self {
        Kinematics::canonical()
    }
}

impl Kinematics {
    pub fn canonical() -> Kinematics {
        let s = canonical::skeleton();
        Kinematics {
            offsets: s.joints.iter().map(|j| j.offset.to_array()).collect(),
            parents: s.joints.iter().map(|j| j.parent).collect(),
        }
    }

    /// Global joint positions of poses in [`OUTPUT`] layout.
    ///
    /// # Shapes
    /// `pose`: `[N, OUTPUT]` (Hips position, then 6D per joint) →
    /// (positions `[N, J, 3]` metres, local rotation matrices `[N, J, 3, 3]`).
    pub fn positions(&self, pose: Tensor<2>) -> (Tensor<3>, Tensor<4>) {
        let [n, width] = pose.dims();
        debug_assert_eq!(width, OUTPUT);
        let root = pose.clone().narrow(1, 0, 3); // [N, 3]
        let local = matrices_from_6d(pose.narrow(1, 3, 6 * JOINTS).reshape([n, JOINTS, 6]));
        let mut globals: Vec<Tensor<3>> = Vec::with_capacity(JOINTS); // [N, 3, 3] each
        let mut points: Vec<Tensor<2>> = Vec::with_capacity(JOINTS); // [N, 3] each
        for j in 0..JOINTS {
            let l = local.clone().narrow(1, j, 1).reshape([n, 3, 3]);
            match self.parents[j] {
                None => {
                    globals.push(l);
                    points.push(root.clone());
                }
                Some(p) => {
                    let g = globals[p].clone();
                    // G_p · L: [N, r, k, 1] · [N, 1, k, c] summed over k.
                    let gl = (g.clone().unsqueeze_dim::<4>(3) * l.unsqueeze_dim::<4>(1))
                        .sum_dim(2)
                        .reshape([n, 3, 3]);
                    let o = Tensor::<1>::from_floats(self.offsets[j], &pose_device(&g))
                        .reshape([1, 1, 3]);
                    let step = (g * o).sum_dim(2).reshape([n, 3]);
                    points.push(points[p].clone() + step);
                    globals.push(gl);
                }
            }
        }
        (Tensor::stack(points, 1), local)
    }
}

fn pose_device(t: &Tensor<3>) -> Device {
    t.device()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::pose_values;
    use glam::{Quat, Vec3};
    use phasemp_motion::Motion;

    #[test]
    fn tensor_fk_matches_the_motion_crate() {
        let device = phasemp_pae::default_device();
        let mut m = Motion::rest(canonical::skeleton(), 30.0, 3);
        for f in 0..3 {
            m.translations[f * JOINTS] = Vec3::new(0.1 * f as f32, 0.9, -0.2);
            for j in 0..JOINTS {
                m.rotations[f * JOINTS + j] = Quat::from_euler(
                    glam::EulerRot::ZXY,
                    0.1 * j as f32,
                    0.3 - 0.05 * f as f32,
                    0.2 * (j % 3) as f32,
                );
            }
        }
        let pose = pose_values(&m);
        let t = Tensor::<2>::from_data(TensorData::new(pose, [3, OUTPUT]), &device);
        let (p, _) = Kinematics::canonical().positions(t);
        let got: Vec<f32> = p.into_data().try_into_vec::<f32>().unwrap();
        let want = m.global_positions();
        for (i, w) in want.iter().enumerate() {
            let g = Vec3::new(got[3 * i], got[3 * i + 1], got[3 * i + 2]);
            assert!(
                (g - *w).length() < 1e-5,
                "joint {}: {g} against {w}",
                i % JOINTS
            );
        }
    }
}
