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

Whole-body methods (``per_bone=False``, the learned ones of
:mod:`.learned`) get the armature's motion retargeted onto the canonical
skeleton by the armature's bone map and return a canonical motion, which is
retargeted back (:func:`run_body`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
import phasemp

from . import learned
from . import rig as rig_mod
from . import take as take_mod
from . import units as units_mod
from .rotations import align_hemisphere, qconj, qmul, qrotate, quat_to_euler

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
        "PHASEMP_DENOISE", "PhaseMP (learned)",
        "Denoise the whole body with PhaseMP's completion network (Quality: and its motion prior; needs the bone map)",
        "SMOOTH",
        lambda m, k, s, p, c: learned.denoise(m, learned.How.of(s), p, c),
        ("mode", "use_phase", "iterations"), per_bone=False,
    ),
    Method(
        "INTERP", "Linear / Slerp", "Location linear, rotation spherical interpolation between keys", "INBETWEEN",
        lambda m, k, s, p, c: phasemp.interp(m, k, progress=p, cancel=c), min_keys=2,
    ),
    Method(
        "BEZIER", "Bézier", "Per-channel Bézier with Blender's auto-clamped handles between keys", "INBETWEEN",
        lambda m, k, s, p, c: phasemp.bezier(m, k, progress=p, cancel=c), min_keys=2,
    ),
    Method(
        "PHASEMP_INBETWEEN", "PhaseMP (learned)",
        "Fill between the keys with PhaseMP's completion network (Quality: and its motion prior), keys kept exactly "
        "(needs the bone map)", "INBETWEEN",
        lambda m, k, s, p, c: learned.inbetween(m, k, learned.How.of(s), p, c),
        ("mode", "use_phase", "iterations"), per_bone=False, min_keys=2,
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


@dataclass
class Body:
    """What a whole-body method needs besides the take (read on the main thread).

    ``motion``: the armature's motion over the take's frames (PhaseMP
    conventions, joint order of ``rig``, in metres and PhaseMP's frame as
    ``units`` says); ``bone_map``: ``{canonical joint: bone}`` with every
    required joint mapped; ``units``: the rig's units, size and up axis
    (:func:`.units.find_units`).
    """

    motion: phasemp.Motion
    rig: rig_mod.Rig
    bone_map: dict[str, str]
    units: units_mod.RigUnits | None = None

    @property
    def scale(self) -> float:
        """Metres per armature unit."""
        return self.units.unit_m if self.units is not None else 1.0


def root_scale(skeleton: phasemp.Skeleton, bone_map: dict[str, str]) -> float:
    """Canonical metres per metre of the motion root's travel, as
    ``phasemp.retarget(·, bone_map, canonical)`` applies it to a motion on
    ``skeleton`` (found by moving the skeleton's root one metre up)."""
    n = len(skeleton.names)
    t = np.broadcast_to(skeleton.offsets, (2, n, 3)).astype(np.float32)
    t[1, 0, 1] += 1.0
    r = np.zeros((2, n, 4), dtype=np.float32)
    r[..., 0] = 1.0
    probe = phasemp.retarget(phasemp.Motion(skeleton, t, r, 30.0), bone_map, phasemp.canonical_skeleton())
    g = probe.global_positions()[:, 0]
    k = float(g[1, 1] - g[0, 1])
    if not (np.isfinite(k) and k > 1e-9):
        raise TaskError("the rig's hips do not follow its root (check the bone map's Hips)")
    return k


def to_rig(
    canonical_motion: phasemp.Motion,
    skeleton: phasemp.Skeleton,
    bone_map: dict[str, str],
    k: float,
    under: phasemp.Motion | None = None,
) -> phasemp.Motion:
    """A canonical motion back on the rig's ``skeleton`` (``bone_map``:
    ``{canonical joint: bone}``), its hips where the inverse of
    :func:`root_scale`'s ``k`` puts them. ``phasemp.retarget`` scales the
    root's travel by the legs' ratio; ``k`` is measured on the rig itself
    (through its root bone, a master control, the armature's unit), so the
    hips' global position is set here from it for any rig.

    The joints above the hips (a root bone, a rig's master control) are at
    rest, or, with ``under`` (a motion on ``skeleton`` with as many frames),
    keep ``under``'s animation, the hips solved below them so that every
    mapped joint still lands where the canonical motion puts it."""
    back = phasemp.retarget(canonical_motion, {b: j for j, b in bone_map.items()}, skeleton)
    r = skeleton.index(bone_map[phasemp.canonical_skeleton().names[0]])
    want = canonical_motion.global_positions()[:, 0].astype(np.float64) / k
    got = back.global_positions()[:, r].astype(np.float64)
    t = back.translations.astype(np.float64)
    q = back.rotations.astype(np.float64)
    # The joints above the hips are unmapped: identity rotations, so a shift
    # of the hips' local translation shifts their global position by as much.
    t[:, r] += want - got
    parent = int(skeleton.parents[r])
    if under is not None and parent >= 0:
        hips_rot = back.global_rotations()[:, r].astype(np.float64)
        above = []
        j = parent
        while j >= 0:
            above.append(j)
            j = int(skeleton.parents[j])
        t[:, above] = under.translations[:, above]
        q[:, above] = under.rotations[:, above]
        gp = under.global_positions()[:, parent].astype(np.float64)
        inv = qconj(under.global_rotations()[:, parent].astype(np.float64))
        t[:, r] = qrotate(inv, want - gp)
        q[:, r] = qmul(inv, hips_rot)
    return phasemp.Motion(skeleton, t.astype(np.float32), q.astype(np.float32), back.fps)


def run_body(
    method: Method,
    take: take_mod.Take,
    body: Body,
    settings: dict[str, Any],
    progress: Progress | None = None,
    cancel: phasemp.CancelToken | None = None,
) -> dict[str, take_mod.BoneResult]:
    """Runs a whole-body method: armature → canonical (bone map) → method →
    armature. The mapped bones get the result, and so do unmapped bones
    between them (a Mixamo ``Spine`` between ``Hips`` and ``Spine1``: at
    rest, as the retargeting assumes). Bones above the one mapped to the
    canonical root (a root bone carrying the motion, a master control) keep
    their animation, the hips solved below them; the others (fingers, twist
    and IK bones, props) keep their values. Locations change only on the
    bone mapped to the canonical root."""
    canonical = phasemp.canonical_skeleton()
    src = phasemp.retarget(body.motion, body.bone_map, canonical)
    out = method.run(src, take.known(), settings, progress, cancel)
    skel = body.motion.skeleton
    back = to_rig(out, skel, body.bone_map, root_scale(skel, body.bone_map), under=body.motion)
    quats, locs = rig_mod.motion_to_pose(body.rig, back.translations, back.rotations, body.scale)
    bone_at = {body.rig.names[j]: int(body.rig.bone[j]) for j in range(len(body.rig.names)) if body.rig.bone[j] >= 0}
    root_bone = body.bone_map[canonical.names[0]]
    mapped = set(body.bone_map.values())
    # Unmapped joints on the chains between mapped ones.
    between = set()
    for bone in mapped:
        j = int(body.rig.parents[body.rig.names.index(bone)])
        chain = []
        while j >= 0 and body.rig.names[j] not in mapped:
            chain.append(body.rig.names[j])
            j = int(body.rig.parents[j])
        if j >= 0:
            between.update(chain)
    driven = mapped | between
    results: dict[str, take_mod.BoneResult] = {}
    for b in take.bones:
        if b.name not in driven:
            results[b.name] = take_mod.BoneResult(b.rotation.copy(), b.location.copy())
            continue
        i = bone_at[b.name]
        q = align_hemisphere(quats[:, i], b.quaternions())
        rot = q if b.mode == "QUATERNION" else quat_to_euler(q, b.mode, ref=b.rotation)
        loc = locs[:, i].copy() if b.name == root_bone else b.location.copy()
        res = take_mod.BoneResult(rot, loc)
        if method.task == "INBETWEEN":
            take_mod.restore_keys(b, res, take.frames)
        results[b.name] = res
    return results


def run(
    method: Method,
    take: take_mod.Take,
    settings: dict[str, Any],
    progress: Progress | None = None,
    cancel: phasemp.CancelToken | None = None,
    body: Body | None = None,
) -> dict[str, take_mod.BoneResult]:
    """Runs ``method`` on ``take`` (whole-body methods also need ``body``);
    raises :class:`TaskError` for inputs the method cannot use,
    ``phasemp.Cancelled`` when ``cancel`` is set."""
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
        if body is None:
            raise TaskError(f"{method.label} needs the armature's bone map")
        return run_body(method, take, body, settings, progress, cancel)
    return take_mod.process(
        take,
        lambda m, k, p: method.run(m, k, settings, p, cancel),
        _make_motion,
        _read_motion,
        keep_keys=method.task == "INBETWEEN",
        progress=progress,
    )
