"""The learned methods (PhaseMP's motion prior) as the add-on runs them (no bpy).

The prior works on the canonical skeleton at 30 fps; :func:`at_prior_rate`
resamples a scene at another frame rate there and back (the keys of an
in-betweening land on the nearest 30 fps frame; the operators then put the
user's exact keys back). The embedded models load once per Blender session
(:func:`model`), in the worker thread of the first run.
"""

from __future__ import annotations

import threading
from collections.abc import Callable

import numpy as np
import numpy.typing as npt
import phasemp

PRIOR_FPS = 30.0

_models: dict[str, phasemp.Model] = {}
_lock = threading.Lock()


def model(use_phase: bool = True) -> phasemp.Model:
    """The embedded prior (``use_phase=False``: the ablation without phase), cached."""
    name = "phase" if use_phase else "nophase"
    with _lock:
        if name not in _models:
            _models[name] = phasemp.Model(name)
        return _models[name]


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
    use_phase: bool,
    progress: Callable[[float], None] | None,
    cancel: phasemp.CancelToken | None,
) -> phasemp.Motion:
    return at_prior_rate(
        motion, np.ones(motion.frames, dtype=bool),
        lambda m, k: phasemp.denoise(m, model=model(use_phase), progress=progress, cancel=cancel).motion,
    )


def inbetween(
    motion: phasemp.Motion,
    known: npt.NDArray[np.bool_],
    use_phase: bool,
    progress: Callable[[float], None] | None,
    cancel: phasemp.CancelToken | None,
) -> phasemp.Motion:
    return at_prior_rate(
        motion, known,
        lambda m, k: phasemp.inbetween(m, k, model=model(use_phase), progress=progress, cancel=cancel).motion,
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
