"""The tasks the add-on runs, and the methods of each (no bpy).

A task is what an operator does to an action: ``SMOOTH`` (clean baked or
noisy motion) or ``INBETWEEN`` (fill the frames between keys, keys kept
exactly). Each :class:`Method` is one row of :data:`METHODS`; the operators,
the panel's method menus and the settings they show all come from here, so a
new method (such as PhaseMP's learned denoiser or in-betweener once the fit
crate exposes them in ``phasemp``) is one more row.

Classical methods work channel by channel (``per_bone=True``): every animated
bone is processed on its own as a one-joint motion (see
:func:`.take.process`); no bone map is needed.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
import phasemp

from . import take as take_mod

Progress = Callable[[float], None]
Run = Callable[[phasemp.Motion, npt.NDArray[np.bool_], dict[str, Any], Progress | None, phasemp.CancelToken | None], phasemp.Motion]


@dataclass(frozen=True)
class Method:
    id: str
    label: str
    description: str
    task: str  # "SMOOTH" or "INBETWEEN"
    run: Run
    settings: tuple[str, ...] = ()
    per_bone: bool = True
    min_keys: int = 0


METHODS: tuple[Method, ...] = (
    Method(
        "BUTTERWORTH", "Butterworth", "Zero-phase Butterworth low-pass (order, cutoff in Hz)", "SMOOTH",
        lambda m, k, s, p, c: phasemp.butterworth(m, s["cutoff_hz"], s["order"], progress=p, cancel=c),
        ("cutoff_hz", "order"),
    ),
    Method(
        "SAVGOL", "Savitzky–Golay", "Savitzky–Golay polynomial smoothing (odd window, order)", "SMOOTH",
        lambda m, k, s, p, c: phasemp.savgol(m, s["window"], s["polyorder"], progress=p, cancel=c),
        ("window", "polyorder"),
    ),
    Method(
        "INTERP", "Linear / Slerp", "Location linear, rotation spherical interpolation between keys", "INBETWEEN",
        lambda m, k, s, p, c: phasemp.interp(m, k, progress=p, cancel=c), min_keys=2,
    ),
    Method(
        "BEZIER", "Bézier", "Per-channel Bézier with Blender's auto-clamped handles between keys", "INBETWEEN",
        lambda m, k, s, p, c: phasemp.bezier(m, k, progress=p, cancel=c), min_keys=2,
    ),
)


def methods(task: str) -> list[Method]:
    return [m for m in METHODS if m.task == task]


def method(id: str) -> Method:
    for m in METHODS:
        if m.id == id:
            return m
    raise KeyError(id)


_ONE_JOINT = phasemp.Skeleton(["bone"], [-1], np.zeros((1, 3), dtype=np.float32))


def _make_motion(t: take_mod.F64, r: take_mod.F64, fps: float) -> phasemp.Motion:
    return phasemp.Motion(_ONE_JOINT, t.astype(np.float32), r.astype(np.float32), fps)


def _read_motion(m: Any) -> tuple[take_mod.F64, take_mod.F64]:
    return m.translations.astype(np.float64), m.rotations.astype(np.float64)


class TaskError(Exception):
    """A problem with the user's input, in words they can act on."""


def run(
    method: Method,
    take: take_mod.Take,
    settings: dict[str, Any],
    progress: Progress | None = None,
    cancel: phasemp.CancelToken | None = None,
) -> dict[str, take_mod.BoneResult]:
    """Runs ``method`` on ``take``; raises :class:`TaskError` for inputs the
    method cannot use, ``phasemp.Cancelled`` when ``cancel`` is set."""
    if not take.bones:
        raise TaskError("the action animates no bone of the armature in this frame range")
    known = take.known()
    if method.min_keys and int(known.sum()) < method.min_keys:
        lo, hi = int(take.frames[0]), int(take.frames[-1])
        raise TaskError(
            f"too few keys: {int(known.sum())} keyed frame(s) between frames {lo} and {hi}; "
            f"{method.label} needs at least {method.min_keys} (key more poses or widen the frame range)"
        )
    if not method.per_bone:
        raise TaskError(f"{method.label} is not available in this version")
    return take_mod.process(
        take,
        lambda m, k, p: method.run(m, k, settings, p, cancel),
        _make_motion,
        _read_motion,
        keep_keys=method.task == "INBETWEEN",
        progress=progress,
    )
