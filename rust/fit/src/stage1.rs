//! Stage 1 (seed D.1): the motion fitted to the observations with
//! smoothness only, no prior. Alone it is the `stage1` baseline; the full
//! fit starts stage 2 from it.
//!
//! Variables, per frame: the root's world position (metres), the root's
//! rotation and every joint's local rotation (unit quaternions, moved by
//! Adam steps on a rotation vector in the joint's own frame). The canonical
//! skeleton's bone offsets stay fixed.
//!
//! Energy (centimetres and pixels, as stage 3's):
//! * 3D positions: `Σ w_{t,j}·|p_{t,j} − o_{t,j}|²` (cm²);
//! * 2D keypoints: `Σ c_{t,j}·|π(p_{t,j}) − k_{t,j}|²` (px²);
//! * smoothness: `λ·Σ |p_{t+1,j} − 2p_{t,j} + p_{t−1,j}|²` (cm²).
//!
//! Schedule: the root alone for `root_iterations` (the seed: 30), then
//! everything for `body_iterations` (70). Frames where nothing is observed
//! are filled by interpolating their neighbours' fitted poses (root LERP,
//! local SLERP) after each part, so a gap starts from the poses around it.
//! Limbs that nothing observes in the whole window (no position, no keypoint
//! on the joint or below it — the legs of `occlusion/lowerbody`) have no
//! gradient but smoothness, so they would hang from whatever tilt the root
//! takes to fit the spine; after each part they are set standing instead:
//! the rest pose turned by the heading (yaw) of the joint they hang from,
//! straight below it whatever its pitch and roll (see [`stand_unseen`]).
//!
//! The gradient of a joint's rotation is the torque of the position
//! gradients of its descendants about it: for a world-axis rotation at joint
//! `j`, `∂E/∂ω = Σ_{k below j} (p_k − p_j) × ∂E/∂p_k`, summed from the leaves
//! up in one pass.

use glam::{Quat, Vec2, Vec3};
use phasemp_eval::baselines::interp_motion;
use phasemp_motion::retarget::canonical;
use phasemp_motion::{Motion, Skeleton};
use phasemp_prior::state::JOINTS;

use crate::control::Control;
use crate::energy::{reprojection, Keypoints, Observations};
use crate::error::{FitError, Result};
use crate::optim::adam::Adam;

/// Centimetres per metre.
const CM: f32 = 100.0;

/// Settings of stage 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stage1Config {
    /// Iterations on the root's position and rotation alone (the seed: 30)…
    pub root_iterations: usize,
    /// …then on every rotation too (70).
    pub body_iterations: usize,
    /// Weight of the 3D position term (per cm²).
    pub position_weight: f32,
    /// Weight of the 2D keypoint term (per px²).
    pub keypoint_weight: f32,
    /// Weight of the smoothness term (per cm² of second difference).
    pub smooth_weight: f32,
    /// Adam step of the root position, metres.
    pub translation_rate: f32,
    /// Adam step of the rotations, radians.
    pub rotation_rate: f32,
}

impl Default for Stage1Config {
    fn default() -> Stage1Config {
        Stage1Config {
            root_iterations: 30,
            body_iterations: 70,
            position_weight: 1.0,
            keypoint_weight: 1.0,
            smooth_weight: 0.1,
            translation_rate: 0.01,
            rotation_rate: 0.05,
        }
    }
}

/// The stage-1 energy of one iterate, by term.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stage1Terms {
    pub positions: f64,
    pub keypoints: f64,
    pub smooth: f64,
}

impl Stage1Terms {
    pub fn total(&self) -> f64 {
        self.positions + self.keypoints + self.smooth
    }
}

/// Which frames see anything: a 3D position with weight > 0 or a keypoint
/// with confidence > 0.
pub fn observed_frames(obs: &Observations) -> Vec<bool> {
    let frames = obs.frames();
    (0..frames)
        .map(|t| {
            let range = t * JOINTS..(t + 1) * JOINTS;
            obs.weights[range.clone()].iter().any(|w| *w > 0.0)
                || obs
                    .keypoints
                    .as_ref()
                    .is_some_and(|k| k.confidence[range].iter().any(|c| *c > 0.0))
        })
        .collect()
}

/// `motion` has `obs.frames()` frames on a skeleton of [`JOINTS`] joints.
fn check_shapes(motion: &Motion, obs: &Observations) -> Result<()> {
    if obs.frames() != motion.frames() || motion.joints() != JOINTS {
        return Err(FitError::Input(format!(
            "stage 1: {} observed frames for a motion of {} frames and {} joints",
            obs.frames(),
            motion.frames(),
            motion.joints()
        )));
    }
    Ok(())
}

/// Fits `init` (canonical skeleton, `obs.frames()` frames) to `obs`. The
/// result keeps `init`'s skeleton, frame rate and bone offsets.
pub fn fit(
    init: &Motion,
    obs: &Observations,
    config: &Stage1Config,
    control: &mut Control,
) -> Result<(Motion, Stage1Terms)> {
    check_shapes(init, obs)?;
    let observed = observed_frames(obs);
    if !observed.iter().any(|o| *o) {
        return Err(FitError::Input(
            "nothing is observed: no position has a weight and no keypoint a confidence".into(),
        ));
    }
    let unseen = unseen_joints(obs, &init.skeleton);
    let mut motion = fill_unobserved(init, &observed)?;
    stand_unseen(&mut motion, &unseen);
    let mut solver = Solver::new(&motion, config);
    let total = config.root_iterations + config.body_iterations;
    for it in 0..total {
        control.tick(it, total)?;
        let body = it >= config.root_iterations;
        if it == config.root_iterations {
            motion = fill_unobserved(&motion, &observed)?;
            stand_unseen(&mut motion, &unseen);
            solver.reset();
        }
        solver.step(&mut motion, obs, config, body);
    }
    let mut motion = fill_unobserved(&motion, &observed)?;
    stand_unseen(&mut motion, &unseen);
    let terms = Solver::new(&motion, config).energy(&motion, obs, config);
    control.tick(total, total)?;
    Ok((motion, terms))
}

/// Refines `start` (canonical skeleton, `obs.frames()` frames), a motion that
/// already fills what is unobserved (the completion network's), towards
/// `obs`: every rotation and the root move from the first iteration, for
/// `config.body_iterations`; unlike [`fit`] nothing is re-filled or set
/// standing, and the rotations of limbs nothing observes at or below them
/// ([`unseen_joints`]) stay as they are: they follow their parents, so the
/// start's legs under a refined spine keep their steps.
pub fn refine(
    start: &Motion,
    obs: &Observations,
    config: &Stage1Config,
    control: &mut Control,
) -> Result<(Motion, Stage1Terms)> {
    check_shapes(start, obs)?;
    let mut motion = start.clone();
    let mut solver = Solver::new(&motion, config);
    for (j, unseen) in unseen_joints(obs, &start.skeleton).into_iter().enumerate() {
        solver.frozen[j] = unseen;
    }
    let total = config.body_iterations;
    for it in 0..total {
        control.tick(it, total)?;
        solver.step(&mut motion, obs, config, true);
    }
    let terms = solver.energy(&motion, obs, config);
    control.tick(total, total)?;
    Ok((motion, terms))
}

/// Per joint: nothing observes it or any joint below it in any frame (no
/// position weight, no keypoint confidence).
pub fn unseen_joints(obs: &Observations, skeleton: &Skeleton) -> Vec<bool> {
    let frames = obs.frames();
    let mut seen: Vec<bool> = (0..JOINTS)
        .map(|j| {
            (0..frames).any(|t| {
                let k = t * JOINTS + j;
                obs.weights[k] > 0.0
                    || obs
                        .keypoints
                        .as_ref()
                        .is_some_and(|kp| kp.confidence[k] > 0.0)
            })
        })
        .collect();
    // Parents come before their children: a child's sight reaches its parent.
    for j in (1..JOINTS).rev() {
        if seen[j] {
            if let Some(p) = skeleton.parent(j) {
                seen[p] = true;
            }
        }
    }
    seen.iter().map(|s| !s).collect()
}

/// Puts every limb that `unseen` marks in the rest pose, turned by the heading
/// of the joint it hangs from: at the top of such a limb the global rotation
/// becomes the yaw part of the parent's (the rest pose faces +Z), below it
/// every local rotation becomes the identity. The root is never changed.
pub fn stand_unseen(motion: &mut Motion, unseen: &[bool]) {
    if !unseen.iter().any(|u| *u) {
        return;
    }
    let n = motion.joints();
    let parents: Vec<Option<usize>> = (0..n).map(|j| motion.skeleton.parent(j)).collect();
    let mut globals = vec![Quat::IDENTITY; n];
    for t in 0..motion.frames() {
        let base = t * n;
        for j in 0..n {
            let Some(p) = parents[j] else {
                globals[j] = motion.rotations[base];
                continue;
            };
            if unseen[j] {
                motion.rotations[base + j] = if unseen[p] {
                    Quat::IDENTITY
                } else {
                    let forward = globals[p] * Vec3::Z;
                    let heading = if forward.x.abs() + forward.z.abs() > 1e-6 {
                        forward.x.atan2(forward.z)
                    } else {
                        0.0
                    };
                    (globals[p].inverse() * Quat::from_rotation_y(heading)).normalize()
                };
            }
            globals[j] = globals[p] * motion.rotations[base + j];
        }
    }
}

/// Replaces the poses of unobserved frames by interpolation between the
/// nearest observed ones (constant beyond the first and last).
fn fill_unobserved(motion: &Motion, observed: &[bool]) -> Result<Motion> {
    if observed.iter().all(|o| *o) {
        return Ok(motion.clone());
    }
    interp_motion(motion, observed).map_err(|e| FitError::Input(format!("stage 1: {e}")))
}

/// Scratch space and optimiser state, allocated once per fit.
struct Solver {
    parents: Vec<Option<usize>>,
    offsets: Vec<Vec3>,
    /// Per frame and joint: world rotations and positions of the current iterate.
    globals: Vec<Quat>,
    world: Vec<Vec3>,
    /// Gradients with respect to world positions…
    grad_world: Vec<Vec3>,
    /// …and the flat parameter gradient: `[frames * 3]` root position, then
    /// `[frames * JOINTS * 3]` rotation vectors (local frames).
    grad: Vec<f32>,
    step: Vec<f32>,
    free: Vec<bool>,
    /// Per joint: its rotation stays as it is (joints nothing observes, when refining).
    frozen: [bool; JOINTS],
    adam_translation: Adam,
    adam_rotation: Adam,
}

impl Solver {
    fn new(motion: &Motion, config: &Stage1Config) -> Solver {
        let n = motion.frames() * JOINTS;
        let skeleton = &motion.skeleton;
        Solver {
            parents: (0..JOINTS).map(|j| skeleton.parent(j)).collect(),
            offsets: (0..JOINTS).map(|j| motion.translation(0, j)).collect(),
            globals: vec![Quat::IDENTITY; n],
            world: vec![Vec3::ZERO; n],
            grad_world: vec![Vec3::ZERO; n],
            grad: vec![0.0; n * 3],
            step: vec![0.0; n * 3],
            free: vec![true; n * 3],
            frozen: [false; JOINTS],
            adam_translation: Adam::new(motion.frames() * 3, config.translation_rate),
            adam_rotation: Adam::new(n * 3, config.rotation_rate),
        }
    }

    fn reset(&mut self) {
        self.adam_translation.reset();
        self.adam_rotation.reset();
    }

    fn forward(&mut self, motion: &Motion) {
        for t in 0..motion.frames() {
            let base = t * JOINTS;
            for j in 0..JOINTS {
                let local = motion.rotations[base + j];
                match self.parents[j] {
                    None => {
                        self.globals[base + j] = local;
                        self.world[base + j] = motion.translations[base + j];
                    }
                    Some(p) => {
                        self.globals[base + j] = self.globals[base + p] * local;
                        self.world[base + j] =
                            self.world[base + p] + self.globals[base + p] * self.offsets[j];
                    }
                }
            }
        }
    }

    /// Energy of the last forward pass; position gradients into `grad_world`.
    fn gradients(&mut self, obs: &Observations, config: &Stage1Config) -> Stage1Terms {
        let frames = obs.frames();
        let mut terms = Stage1Terms::default();
        self.grad_world.fill(Vec3::ZERO);
        let cm2 = CM * CM;
        for (k, &w) in obs.weights.iter().enumerate() {
            if w > 0.0 {
                let d = self.world[k] - obs.positions[k];
                terms.positions += (config.position_weight * w * cm2 * d.length_squared()) as f64;
                self.grad_world[k] += d * (2.0 * config.position_weight * w * cm2);
            }
        }
        if let Some(kp) = &obs.keypoints {
            for (k, &c) in kp.confidence.iter().enumerate() {
                if c > 0.0 {
                    if let Some((r, g)) = reprojection(&kp.camera, self.world[k], kp.points[k]) {
                        let w = config.keypoint_weight * c;
                        terms.keypoints += (w * r.length_squared()) as f64;
                        self.grad_world[k] += g * w;
                    }
                }
            }
        }
        if config.smooth_weight > 0.0 {
            for t in 1..frames.saturating_sub(1) {
                for j in 0..JOINTS {
                    let (a, b, c) = ((t - 1) * JOINTS + j, t * JOINTS + j, (t + 1) * JOINTS + j);
                    let acc = self.world[c] - 2.0 * self.world[b] + self.world[a];
                    terms.smooth += (config.smooth_weight * cm2 * acc.length_squared()) as f64;
                    let g = acc * (2.0 * config.smooth_weight * cm2);
                    self.grad_world[a] += g;
                    self.grad_world[b] -= 2.0 * g;
                    self.grad_world[c] += g;
                }
            }
        }
        terms
    }

    fn energy(
        &mut self,
        motion: &Motion,
        obs: &Observations,
        config: &Stage1Config,
    ) -> Stage1Terms {
        self.forward(motion);
        self.gradients(obs, config)
    }

    /// One Adam step; rotations only when `body` (the root's always).
    fn step(
        &mut self,
        motion: &mut Motion,
        obs: &Observations,
        config: &Stage1Config,
        body: bool,
    ) -> Stage1Terms {
        let terms = self.energy(motion, obs, config);
        let frames = motion.frames();
        let mut root = vec![0.0f32; frames * 3];
        // Sums of the position gradients below each joint (S) and of their
        // moments about the origin (M), from the leaves up.
        let mut sum = [Vec3::ZERO; JOINTS];
        let mut moment = [Vec3::ZERO; JOINTS];
        for t in 0..frames {
            let base = t * JOINTS;
            for j in 0..JOINTS {
                sum[j] = self.grad_world[base + j];
                moment[j] = self.world[base + j].cross(self.grad_world[base + j]);
            }
            for j in (0..JOINTS).rev() {
                let torque = moment[j] - self.world[base + j].cross(sum[j]);
                let local = self.globals[base + j].inverse() * torque;
                self.grad[(base + j) * 3..(base + j) * 3 + 3].copy_from_slice(&local.to_array());
                if let Some(p) = self.parents[j] {
                    let (s, m) = (sum[j], moment[j]);
                    sum[p] += s;
                    moment[p] += m;
                }
            }
            root[t * 3..t * 3 + 3].copy_from_slice(&sum[0].to_array());
        }
        // Root position.
        let mut position: Vec<f32> = (0..frames)
            .flat_map(|t| motion.translations[t * JOINTS].to_array())
            .collect();
        self.adam_translation.step(&mut position, &root, None);
        for t in 0..frames {
            motion.translations[t * JOINTS] = Vec3::from_slice(&position[t * 3..t * 3 + 3]);
        }
        // Rotations: steps from zero on rotation vectors, applied on the right.
        for (i, f) in self.free.iter_mut().enumerate() {
            let j = (i / 3) % JOINTS;
            *f = (body || j == 0) && !self.frozen[j];
        }
        self.step.fill(0.0);
        self.adam_rotation
            .step(&mut self.step, &self.grad, Some(&self.free));
        for (k, q) in motion.rotations.iter_mut().enumerate() {
            let v = Vec3::from_slice(&self.step[k * 3..k * 3 + 3]);
            if v != Vec3::ZERO {
                *q = (*q * Quat::from_scaled_axis(v)).normalize();
            }
        }
        terms
    }
}

/// A first guess for a motion seen only through `obs`: the rest pose with the
/// root placed at the observed Hips (3D) or at the Hips' keypoint
/// back-projected to the subject's distance (2D, see [`subject_depths`]),
/// turned, per frame, to the best of 16 headings.
pub fn initial_guess(obs: &Observations, fps: f32) -> Result<Motion> {
    let frames = obs.frames();
    let skeleton = canonical::skeleton();
    let mut motion = Motion::rest(skeleton.clone(), fps, frames);
    let rest = skeleton.rest_positions();
    let hips_rest = rest[0];
    let observed = observed_frames(obs);
    let depths = match &obs.keypoints {
        Some(kp) => Some(subject_depths(kp, &rest)?),
        None => None,
    };
    for t in 0..frames {
        if !observed[t] {
            continue;
        }
        let range = t * JOINTS..(t + 1) * JOINTS;
        let root = match (&obs.keypoints, &depths) {
            (Some(kp), Some(depths)) if obs.weights[range.clone()].iter().all(|w| *w == 0.0) => {
                back_project(kp, t, depths[t])
            }
            _ => {
                let w = &obs.weights[range.clone()];
                let p = &obs.positions[range.clone()];
                if w[0] > 0.0 {
                    Some(p[0])
                } else {
                    // The mean of what is seen, less the rest pose's mean of the same joints.
                    let (mut s, mut r, mut n) = (Vec3::ZERO, Vec3::ZERO, 0.0);
                    for j in 0..JOINTS {
                        if w[j] > 0.0 {
                            s += p[j];
                            r += rest[j] - hips_rest;
                            n += 1.0;
                        }
                    }
                    (n > 0.0).then(|| (s - r) / n)
                }
            }
        };
        let Some(root) = root else { continue };
        let mut best = (f64::INFINITY, Quat::IDENTITY);
        for k in 0..16 {
            let yaw = Quat::from_rotation_y(k as f32 * std::f32::consts::TAU / 16.0);
            let mut e = 0.0f64;
            for j in 0..JOINTS {
                let p = root + yaw * (rest[j] - hips_rest);
                let i = t * JOINTS + j;
                if obs.weights[i] > 0.0 {
                    e += (obs.weights[i] * (p - obs.positions[i]).length_squared()) as f64;
                }
                if let Some(kp) = &obs.keypoints {
                    if kp.confidence[i] > 0.0 {
                        if let Some(pix) = kp.camera.project(p) {
                            e += (kp.confidence[i] * (pix - kp.points[i]).length_squared()) as f64;
                        }
                    }
                }
            }
            if e < best.0 {
                best = (e, yaw);
            }
        }
        motion.translations[t * JOINTS] = root;
        motion.rotations[t * JOINTS] = best.1;
    }
    Ok(motion)
}

/// The subject's distance from the camera per frame, metres. Where a foot is
/// seen, its keypoint's ray meets the ground (the ankle's rest height above
/// `y = 0`); other frames take the median of those. When no foot is ever
/// seen, the Hips–Head span's pixel length against its rest length gives one
/// distance for all frames (an upright subject).
///
/// # Errors
/// Feet are seen but no foot ray meets the ground in front of the camera
/// (the camera looks away from the ground the subject stands on).
pub fn subject_depths(kp: &Keypoints, rest: &[Vec3]) -> Result<Vec<f32>> {
    let frames = kp.points.len() / JOINTS;
    let feet =
        ["Foot_L", "Foot_R"].map(|n| canonical::index_of(n).expect("canonical skeleton has feet"));
    let cam = &kp.camera;
    let mut per_frame: Vec<Option<f32>> = vec![None; frames];
    let mut feet_seen = false;
    for (t, depth) in per_frame.iter_mut().enumerate() {
        // The lower foot in the image is the one on the ground.
        let lowest = feet
            .iter()
            .map(|&j| t * JOINTS + j)
            .filter(|&k| kp.confidence[k] > 0.0)
            .max_by(|&a, &b| kp.points[a].y.total_cmp(&kp.points[b].y));
        let Some(k) = lowest else { continue };
        feet_seen = true;
        let pix = kp.points[k];
        let dir = cam.rotation
            * Vec3::new(
                (pix.x - cam.principal.x) / cam.focal,
                -(pix.y - cam.principal.y) / cam.focal,
                -1.0,
            );
        let height = canonical::ANKLE_HEIGHT - cam.position.y;
        if dir.y.abs() > 1e-6 {
            let s = height / dir.y;
            if s > 0.0 {
                // `dir` has unit camera depth: the depth is `s`.
                *depth = Some(s);
            }
        }
    }
    let mut found: Vec<f32> = per_frame.iter().flatten().copied().collect();
    if found.is_empty() {
        if feet_seen {
            return Err(FitError::Input(
                "no foot keypoint's ray meets the ground in front of the camera: the subject would stand behind it or                  the camera looks away from the ground; check the camera's position and rotation"
                    .into(),
            ));
        }
        let d = depth_from_size(kp, rest)?;
        return Ok(vec![d; frames]);
    }
    found.sort_by(f32::total_cmp);
    let median = found[found.len() / 2];
    Ok(per_frame.into_iter().map(|d| d.unwrap_or(median)).collect())
}

/// One distance for all frames from the median ratio of the Hips–Head span's
/// rest length and pixel length.
fn depth_from_size(kp: &Keypoints, rest: &[Vec3]) -> Result<f32> {
    let head = canonical::index_of("Head").expect("canonical skeleton has a head");
    let span = (rest[head] - rest[0]).length();
    let frames = kp.points.len() / JOINTS;
    let mut ratios: Vec<f32> = (0..frames)
        .filter_map(|t| {
            let (h, r) = (t * JOINTS + head, t * JOINTS);
            (kp.confidence[h] > 0.0 && kp.confidence[r] > 0.0)
                .then(|| (kp.points[h] - kp.points[r]).length())
                .filter(|pix| *pix > 1.0)
                .map(|pix| kp.camera.focal * span / pix)
        })
        .collect();
    if ratios.is_empty() {
        return Err(FitError::Input(
            "the 2D keypoints show neither a foot nor both the Hips and the Head, so the subject's distance cannot be estimated".into(),
        ));
    }
    ratios.sort_by(f32::total_cmp);
    Ok(ratios[ratios.len() / 2])
}

/// The Hips of frame `t` back-projected to `depth` metres in front of the
/// camera (or, when the Hips are not seen, the mean of the seen keypoints).
fn back_project(kp: &Keypoints, t: usize, depth: f32) -> Option<Vec3> {
    let range = t * JOINTS..(t + 1) * JOINTS;
    let pix = if kp.confidence[t * JOINTS] > 0.0 {
        kp.points[t * JOINTS]
    } else {
        let seen: Vec<Vec2> = kp.points[range.clone()]
            .iter()
            .zip(&kp.confidence[range])
            .filter(|(_, c)| **c > 0.0)
            .map(|(p, _)| *p)
            .collect();
        if seen.is_empty() {
            return None;
        }
        seen.iter().copied().sum::<Vec2>() / seen.len() as f32
    };
    let cam = &kp.camera;
    let local = Vec3::new(
        (pix.x - cam.principal.x) * depth / cam.focal,
        -(pix.y - cam.principal.y) * depth / cam.focal,
        -depth,
    );
    Some(cam.position + cam.rotation * local)
}
