"""The learned tasks, with their inputs' units checked first.

Each function is the native one (same arguments, same result) after
:mod:`._units` has refused inputs that are clearly not in metres; see the
native docstrings (``phasemp._native.inbetween.__doc__``, …) for the rest.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy.typing as npt

from . import _native
from ._native import Camera, CancelToken, Fit, Model, Motion, PhaseTrack
from ._units import check_motion, check_positions

_Progress = Callable[[float], None]


def inbetween(
    motion: Motion,
    known: npt.ArrayLike,
    *,
    mode: str = "fast",
    model: Model | None = None,
    curve: str = "interp",
    iterations: int | None = None,
    progress: _Progress | None = None,
    cancel: CancelToken | None = None,
) -> Fit:
    """Fills the frames between the keys of ``motion`` (canonical skeleton in
    metres, 30 fps; only the frames where ``known`` is true are read); the
    keys come back exactly. ``mode``: ``"fast"`` (the completion network) or
    ``"quality"`` (stage 3 from its answer and from ``curve``, the lower
    energy kept). A motion clearly not in metres raises :class:`InputError`."""
    check_motion(motion)
    return _native.inbetween(
        motion, known, mode=mode, model=model, curve=curve, iterations=iterations,
        progress=progress, cancel=cancel,
    )


def denoise(
    motion: Motion,
    *,
    mode: str = "fast",
    model: Model | None = None,
    cutoff_hz: float = 3.0,
    iterations: int | None = None,
    progress: _Progress | None = None,
    cancel: CancelToken | None = None,
) -> Fit:
    """Denoises ``motion`` (canonical skeleton in metres, 30 fps): ``mode``
    ``"fast"`` (the completion network) or ``"quality"`` (stage 3 from its
    answer and from the low-passed input). A motion clearly not in metres
    raises :class:`InputError`."""
    check_motion(motion)
    return _native.denoise(
        motion, mode=mode, model=model, cutoff_hz=cutoff_hz, iterations=iterations,
        progress=progress, cancel=cancel,
    )


def fit_positions(
    positions: npt.ArrayLike,
    weights: npt.ArrayLike | None = None,
    *,
    task: str = "fill",
    fps: float = 30.0,
    mode: str = "fast",
    model: Model | None = None,
    stage1_only: bool = False,
    iterations: int | None = None,
    progress: _Progress | None = None,
    cancel: CancelToken | None = None,
) -> Fit:
    """Fits a body (canonical skeleton) to 3D joint positions: ``(F, 21, 3)``
    metres, Y up, canonical joint order, NaN where not seen. Positions
    clearly not in metres raise :class:`InputError`."""
    check_positions(positions)
    return _native.fit_positions(
        positions, weights, task=task, fps=fps, mode=mode, model=model, stage1_only=stage1_only,
        iterations=iterations, progress=progress, cancel=cancel,
    )


def lift2d(
    keypoints: npt.ArrayLike,
    confidence: npt.ArrayLike | None = None,
    *,
    camera: Camera | None = None,
    layout: str = "canonical",
    fps: float = 30.0,
    mode: str = "fast",
    model: Model | None = None,
    stage1_only: bool = False,
    iterations: int | None = None,
    progress: _Progress | None = None,
    cancel: CancelToken | None = None,
) -> Fit:
    """Lifts 2D keypoints (pixels) seen by ``camera`` (its position in
    metres) to a 3D body in metres (canonical skeleton)."""
    return _native.lift2d(
        keypoints, confidence, camera=camera, layout=layout, fps=fps, mode=mode, model=model, stage1_only=stage1_only,
        iterations=iterations, progress=progress, cancel=cancel,
    )


def extract_phase(motion: Motion, *, model: Model | None = None) -> PhaseTrack:
    """The periodic autoencoder's phase of ``motion`` (canonical skeleton in
    metres, 30 fps). A motion clearly not in metres raises :class:`InputError`."""
    check_motion(motion)
    return _native.extract_phase(motion, model=model)
