//! The energies of stage 3 (seed Eq. 1) on a rollout, with their gradients
//! written into [`Gradients`] for [`crate::kernels::Unroll::backward`].
//!
//! Units: distances are measured in centimetres (`(Δ / 1 cm)²`), so that an
//! energy of 1 is a 1 cm error at one joint of one frame.
//!
//! | term | what |
//! |---|---|
//! | `obs` | `Σ w_{t,j}·|p_{t,j} − o_{t,j}|²` over observed world positions |
//! | `rotation` | `Σ w_t·|r_t − r̂_t|²` over the 6D rotation slices of frames with full poses |
//! | `prior` | `−log p(z_t | x_{t−1}, P_t)` up to a constant: `½ Σ ((z − μ)²/σ² + log σ²)` |
//! | `smooth` | `Σ |p_{t+1} − 2p_t + p_{t−1}|²` (world positions) |
//! | `contact` | `Σ c_t·|horizontal toe velocity|²`, `c_t` the predicted contact probability (held fixed) |
//! | `ground` | `Σ max(0, planted height − toe height)²` |
//! | `phase` | `Σ |P_t − P̂_t|²`: the phase features the rollout reads against stage 2's (normalised units) |
//! | `keypoints` | `Σ c_{t,j}·|π(p_{t,j}) − k_{t,j}|²` over 2D keypoints (pixels², `π` the camera) |

use glam::{Vec2, Vec3};
use phasemp_eval::camera::Camera;
use phasemp_motion::retarget::canonical;
use phasemp_prior::state::{
    CONTACT_JOINTS, JOINTS, LOCAL_ROTATIONS, PLANTED_TOE_HEIGHT, ROOT_ROTATION,
};
use phasemp_prior::stats::NormStats;

use crate::kernels::{FrozenPrior, Gradients, Unroll};

/// Centimetres per metre: positions are compared in centimetres.
const CM: f32 = 100.0;
/// The rotation slices (root rotation in the heading frame, then the 20 local rotations), 6D each.
pub const ROTATIONS: std::ops::Range<usize> = ROOT_ROTATION.start..LOCAL_ROTATIONS.end;

/// What is observed of a clip of `frames` frames (world space, canonical skeleton).
#[derive(Clone, Debug, Default)]
pub struct Observations {
    /// `[frames * JOINTS]` target positions, metres.
    pub positions: Vec<Vec3>,
    /// `[frames * JOINTS]` weights (0: not observed).
    pub weights: Vec<f32>,
    /// `[frames * 126]` rotation slices (raw state units) of frames with a full pose…
    pub rotations: Vec<f32>,
    /// …and `[frames]` their weights (0: no pose).
    pub rotation_weights: Vec<f32>,
    /// 2D keypoints seen by a camera (video), if any.
    pub keypoints: Option<Keypoints>,
}

/// 2D keypoints of the canonical joints and the camera that saw them.
#[derive(Clone, Debug)]
pub struct Keypoints {
    /// `[frames * JOINTS]` pixels (`u` right, `v` down).
    pub points: Vec<Vec2>,
    /// `[frames * JOINTS]` confidences in `[0, 1]` (0: not seen).
    pub confidence: Vec<f32>,
    pub camera: Camera,
}

impl Observations {
    /// No observation at all over `frames` frames (fill in what is seen).
    pub fn empty(frames: usize) -> Observations {
        Observations {
            positions: vec![Vec3::ZERO; frames * JOINTS],
            weights: vec![0.0; frames * JOINTS],
            rotations: vec![0.0; frames * ROTATIONS.len()],
            rotation_weights: vec![0.0; frames],
            keypoints: None,
        }
    }
}

impl Observations {
    pub fn frames(&self) -> usize {
        self.positions.len() / JOINTS
    }
}

/// Weights of the energy terms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weights {
    pub obs: f32,
    pub rotation: f32,
    pub prior: f32,
    pub smooth: f32,
    pub contact: f32,
    pub ground: f32,
    pub phase: f32,
    /// Per px² of 2D keypoint error.
    pub keypoints: f32,
}

/// The value of each term (weighted) at one iterate.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Terms {
    pub obs: f64,
    pub rotation: f64,
    pub prior: f64,
    pub smooth: f64,
    pub contact: f64,
    pub ground: f64,
    pub phase: f64,
    pub keypoints: f64,
    /// Collocation's `ρ·Σ |x̂_t − x_t|²` (the prior's prediction against the free state).
    pub dynamics: f64,
}

impl Terms {
    pub fn total(&self) -> f64 {
        self.obs
            + self.rotation
            + self.prior
            + self.smooth
            + self.contact
            + self.ground
            + self.phase
            + self.keypoints
            + self.dynamics
    }
}

fn toes() -> [usize; 2] {
    CONTACT_JOINTS.map(|n| canonical::index_of(n).expect("canonical skeleton has the toes"))
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

/// Evaluates every term on the last forward pass of `u` (frames `0..=u.steps`
/// against `obs` frames `first..`), and writes their gradients into `g`
/// (cleared first). `z`: `[steps * latent]`; `phase`, `phase_target`:
/// `[(steps+1) * phase_features]` (normalised; frame 0's is not scored).
#[allow(clippy::too_many_arguments)]
pub fn evaluate(
    u: &Unroll,
    net: &FrozenPrior,
    stats: &NormStats,
    obs: &Observations,
    first: usize,
    z: &[f32],
    phase: &[f32],
    phase_target: &[f32],
    w: &Weights,
    g: &mut Gradients,
) -> Terms {
    g.clear();
    let (t_max, sd, l, c) = (u.steps, net.state_dim(), net.latent(), net.contacts());
    let mut terms = Terms::default();
    let cm2 = CM * CM;
    // Observations.
    for t in 0..=t_max {
        let o = first + t;
        for j in 0..JOINTS {
            let k = o * JOINTS + j;
            let wt = obs.weights[k];
            if wt > 0.0 {
                let d = u.world[t * JOINTS + j] - obs.positions[k];
                terms.obs += (w.obs * wt * cm2 * d.length_squared()) as f64;
                g.world[t * JOINTS + j] += d * (2.0 * w.obs * wt * cm2);
            }
        }
        if let Some(kp) = obs.keypoints.as_ref().filter(|_| w.keypoints > 0.0) {
            for j in 0..JOINTS {
                let k = o * JOINTS + j;
                let c = kp.confidence[k];
                if c > 0.0 {
                    if let Some((r, gp)) =
                        reprojection(&kp.camera, u.world[t * JOINTS + j], kp.points[k])
                    {
                        terms.keypoints += (w.keypoints * c * r.length_squared()) as f64;
                        g.world[t * JOINTS + j] += gp * (w.keypoints * c);
                    }
                }
            }
        }
        let wr = obs.rotation_weights.get(o).copied().unwrap_or(0.0);
        if wr > 0.0 && w.rotation > 0.0 {
            let n = ROTATIONS.len();
            for (i, s) in ROTATIONS.enumerate() {
                let d = u.raw[t * sd + s] - obs.rotations[o * n + i];
                terms.rotation += (w.rotation * wr * d * d) as f64;
                g.states[t * sd + s] += 2.0 * w.rotation * wr * d * stats.state_std[s];
            }
        }
    }
    // Prior.
    for t in 1..=t_max {
        let (mean, log_var) = u.prior(t);
        for k in 0..l {
            let i = (t - 1) * l + k;
            let inv = (-log_var[k]).exp();
            let d = z[i] - mean[k];
            terms.prior += (0.5 * w.prior * (d * d * inv + log_var[k])) as f64;
            g.z[i] += w.prior * d * inv;
            g.mean[i] -= w.prior * d * inv;
            g.log_var[i] += 0.5 * w.prior * (1.0 - d * d * inv);
        }
    }
    // Phase: stay near stage 2's phase.
    let p = net.phase_features();
    if w.phase > 0.0 && p > 0 {
        for i in p..(t_max + 1) * p {
            let d = phase[i] - phase_target[i];
            terms.phase += (w.phase * d * d) as f64;
            g.phase[i] += 2.0 * w.phase * d;
        }
    }
    // Smoothness: second differences of world positions.
    if w.smooth > 0.0 {
        for t in 1..t_max {
            for j in 0..JOINTS {
                let (a, b, cc) = ((t - 1) * JOINTS + j, t * JOINTS + j, (t + 1) * JOINTS + j);
                let acc = u.world[cc] - 2.0 * u.world[b] + u.world[a];
                terms.smooth += (w.smooth * cm2 * acc.length_squared()) as f64;
                let ga = acc * (2.0 * w.smooth * cm2);
                g.world[a] += ga;
                g.world[b] -= 2.0 * ga;
                g.world[cc] += ga;
            }
        }
    }
    // Contacts and ground.
    for (ci, &toe) in toes().iter().enumerate() {
        for t in 0..=t_max {
            let k = t * JOINTS + toe;
            if w.contact > 0.0 && t >= 1 {
                let p = sigmoid(u.logits(t)[ci.min(c - 1)]);
                let v = u.world[k] - u.world[k - JOINTS];
                let v = Vec3::new(v.x, 0.0, v.z);
                terms.contact += (w.contact * p * cm2 * v.length_squared()) as f64;
                let gv = v * (2.0 * w.contact * p * cm2);
                g.world[k] += gv;
                g.world[k - JOINTS] -= gv;
            }
            let below = PLANTED_TOE_HEIGHT - u.world[k].y;
            if w.ground > 0.0 && below > 0.0 {
                terms.ground += (w.ground * cm2 * below * below) as f64;
                g.world[k].y -= 2.0 * w.ground * cm2 * below;
            }
        }
    }
    terms
}

/// The pixel residual `π(p) − k` of a world point and the gradient of its
/// squared length with respect to `p`; `None` when the point is not in front
/// of the camera.
pub fn reprojection(camera: &Camera, p: Vec3, observed: Vec2) -> Option<(Vec2, Vec3)> {
    let c = camera.to_camera(p);
    let d = -c.z;
    if d <= 1e-3 {
        return None;
    }
    let f = camera.focal;
    let u = camera.principal.x + f * c.x / d;
    let v = camera.principal.y - f * c.y / d;
    let r = Vec2::new(u, v) - observed;
    // ∂u/∂c = (f/d, 0, f·x/d²), ∂v/∂c = (0, −f/d, −f·y/d²).
    let du = Vec3::new(f / d, 0.0, f * c.x / (d * d));
    let dv = Vec3::new(0.0, -f / d, -f * c.y / (d * d));
    let g_cam = (du * r.x + dv * r.y) * 2.0;
    Some((r, camera.rotation * g_cam))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reprojection_gradient_matches_finite_differences() {
        let cam = Camera::benchmark();
        let p = Vec3::new(0.3, 1.0, 0.5);
        let k = Vec2::new(1000.0, 600.0);
        let (_, g) = reprojection(&cam, p, k).unwrap();
        let e = |p: Vec3| reprojection(&cam, p, k).unwrap().0.length_squared() as f64;
        for axis in 0..3 {
            let mut d = Vec3::ZERO;
            d[axis] = 1e-3;
            let fd = (e(p + d) - e(p - d)) / 2e-3;
            assert!(
                (fd - g[axis] as f64).abs() < 1e-2 * fd.abs().max(1.0),
                "axis {axis}: {fd} vs {}",
                g[axis]
            );
        }
        assert!(reprojection(&cam, Vec3::new(0.0, 1.2, 9.0), k).is_none());
    }
}
