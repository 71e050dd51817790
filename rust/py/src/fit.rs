//! The learned tasks: in-betweening, denoising, fitting 3D positions (gaps,
//! occlusions, sparse trackers) and lifting 2D keypoints, each in either mode
//! of `phasemp_fit::learned` (``mode="fast"``: the completion network alone;
//! ``"quality"``: PhaseMP's stage 3 from its answer and from the classical
//! start, the lower energy kept). Each returns a [`PyFit`].
//!
//! Motions in and out are on the canonical skeleton (`canonical_skeleton()`;
//! `to_canonical` / `retarget` get there) at the model's frame rate (30 fps;
//! `resample` gets there); arrays of joints are in the canonical joint order.

use glam::{Vec2, Vec3};
use phasemp_fit::energy::{Keypoints, Observations};
use phasemp_fit::formats::{coco17_to_canonical, COCO17};
use phasemp_fit::learned::{self, Mode};
use phasemp_fit::stage3::{ClipReport, Schedule};
use phasemp_fit::tasks::{
    self, DenoiseConfig, InbetweenConfig, KeyCurve, ObservedConfig, ObservedTask,
};
use phasemp_fit::FitOutput;
use phasemp_prior::state::JOINTS;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays;
use crate::camera::PyCamera;
use crate::errors::{input, run, Result};
use crate::model::PyModel;
use crate::motion::PyMotion;
use crate::progress::{CancelToken, Progress};

/// The result of a learned task: the motion and per-frame diagnostics.
///
/// * ``motion``: the fitted :class:`Motion` (canonical skeleton, 30 fps);
/// * ``contacts``: ``(F, 2)`` float32 toe contacts (left, right): the
///   prior's probabilities (quality), 1 where a toe is planted (fast);
///   ``(F, 0)`` after ``stage1_only``;
/// * ``phase``: ``(F, P)`` float32 phase features the prior read
///   (normalised; ``P = 0`` in fast mode, for the no-phase model and after
///   ``stage1_only``);
/// * ``clips``: per 90-frame clip of stage 3, a dict of its first frame, frame
///   count, the energy terms at the start and at the result, and whether it
///   diverged (empty in fast mode);
/// * ``start``: where the result came from: ``"network"`` or ``"classical"``
///   (quality: whichever start stage 3 took to the lower energy);
/// * ``network_share``: denoising's share of the network in the answer
///   (1: its own; 0: Butterworth's; between: blended towards the filter's
///   where the network is unsure), ``None`` for other tasks;
/// * ``candidates``: quality mode's starts, a dict each of ``start``,
///   ``energy`` (after stage 3) and ``diverged``;
/// * ``diverged``: True when any clip diverged (its best iterate was kept;
///   the task also raised a ``RuntimeWarning``).
#[pyclass(module = "phasemp._native", name = "Fit", frozen)]
pub struct PyFit {
    out: FitOutput,
}

fn terms_dict<'py>(
    py: Python<'py>,
    t: &phasemp_fit::energy::Terms,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in [
        ("observations", t.obs),
        ("rotations", t.rotation),
        ("keypoints", t.keypoints),
        ("prior", t.prior),
        ("dynamics", t.dynamics),
        ("smoothness", t.smooth),
        ("contact", t.contact),
        ("ground", t.ground),
        ("phase", t.phase),
        ("total", t.total()),
    ] {
        d.set_item(k, v)?;
    }
    Ok(d)
}

fn clip_dict<'py>(py: Python<'py>, c: &ClipReport) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("first_frame", c.first_frame)?;
    d.set_item("frames", c.frames)?;
    d.set_item("initial", terms_dict(py, &c.initial)?)?;
    d.set_item("final", terms_dict(py, &c.best)?)?;
    d.set_item("diverged", c.diverged)?;
    Ok(d)
}

#[pymethods]
impl PyFit {
    #[getter]
    fn motion(&self) -> PyMotion {
        PyMotion::wrap(self.out.motion.clone())
    }

    #[getter]
    fn contacts<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<f32>> {
        arrays::table_to_py(py, self.out.motion.frames(), &self.out.contacts)
    }

    #[getter]
    fn phase<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<f32>> {
        arrays::table_to_py(py, self.out.motion.frames(), &self.out.phase)
    }

    #[getter]
    fn clips<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.out.clips.iter().map(|c| clip_dict(py, c)).collect()
    }

    #[getter]
    fn diverged(&self) -> bool {
        self.out.diverged()
    }

    #[getter]
    fn start(&self) -> &'static str {
        self.out.start.name()
    }

    #[getter]
    fn network_share(&self) -> Option<f32> {
        self.out.network_share
    }

    #[getter]
    fn candidates<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.out
            .candidates
            .iter()
            .map(|c| {
                let d = PyDict::new(py);
                d.set_item("start", c.start.name())?;
                d.set_item("energy", c.energy)?;
                d.set_item("diverged", c.diverged)?;
                Ok(d)
            })
            .collect()
    }

    fn __repr__(&self) -> String {
        format!(
            "Fit({} frames, {} clip(s), start {}{})",
            self.out.motion.frames(),
            self.out.clips.len(),
            self.out.start.name(),
            if self.out.diverged() {
                ", diverged: best iterate kept"
            } else {
                ""
            }
        )
    }
}

/// `out` as a [`PyFit`]; a fit that diverged in some clip (its best iterate
/// kept) also raises a `RuntimeWarning` naming the clips.
fn finished(py: Python<'_>, out: FitOutput) -> PyResult<PyFit> {
    if out.diverged() {
        let clips: Vec<String> = out
            .clips
            .iter()
            .filter(|c| c.diverged)
            .map(|c| format!("frames {}–{}", c.first_frame, c.first_frame + c.frames - 1))
            .collect();
        let msg = std::ffi::CString::new(format!(
            "phasemp: the optimisation diverged in {}; the best iterate was kept (Fit.diverged)",
            clips.join(", ")
        ))
        .expect("no NUL in the message");
        PyErr::warn(
            py,
            &py.get_type::<pyo3::exceptions::PyRuntimeWarning>(),
            &msg,
            1,
        )?;
    }
    Ok(PyFit { out })
}

/// `schedule` with ``iterations`` stage-3 iterations per clip (``None``: as it is).
fn scheduled(schedule: Schedule, iterations: Option<i64>) -> Result<Schedule> {
    match iterations {
        None => Ok(schedule),
        Some(n) if n >= 1 => Ok(schedule.with_iterations(n as usize)),
        Some(n) => Err(input(format!(
            "iterations: {n}; must be at least 1 (the seed's schedule has 70 per clip)"
        ))),
    }
}

fn mode(name: &str) -> Result<Mode> {
    name.parse()
        .map_err(|e: phasemp_fit::FitError| input(e.to_string()))
}

fn curve(name: &str) -> Result<KeyCurve> {
    match name {
        "interp" => Ok(KeyCurve::Interp),
        "bezier" => Ok(KeyCurve::Bezier),
        other => Err(input(format!(
            "curve '{other}': 'interp' (root LERP, rotation SLERP) or 'bezier'"
        ))),
    }
}

/// Fills the frames between the keys of ``motion`` (canonical skeleton,
/// 30 fps; only the frames where ``known`` is true are read); the keys come
/// back exactly. ``mode``: ``"fast"`` (the completion network, planted feet;
/// frames before the first key or after the last predicted too) or
/// ``"quality"`` (stage 3 from the network's answer and from ``curve``, the
/// classical curve through the keys, ``"interp"`` or ``"bezier"``; frames
/// outside the keys hold them). ``iterations``: quality's stage-3 iterations
/// per 90-frame clip (default the seed's 70; fewer is faster).
#[pyfunction]
#[pyo3(signature = (motion, known, *, mode = "fast", model = None, curve = "interp", iterations = None, progress = None, cancel = None))]
#[allow(clippy::too_many_arguments)]
pub fn inbetween(
    py: Python<'_>,
    motion: &Bound<'_, PyMotion>,
    known: &Bound<'_, PyAny>,
    mode: &str,
    model: Option<PyRef<'_, PyModel>>,
    curve: &str,
    iterations: Option<i64>,
    progress: Option<Py<PyAny>>,
    cancel: Option<PyRef<'_, CancelToken>>,
) -> PyResult<PyFit> {
    let m = &motion.get().inner;
    let known = arrays::mask(known, "known", m.frames())?;
    let keys: Vec<usize> = known
        .iter()
        .enumerate()
        .filter(|(_, k)| **k)
        .map(|(t, _)| t)
        .collect();
    let mode = self::mode(mode)?;
    let mut config = InbetweenConfig {
        stage1: self::curve(curve)?,
        ..InbetweenConfig::default()
    };
    config.stage3.schedule = scheduled(config.stage3.schedule, iterations)?;
    let models = PyModel::models_or_default(py, model.as_deref())?;
    let p = Progress::new(progress, cancel.as_deref());
    let out = run(py, || {
        p.fit(|c| learned::inbetween(&models, &models.network, m, &keys, mode, &config, c))
    })?;
    finished(py, out)
}

/// Denoises ``motion`` (canonical skeleton, 30 fps, at least 2 frames).
/// ``mode``: ``"fast"`` (the completion network, low-passed; Butterworth
/// where the motion is unlike what it learned, ``Fit.start`` then
/// ``"classical"``; blended towards Butterworth where the network is unsure,
/// ``Fit.network_share`` its share) or ``"quality"`` (stage 3 from the network's answer and
/// from the input low-passed at ``cutoff_hz``); ``iterations``: quality's
/// stage-3 iterations per 90-frame clip (default the seed's 70).
#[pyfunction]
#[pyo3(signature = (motion, *, mode = "fast", model = None, cutoff_hz = 3.0, iterations = None, progress = None, cancel = None))]
#[allow(clippy::too_many_arguments)]
pub fn denoise(
    py: Python<'_>,
    motion: &Bound<'_, PyMotion>,
    mode: &str,
    model: Option<PyRef<'_, PyModel>>,
    cutoff_hz: f32,
    iterations: Option<i64>,
    progress: Option<Py<PyAny>>,
    cancel: Option<PyRef<'_, CancelToken>>,
) -> PyResult<PyFit> {
    let m = &motion.get().inner;
    if !(cutoff_hz.is_finite() && cutoff_hz > 0.0 && cutoff_hz < m.fps / 2.0) {
        return Err(input(format!(
            "cutoff_hz {cutoff_hz}: must be in (0, {}) Hz for a {} fps motion",
            m.fps / 2.0,
            m.fps
        ))
        .into());
    }
    let mode = self::mode(mode)?;
    let mut config = DenoiseConfig {
        cutoff_hz,
        ..DenoiseConfig::default()
    };
    config.stage3.schedule = scheduled(config.stage3.schedule, iterations)?;
    let models = PyModel::models_or_default(py, model.as_deref())?;
    let p = Progress::new(progress, cancel.as_deref());
    let out = run(py, || {
        p.fit(|c| learned::denoise(&models, &models.network, m, mode, &config, c))
    })?;
    finished(py, out)
}

fn observed_task(name: &str) -> Result<ObservedTask> {
    match name {
        "fill" => Ok(ObservedTask::Fill),
        "track" => Ok(ObservedTask::Track),
        other => Err(input(format!(
            "task '{other}': 'fill' (gaps, occlusions) or 'track' (sparse trackers)"
        ))),
    }
}

/// The weights of `positions` (`[F * J]`): `weights` (default 1) where the
/// position is finite, 0 where it is NaN; NaN positions become 0.
fn seen_weights(positions: &mut [Vec3], weights: Option<Vec<f32>>) -> Result<Vec<f32>> {
    let mut w = weights.unwrap_or_else(|| vec![1.0; positions.len()]);
    for (k, (p, w)) in positions.iter_mut().zip(w.iter_mut()).enumerate() {
        if *w < 0.0 {
            return Err(input(format!(
                "weights: {w} at frame {}, joint {} (must be ≥ 0)",
                k / JOINTS,
                k % JOINTS
            )));
        }
        if !p.is_finite() {
            *p = Vec3::ZERO;
            *w = 0.0;
        }
    }
    Ok(w)
}

fn check_joints(j: usize, name: &str) -> Result<()> {
    if j != JOINTS {
        return Err(input(format!("{name}: {j} joints; expected the {JOINTS} canonical joints in the order of canonical_skeleton().names")));
    }
    Ok(())
}

fn check_fps(fps: f32) -> Result<()> {
    if (fps - 30.0).abs() > 1e-3 {
        return Err(input(format!(
            "fps {fps}: the networks work at 30 fps; resample the observations first"
        )));
    }
    Ok(())
}

/// Fits a body (canonical skeleton) to 3D joint positions.
///
/// ``positions``: ``(F, 21, 3)`` metres, world space (Y up), canonical joint
/// order; NaN marks a joint not seen. ``weights``: optional ``(F, 21)``
/// (default 1 where seen; 0 means not seen). ``task``: ``"fill"`` (gaps and
/// occlusions of an otherwise full capture) or ``"track"`` (a few trackers);
/// it picks the default weights, and fill's positions are read as carrying
/// noise (markers), track's as exact. ``mode``: ``"fast"`` (the completion
/// network, refined towards the positions) or ``"quality"`` (stage 3 from its
/// answer and from stage 1's). ``stage1_only``: alignment and smoothness
/// without the networks (the ``stage1`` baseline; ``model`` is then unused).
/// ``iterations``: quality's stage-3 iterations per 90-frame clip (default 70).
#[pyfunction]
#[pyo3(signature = (positions, weights = None, *, task = "fill", fps = 30.0, mode = "fast", model = None, stage1_only = false, iterations = None, progress = None, cancel = None))]
#[allow(clippy::too_many_arguments)]
pub fn fit_positions(
    py: Python<'_>,
    positions: &Bound<'_, PyAny>,
    weights: Option<&Bound<'_, PyAny>>,
    task: &str,
    fps: f32,
    mode: &str,
    model: Option<PyRef<'_, PyModel>>,
    stage1_only: bool,
    iterations: Option<i64>,
    progress: Option<Py<PyAny>>,
    cancel: Option<PyRef<'_, CancelToken>>,
) -> PyResult<PyFit> {
    let (f, j, mut points) = arrays::vec3s_3d_unseen(positions, "positions")?;
    check_joints(j, "positions")?;
    check_fps(fps)?;
    let weights = match weights {
        Some(w) => Some(arrays::per_joint(w, "weights", f, j)?),
        None => None,
    };
    let weights = seen_weights(&mut points, weights)?;
    let mut obs = Observations::empty(f);
    obs.positions = points;
    obs.weights = weights;
    let task = observed_task(task)?;
    let mut config = ObservedConfig::for_task(task);
    config.stage3.schedule = scheduled(config.stage3.schedule, iterations)?;
    let how = How {
        mode: self::mode(mode)?,
        noisy: task == ObservedTask::Fill,
        stage1_only,
    };
    fit_observations(py, obs, fps, config, model, how, progress, cancel)
}

/// Lifts 2D keypoints seen by ``camera`` to a 3D body (canonical skeleton).
///
/// ``keypoints``: ``(F, J, 2)`` pixels (``u`` right, ``v`` down); NaN marks a
/// joint not seen. ``layout``: ``"canonical"`` (J = 21, canonical order) or
/// ``"coco17"`` (J = 17, COCO's order, as 2D detectors write it; mapped onto
/// the canonical joints). ``confidence``: optional ``(F, J)`` in ``[0, 1]``
/// (default 1 where seen). ``camera``: default the benchmark's
/// (:class:`Camera`). ``mode``: ``"fast"`` (the completion network reads
/// stage 1's lift, refined towards the keypoints) or ``"quality"`` (stage 3
/// from its answer and from stage 1's). ``stage1_only``: no networks (the
/// ``stage1`` baseline). ``iterations``: quality's stage-3 iterations per
/// 90-frame clip (default 70).
#[pyfunction]
#[pyo3(signature = (keypoints, confidence = None, *, camera = None, layout = "canonical", fps = 30.0, mode = "fast", model = None, stage1_only = false, iterations = None, progress = None, cancel = None))]
#[allow(clippy::too_many_arguments)]
pub fn lift2d(
    py: Python<'_>,
    keypoints: &Bound<'_, PyAny>,
    confidence: Option<&Bound<'_, PyAny>>,
    camera: Option<PyRef<'_, PyCamera>>,
    layout: &str,
    fps: f32,
    mode: &str,
    model: Option<PyRef<'_, PyModel>>,
    stage1_only: bool,
    iterations: Option<i64>,
    progress: Option<Py<PyAny>>,
    cancel: Option<PyRef<'_, CancelToken>>,
) -> PyResult<PyFit> {
    let (f, j, points) = arrays::vec2s_3d_unseen(keypoints, "keypoints")?;
    let want = match layout {
        "canonical" => JOINTS,
        "coco17" => COCO17.len(),
        other => {
            return Err(input(format!(
                "layout '{other}': 'canonical' (21 joints) or 'coco17' (17 keypoints)"
            ))
            .into())
        }
    };
    if j != want {
        return Err(input(format!(
            "keypoints: {j} joints per frame; the '{layout}' layout has {want}"
        ))
        .into());
    }
    check_fps(fps)?;
    let conf = match confidence {
        Some(c) => arrays::per_joint(c, "confidence", f, j)?,
        None => vec![1.0; f * j],
    };
    if let Some(k) = conf.iter().position(|c| !(0.0..=1.0).contains(c)) {
        return Err(input(format!(
            "confidence: {} at frame {}, joint {} (must be in [0, 1])",
            conf[k],
            k / j,
            k % j
        ))
        .into());
    }
    let seen: Vec<Option<(Vec2, f32)>> = points
        .iter()
        .zip(&conf)
        .map(|(p, c)| (p.is_finite() && *c > 0.0).then_some((*p, *c)))
        .collect();
    let mut kp = Keypoints {
        points: vec![Vec2::ZERO; f * JOINTS],
        confidence: vec![0.0; f * JOINTS],
        camera: camera.map_or_else(phasemp_eval::camera::Camera::benchmark, |c| c.inner.clone()),
    };
    for t in 0..f {
        let frame = &seen[t * j..(t + 1) * j];
        let range = t * JOINTS..(t + 1) * JOINTS;
        if layout == "coco17" {
            coco17_to_canonical(
                frame,
                &mut kp.points[range.clone()],
                &mut kp.confidence[range],
            );
        } else {
            for (k, s) in frame.iter().enumerate() {
                if let Some((p, c)) = s {
                    kp.points[t * JOINTS + k] = *p;
                    kp.confidence[t * JOINTS + k] = *c;
                }
            }
        }
    }
    let mut obs = Observations::empty(f);
    obs.keypoints = Some(kp);
    let mut config = ObservedConfig::for_task(ObservedTask::Lift2d);
    config.stage3.schedule = scheduled(config.stage3.schedule, iterations)?;
    let how = How {
        mode: self::mode(mode)?,
        noisy: true,
        stage1_only,
    };
    fit_observations(py, obs, fps, config, model, how, progress, cancel)
}

/// How [`fit_observations`] fits.
struct How {
    mode: Mode,
    /// The positions carry noise (markers, a lift).
    noisy: bool,
    stage1_only: bool,
}

#[allow(clippy::too_many_arguments)]
fn fit_observations(
    py: Python<'_>,
    obs: Observations,
    fps: f32,
    config: ObservedConfig,
    model: Option<PyRef<'_, PyModel>>,
    how: How,
    progress: Option<Py<PyAny>>,
    cancel: Option<PyRef<'_, CancelToken>>,
) -> PyResult<PyFit> {
    let p = Progress::new(progress, cancel.as_deref());
    if how.stage1_only {
        return run(py, || {
            p.fit(|c| {
                let motion = tasks::stage1_only(&obs, fps, &config.stage1, c)?;
                Ok(FitOutput {
                    contacts: vec![],
                    phase: vec![],
                    clips: vec![],
                    motion,
                    start: phasemp_fit::learned::Start::Classical,
                    candidates: vec![],
                    network_share: None,
                })
            })
            .map(|out| PyFit { out })
        });
    }
    let models = PyModel::models_or_default(py, model.as_deref())?;
    let out = run(py, || {
        p.fit(|c| {
            learned::fit_observed(
                &models,
                &models.network,
                &obs,
                fps,
                how.noisy,
                how.mode,
                &config,
                c,
            )
        })
    })?;
    finished(py, out)
}
