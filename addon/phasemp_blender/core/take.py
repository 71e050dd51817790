"""The animated channels of an action over a frame range, as arrays (no bpy).

The bridge fills a :class:`Take` from an action's F-curves; the classical
methods process it bone by bone (:func:`process`); the bridge writes the
result into a new action.

Channels of a bone: ``location`` (3) and its rotation in the bone's rotation
mode: ``rotation_quaternion`` (4, w x y z) or ``rotation_euler`` (3, radians,
with a Blender order such as ``"XYZ"``).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from .rotations import EULER_ORDERS, align_hemisphere, euler_to_quat, quat_to_euler

F64 = npt.NDArray[np.float64]

_PATH = re.compile(r'^pose\.bones\["((?:[^"\\]|\\.)*)"\]\.(\w+)$')


def parse_data_path(path: str) -> tuple[str, str] | None:
    """``'pose.bones["Hips"].location'`` → ``('Hips', 'location')``; ``None``
    for paths that are not a pose bone property."""
    m = _PATH.match(path)
    if not m:
        return None
    name = re.sub(r"\\(.)", r"\1", m.group(1))
    return name, m.group(2)


def data_path(bone: str, prop: str) -> str:
    """The F-curve data path of a pose bone property (name escaped)."""
    escaped = bone.replace("\\", "\\\\").replace('"', '\\"')
    return f'pose.bones["{escaped}"].{prop}'


def rotation_prop(mode: str) -> tuple[str, int]:
    """The property and its size that hold a bone's rotation in ``mode``."""
    if mode == "QUATERNION":
        return "rotation_quaternion", 4
    if mode in EULER_ORDERS:
        return "rotation_euler", 3
    raise ValueError(mode)


@dataclass
class Channel:
    """One F-curve's keys: ``frames (K,)`` and ``values (K,)`` (the keys' co)."""

    frames: F64
    values: F64


@dataclass
class BoneTake:
    """One bone's channels baked on every frame of the range.

    ``rotation``: ``(F, 4)`` or ``(F, 3)`` in ``mode``; ``location (F, 3)``.
    ``animated``: the properties with at least one F-curve in the action
    (only those are written back). ``keys``: the original keys of each
    animated F-curve, by ``(property, index)``.
    """

    name: str
    mode: str
    rotation: F64
    location: F64
    animated: set[str] = field(default_factory=set)
    keys: dict[tuple[str, int], Channel] = field(default_factory=dict)

    def quaternions(self) -> F64:
        """(F, 4) basis quaternions whatever the rotation mode."""
        if self.mode == "QUATERNION":
            return self.rotation
        return euler_to_quat(self.rotation, self.mode)


@dataclass
class Take:
    """The animated bones of an action over ``frames`` (consecutive integers)."""

    frames: npt.NDArray[np.int64]
    fps: float
    bones: list[BoneTake]

    def known(self) -> npt.NDArray[np.bool_]:
        """(F,) frames that hold a key on any animated channel (integer frames)."""
        known = np.zeros(len(self.frames), dtype=bool)
        for b in self.bones:
            for ch in b.keys.values():
                known |= key_mask(ch.frames, self.frames)
        return known


def key_mask(key_frames: F64, frames: npt.NDArray[np.int64]) -> npt.NDArray[np.bool_]:
    """(F,) frames where a key sits (within 1e-4 of the integer frame)."""
    if len(key_frames) == 0:
        return np.zeros(len(frames), dtype=bool)
    if _on_every_frame(key_frames, frames):
        return np.ones(len(frames), dtype=bool)
    i = np.clip(np.searchsorted(key_frames, frames - 1e-4), 0, len(key_frames) - 1)
    return np.abs(key_frames[i] - frames) < 1e-4


def _on_every_frame(key_frames: F64, frames: npt.NDArray[np.int64]) -> bool:
    """True when the keys sit exactly on ``frames`` and nowhere else (baked)."""
    return len(key_frames) == len(frames) and bool((key_frames == frames).all())


def bake(ch: Channel, frames: npt.NDArray[np.int64], evaluate: Callable[[float], float]) -> F64:
    """The channel's value at every frame: a key's value where one sits on the
    frame (exact), ``evaluate(frame)`` elsewhere (Blender's curve)."""
    if _on_every_frame(ch.frames, frames):
        return ch.values.copy()
    out = np.empty(len(frames))
    hit = key_mask(ch.frames, frames)
    if len(ch.frames):
        i = np.clip(np.searchsorted(ch.frames, frames[hit] - 1e-4), 0, len(ch.frames) - 1)
        out[hit] = ch.values[i]
    for f in np.nonzero(~hit)[0]:
        out[f] = evaluate(float(frames[f]))
    return out


@dataclass
class BoneResult:
    """New values of a bone's animated channels on every frame of the range."""

    rotation: F64
    location: F64




def process(
    take: Take,
    run: Callable[[object, npt.NDArray[np.bool_], Callable[[float], None] | None], object],
    make_motion: Callable[[F64, F64, float], object],
    read_motion: Callable[[object], tuple[F64, F64]],
    keep_keys: bool,
    progress: Callable[[float], None] | None = None,
) -> dict[str, BoneResult]:
    """Runs a per-channel method on every animated bone.

    Each bone becomes a one-joint motion (its location as the translation, its
    basis quaternion as the rotation): ``run(motion, known, progress)`` returns
    the new motion (``progress`` covers that bone's share). ``make_motion(
    translations (F, 1, 3), rotations (F, 1, 4), fps)`` and ``read_motion``
    convert to and from ``phasemp.Motion`` (injected, so that this module needs
    neither bpy nor the native module). Euler bones are converted back
    continuously with their original angles; quaternions keep their original
    hemisphere. With ``keep_keys`` every original key value that sits on a
    frame is put back bit for bit.
    """
    known = take.known()
    out: dict[str, BoneResult] = {}
    n = max(len(take.bones), 1)
    for i, b in enumerate(take.bones):
        sub = None if progress is None else (lambda f, i=i: progress((i + f) / n))
        q_in = b.quaternions()
        motion = make_motion(b.location[:, None, :], q_in[:, None, :], take.fps)
        t, r = read_motion(run(motion, known, sub))
        q = align_hemisphere(r[:, 0], q_in)
        rot = q if b.mode == "QUATERNION" else quat_to_euler(q, b.mode, ref=b.rotation)
        res = BoneResult(rotation=rot, location=t[:, 0].astype(np.float64))
        if keep_keys:
            restore_keys(b, res, take.frames)
        out[b.name] = res
    if progress is not None:
        progress(1.0)
    return out


def restore_keys(b: BoneTake, res: BoneResult, frames: npt.NDArray[np.int64]) -> None:
    """Puts every original key value that sits on a frame of the range back
    into ``res`` exactly."""
    for (prop, idx), ch in b.keys.items():
        target = res.location if prop == "location" else res.rotation
        if prop not in ("location", rotation_prop(b.mode)[0]) or idx >= target.shape[1]:
            continue
        hit = key_mask(ch.frames, frames)
        if hit.any():
            i = np.clip(np.searchsorted(ch.frames, frames[hit] - 1e-4), 0, len(ch.frames) - 1)
            target[hit, idx] = ch.values[i]
