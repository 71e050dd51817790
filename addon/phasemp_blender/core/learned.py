"""The learned methods (PhaseMP's completion network and motion prior) as the
add-on runs them (no bpy).

The networks work on the canonical skeleton at 30 fps; :func:`at_prior_rate`
resamples a scene at another frame rate there and back (the keys of an
in-betweening land on the nearest 30 fps frame; the operators then put the
user's exact keys back). :class:`How` says how a learned method runs (the
mode, the prior, stage 3's iterations, a network of one's own); the models
load once per Blender session (:func:`model`), in the worker thread of the
first run.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import phasemp

from . import jobs

PRIOR_FPS = 30.0

_models: dict[str, phasemp.Model] = {}
_lock = threading.Lock()


@dataclass(frozen=True)
class How:
    """How a learned method runs."""

    #: ``"fast"`` (the completion network alone) or ``"quality"`` (stage 3 from
    #: its answer and from the classical start, the lower energy kept).
    mode: str = "fast"
    #: Quality's prior reads phase (False: the ablation without phase).
    use_phase: bool = True
    #: Quality's stage-3 iterations per 3-second clip.
    iterations: int | None = None
    #: A completion network folder of one's own ('': the shipped one).
    network: str = ""

    @staticmethod
    def of(settings: dict[str, object]) -> How:
        """From an operator's settings (``mode``, ``use_phase``, ``iterations``, ``network``)."""
        return How(
            str(settings.get("mode", "FAST")).lower(), bool(settings.get("use_phase", True)),
            int(settings["iterations"]) if settings.get("iterations") is not None else None,  # type: ignore[call-overload]
            str(settings.get("network", "") or ""),
        )


def model(use_phase: bool = True, network: str = "") -> phasemp.Model:
    """The embedded prior (``use_phase=False``: the ablation without phase) with
    the embedded completion network, or the one in the folder ``network``; cached."""
    name = "phase" if use_phase else "nophase"
    with _lock:
        key = f"{name}|{network}"
        if key not in _models:
            _models[key] = phasemp.Model(name, network=network) if network else phasemp.Model(name)
        return _models[key]


def share_note(share: float | None, mode: str = "fast") -> str | None:
    """What the user is told of a learned denoise of which the network gave
    only ``share`` (``Fit.network_share``; None: not a learned denoise): in
    fast mode the rest is the Butterworth filter's, in quality mode PhaseMP's
    optimisation refines it."""
    if share is None or share >= 0.995:
        return None
    if mode == "quality":
        return (
            f"the network was unsure of this motion ({round(100 * share)} % of the result is its own); "
            "PhaseMP's optimisation refined the rest"
        )
    if share <= 0.005:
        return "the network was unsure of this motion; the result is the Butterworth filter's (3 Hz)"
    return (
        f"the network was unsure of this motion; the result is blended {round(100 * share)} % network, "
        f"{round(100 * (1 - share))} % Butterworth filter (3 Hz)"
    )


def fitted(fit: phasemp.Fit, progress: Callable[[float], None] | None, mode: str = "fast") -> phasemp.Motion:
    """The motion of ``fit``; when a clip of it diverged (its best iterate was
    kept), or a denoise is partly the classical filter's (:func:`share_note`),
    a warning for the user goes to ``progress`` (a :class:`jobs.Reporter`)."""
    bad = [c for c in fit.clips if c["diverged"]]
    if bad:
        spans = ", ".join(f"frames {c['first_frame']}–{c['first_frame'] + c['frames'] - 1}" for c in bad)
        jobs.warn(progress, f"the fit diverged at 30-fps {spans} (the best iterate was kept; check those frames)")
    note = share_note(fit.network_share, mode)
    if note is not None:
        jobs.warn(progress, note)
    return fit.motion


def _with_frames(m: phasemp.Motion, frames: int) -> phasemp.Motion:
    """``m`` trimmed or padded (holding its last frame) to ``frames`` frames."""
    if m.frames >= frames:
        return m.slice(0, frames)
    t, r = m.translations, m.rotations
    pad = frames - m.frames
    t = np.concatenate([t, np.repeat(t[-1:], pad, axis=0)])
    r = np.concatenate([r, np.repeat(r[-1:], pad, axis=0)])
    return phasemp.Motion(m.skeleton, t, r, m.fps)


def keys_at(known: npt.NDArray[np.bool_], fps: float, frames: int) -> npt.NDArray[np.bool_]:
    """The key mask of a take at ``fps`` moved onto ``frames`` frames at 30 fps
    (each key to its nearest frame; the first and last keys stay first and last)."""
    out = np.zeros(frames, dtype=bool)
    idx = np.flatnonzero(known)
    out[np.clip(np.rint(idx * PRIOR_FPS / fps).astype(int), 0, frames - 1)] = True
    return out


def at_prior_rate(
    motion: phasemp.Motion,
    known: npt.NDArray[np.bool_],
    run: Callable[[phasemp.Motion, npt.NDArray[np.bool_]], phasemp.Motion],
) -> phasemp.Motion:
    """Runs ``run(motion_at_30fps, keys_at_30fps)`` and brings its result back
    to ``motion``'s frame rate and frame count."""
    if abs(motion.fps - PRIOR_FPS) <= 1e-3:
        return run(motion, known)
    m30 = phasemp.resample(motion, PRIOR_FPS)
    out = run(m30, keys_at(known, motion.fps, m30.frames))
    return _with_frames(phasemp.resample(out, motion.fps), motion.frames)


def denoise(
    motion: phasemp.Motion,
    how: How,
    progress: Callable[[float], None] | None,
    cancel: phasemp.CancelToken | None,
) -> phasemp.Motion:
    return at_prior_rate(
        motion, np.ones(motion.frames, dtype=bool),
        lambda m, k: fitted(
            phasemp.denoise(
                m, mode=how.mode, model=model(how.use_phase, how.network), iterations=how.iterations,
                progress=progress, cancel=cancel,
            ),
            progress, how.mode,
        ),
    )


def inbetween(
    motion: phasemp.Motion,
    known: npt.NDArray[np.bool_],
    how: How,
    progress: Callable[[float], None] | None,
    cancel: phasemp.CancelToken | None,
) -> phasemp.Motion:
    return at_prior_rate(
        motion, known,
        lambda m, k: fitted(
            phasemp.inbetween(
                m, k, mode=how.mode, model=model(how.use_phase, how.network), iterations=how.iterations,
                progress=progress, cancel=cancel,
            ),
            progress,
        ),
    )


def phase_curves(track: phasemp.PhaseTrack) -> dict[str, npt.NDArray[np.float32]]:
    """Curves to show a phase track: per channel ``k``, ``phase_k`` =
    ``A·sin(2π·s)`` (the periodic signal the prior reads), ``frequency_k`` (Hz)
    and ``amplitude_k``; each ``(F,)`` float32."""
    out: dict[str, npt.NDArray[np.float32]] = {}
    wave = track.amplitude * np.sin(2.0 * np.pi * track.shift)
    for k in range(track.channels):
        out[f"phase_{k}"] = wave[:, k].astype(np.float32)
    for k in range(track.channels):
        out[f"frequency_{k}"] = track.frequency[:, k].astype(np.float32)
    for k in range(track.channels):
        out[f"amplitude_{k}"] = track.amplitude[:, k].astype(np.float32)
    return out


# ---------------------------------------------------------------------------
# Sparse trackers (empties) → whole body
# ---------------------------------------------------------------------------


def tracker_joint(name: str, explicit: str, bone_map: dict[str, str]) -> str | None:
    """The canonical joint a tracker drives: ``explicit`` when set, else the
    joint whose name, or whose mapped bone's name, the tracker's name is
    (case-insensitively; ``Head``, ``mixamorig:Head`` and ``head`` all give
    ``Head``); None when nothing fits."""
    canonical = phasemp.canonical_skeleton().names
    if explicit:
        return explicit if explicit in canonical else None
    key = name.lower()
    for j in canonical:
        if key == j.lower() or key == bone_map.get(j, "").lower():
            return j
    return None


def resample_positions(positions: npt.NDArray[np.float32], fps: float) -> npt.NDArray[np.float32]:
    """``(F, ...)`` per-frame values (positions, keypoints, confidences) at
    ``fps`` → the same span at 30 fps, linearly (a sample between a seen and
    an unseen frame is unseen: NaN)."""
    if abs(fps - PRIOR_FPS) <= 1e-3:
        return positions
    f = positions.shape[0]
    n = int(np.floor((f - 1) * PRIOR_FPS / fps + 1e-6)) + 1
    x = np.arange(n) * fps / PRIOR_FPS
    i = np.minimum(np.floor(x).astype(int), f - 1)
    j = np.minimum(i + 1, f - 1)
    w = (x - i).reshape((n,) + (1,) * (positions.ndim - 1))
    return ((1.0 - w) * positions[i] + w * positions[j]).astype(np.float32)


def track(
    positions: npt.NDArray[np.float32],
    fps: float,
    how: How,
    task: str,
    progress: Callable[[float], None] | None,
    cancel: phasemp.CancelToken | None,
) -> phasemp.Motion:
    """A canonical body fitted to tracker positions (``(F, 21, 3)`` metres, Y
    up, NaN where a joint has no tracker or its tracker is not seen) at
    ``fps``, returned at ``fps`` with ``F`` frames. ``task``: ``"track"`` (a
    few trackers) or ``"fill"`` (markers on most joints, with gaps and
    occlusions); it picks the fit's weights."""
    p30 = resample_positions(positions, fps)
    out = fitted(
        phasemp.fit_positions(
            p30, task=task, mode=how.mode, model=model(how.use_phase, how.network), iterations=how.iterations,
            progress=progress, cancel=cancel,
        ),
        progress,
    )
    if abs(fps - PRIOR_FPS) <= 1e-3:
        return out
    return _with_frames(phasemp.resample(out, fps), positions.shape[0])


def lift(
    keypoints: npt.NDArray[np.float32],
    confidence: npt.NDArray[np.float32],
    camera: phasemp.Camera,
    fps: float,
    out_fps: float,
    how: How,
    progress: Callable[[float], None] | None,
    cancel: phasemp.CancelToken | None,
) -> phasemp.Motion:
    """A canonical body (PhaseMP world) lifted from ``(F, 21, 2)`` keypoints
    and ``(F, 21)`` confidences at ``fps`` seen by ``camera``, returned at
    ``out_fps`` over the same span."""
    k30 = resample_positions(keypoints, fps)
    c30 = np.nan_to_num(resample_positions(confidence.astype(np.float32), fps), nan=0.0)
    out = fitted(
        phasemp.lift2d(
            k30, c30, camera=camera, mode=how.mode, model=model(how.use_phase, how.network),
            iterations=how.iterations, progress=progress, cancel=cancel,
        ),
        progress,
    )
    if abs(out_fps - PRIOR_FPS) <= 1e-3:
        return out
    span = int(np.floor((keypoints.shape[0] - 1) * out_fps / fps + 1e-6)) + 1
    return _with_frames(phasemp.resample(out, out_fps), span)
