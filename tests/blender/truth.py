"""Rig set-ups a user really has, built with Blender's own importer, and the
error of a result against the clean clip (positions of the evaluated pose
bones, in centimetres).

The set-ups (the sample walk renamed to Mixamo's bones, ``Root`` above the
hips):

* ``metres``: *Import → Motion Capture* with scale 0.01 (1 unit = 1 m);
* ``blender_cm``: Blender's default import (scale 1: 1 unit = 1 BVH cm);
* ``fbx_cm``: centimetre bones in a Y-up armature under an object turned 90°
  about X and scaled 0.01, as Mixamo's FBX files import.

Used by the tests (``test_rigs_truth.py``) and by the README's table
(``.venv-bpy/bin/python tests/blender/truth.py [--picture PNG]``, with
the Python that has bpy).
"""

from __future__ import annotations

import gzip
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

if __name__ == "__main__":  # before bpy: Blender reads its user folder at start-up
    import os
    import tempfile

    os.environ["BLENDER_USER_RESOURCES"] = tempfile.mkdtemp(prefix="phasemp-blender-")

import bpy  # noqa: E402
import mathutils  # noqa: E402
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
WALK = ROOT / "samples" / "bandai" / "dataset-1_walk_proud_001.bvh.gz"
RUN = ROOT / "samples" / "bandai" / "dataset-1_run_proud_001.bvh.gz"

MIXAMO = {
    "joint_Root": "Root",
    "Hips": "mixamorig:Hips",
    "Spine": "mixamorig:Spine1",
    "Chest": "mixamorig:Spine2",
    "Neck": "mixamorig:Neck",
    "Head": "mixamorig:Head",
    "Shoulder_L": "mixamorig:LeftShoulder",
    "UpperArm_L": "mixamorig:LeftArm",
    "LowerArm_L": "mixamorig:LeftForeArm",
    "Hand_L": "mixamorig:LeftHand",
    "Shoulder_R": "mixamorig:RightShoulder",
    "UpperArm_R": "mixamorig:RightArm",
    "LowerArm_R": "mixamorig:RightForeArm",
    "Hand_R": "mixamorig:RightHand",
    "UpperLeg_L": "mixamorig:LeftUpLeg",
    "LowerLeg_L": "mixamorig:LeftLeg",
    "Foot_L": "mixamorig:LeftFoot",
    "Toes_L": "mixamorig:LeftToeBase",
    "UpperLeg_R": "mixamorig:RightUpLeg",
    "LowerLeg_R": "mixamorig:RightLeg",
    "Foot_R": "mixamorig:RightFoot",
    "Toes_R": "mixamorig:RightToeBase",
}
BODY = [b for b in MIXAMO.values() if b != "Root"]  # the 21 bones the error is taken on


@dataclass(frozen=True)
class Setup:
    name: str
    label: str
    import_scale: float  # BVH units → Blender units at import
    object_scale: float
    fbx_axes: bool  # Y-up armature data under an object turned +90° about X
    cm_per_world_unit: float


SETUPS = (
    Setup("metres", "imported in metres (scale 0.01)", 0.01, 1.0, False, 100.0),
    Setup("blender_cm", "Blender's default import (1 unit = 1 BVH cm)", 1.0, 1.0, False, 1.0),
    Setup("fbx_cm", "cm bones under an object scaled 0.01 (as Mixamo FBX files import)", 1.0, 0.01, True, 100.0),
)
SETUP = {s.name: s for s in SETUPS}


def clip_bvh(folder: Path, fps: float, frames: int, source: Path = WALK) -> Path:
    """A sample clip (default the walk) as a BVH at ``fps`` (resampled by phasemp),
    ``frames`` long (or as long as the clip, when shorter; :func:`clip_frames`)."""
    import phasemp

    name = source.name.split(".")[0]
    path = folder / f"{name}_{fps:g}fps_{frames}.bvh"
    if not path.exists():
        raw = folder / f"{name}.bvh"
        raw.write_bytes(gzip.decompress(source.read_bytes()))
        m = phasemp.load_bvh(raw)
        if abs(m.fps - fps) > 1e-3:
            m = phasemp.resample(m, fps)
        phasemp.save_bvh(m.slice(0, min(frames, m.frames)), path)
    return path


def clip_frames(path: Path) -> int:
    """Frames of a BVH file written by :func:`clip_bvh`."""
    import phasemp

    return int(phasemp.load_bvh(path).frames)


def import_rig(bvh: Path, setup: Setup, rotate_mode: str = "QUATERNION", frame_start: int = 1) -> Any:
    """A new empty scene with ``bvh`` imported by Blender's own importer in
    ``setup``, bones renamed to Mixamo's; the scene's rate and range follow
    the file. Returns the armature object."""
    bpy.ops.wm.read_homefile(use_empty=True)
    axes = {"axis_forward": "-Z", "axis_up": "Y"}
    if setup.fbx_axes:
        axes = {"axis_forward": "Y", "axis_up": "Z"}  # no axis conversion: the data stays Y up
    bpy.ops.import_anim.bvh(
        filepath=str(bvh), global_scale=setup.import_scale, rotate_mode=rotate_mode, frame_start=frame_start,
        update_scene_fps=True, update_scene_duration=True, **axes,
    )
    obj = bpy.context.active_object
    assert obj is not None and obj.type == "ARMATURE"
    for old, new in MIXAMO.items():
        obj.data.bones[old].name = new
    obj.scale = (setup.object_scale,) * 3
    if setup.fbx_axes:
        obj.rotation_euler = (math.pi / 2, 0.0, 0.0)
    bpy.context.view_layer.update()
    return obj


def positions(obj: Any, frames: np.ndarray, cm_per_unit: float, bones: list[str] = BODY) -> np.ndarray:
    """``(F, B, 3)`` world heads of ``bones`` on ``frames`` (the evaluated pose), cm."""
    scene = bpy.context.scene
    here = scene.frame_current
    out = np.empty((len(frames), len(bones), 3))
    try:
        for i, f in enumerate(frames):
            scene.frame_set(int(f))
            mw = obj.matrix_world
            for j, b in enumerate(bones):
                out[i, j] = mw @ obj.pose.bones[b].head
    finally:
        scene.frame_set(here)
    return out * cm_per_unit


def error_cm(got: np.ndarray, truth: np.ndarray, mask: np.ndarray | None = None) -> float:
    """Mean joint position error (cm) over the frames of ``mask`` (default all)."""
    d = np.linalg.norm(got - truth, axis=-1)
    if mask is not None:
        d = d[mask]
    return float(d.mean())


def fcurves(action: Any) -> list[Any]:
    if not hasattr(action, "layers"):
        return list(action.fcurves)
    return [fc for layer in action.layers for strip in layer.strips for cb in strip.channelbags for fc in cb.fcurves]


def keep_only_keys(action: Any, frames: np.ndarray) -> None:
    """Every F-curve of the action reduced to its keys on ``frames``, with
    Blender's own auto-clamped Bézier handles between them."""
    for fc in fcurves(action):
        n = len(fc.keyframe_points)
        co = np.empty(2 * n, dtype=np.float32)
        fc.keyframe_points.foreach_get("co", co)
        co = co.reshape(n, 2)
        kept = co[np.isin(np.round(co[:, 0]).astype(int), frames)]
        fc.keyframe_points.clear()
        fc.keyframe_points.add(len(kept))
        fc.keyframe_points.foreach_set("co", kept.ravel())
        for kp in fc.keyframe_points:
            kp.interpolation = "BEZIER"
            kp.handle_left_type = kp.handle_right_type = "AUTO_CLAMPED"
        fc.update()


def jitter(action: Any, setup: Setup, seed: int = 3, degrees: float = 2.0, root_cm: float = 1.0) -> None:
    """Noise on every key: each bone's rotation turned by a random rotation
    (``degrees`` per axis, standard deviation), the hips' location moved by
    ``root_cm`` per axis (in the rig's units)."""
    rng = np.random.default_rng(seed)
    curves: dict[tuple[str, str], dict[int, Any]] = {}
    for fc in fcurves(action):
        bone = fc.data_path.split('"')[1]
        prop = fc.data_path.rsplit(".", 1)[1]
        curves.setdefault((bone, prop), {})[fc.array_index] = fc

    def read(fc: Any) -> np.ndarray:
        n = len(fc.keyframe_points)
        co = np.empty(2 * n, dtype=np.float32)
        fc.keyframe_points.foreach_get("co", co)
        return co.reshape(n, 2)

    def write(fc: Any, co: np.ndarray) -> None:
        fc.keyframe_points.foreach_set("co", co.astype(np.float32).ravel())
        fc.update()

    for (bone, prop), fcs in curves.items():
        if prop == "rotation_quaternion" and len(fcs) == 4:
            co = [read(fcs[i]) for i in range(4)]
            q = np.stack([c[:, 1] for c in co], axis=1).astype(np.float64)
            v = rng.normal(scale=math.radians(degrees), size=(len(q), 3))
            a = np.linalg.norm(v, axis=1, keepdims=True)
            dq = np.concatenate([np.cos(a / 2), np.sin(a / 2) * v / np.maximum(a, 1e-12)], axis=1)
            w1, x1, y1, z1 = q.T
            w2, x2, y2, z2 = dq.T
            out = np.stack([
                w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
            ], axis=1)
            for i in range(4):
                co[i][:, 1] = out[:, i]
                write(fcs[i], co[i])
        elif prop == "rotation_euler":
            for fc in fcs.values():
                co = read(fc)
                co[:, 1] += rng.normal(scale=math.radians(degrees), size=len(co))
                write(fc, co)
        elif prop == "location" and bone == "mixamorig:Hips":
            unit = root_cm / setup.cm_per_world_unit / setup.object_scale
            for fc in fcs.values():
                co = read(fc)
                co[:, 1] += rng.normal(scale=unit, size=len(co))
                write(fc, co)


def run_op(op: Callable[..., set[str]], **kw: Any) -> Any:
    assert op(**kw) == {"FINISHED"}
    return bpy.context.active_object.animation_data.action


@dataclass
class Errors:
    blender_bezier: float
    addon_bezier: float
    learned_inbetween: float
    butterworth: float
    learned_smooth: float  # the panel's default mode (fast)
    learned_smooth_quality: float

    def row(self, label: str) -> str:
        v = (
            self.blender_bezier, self.addon_bezier, self.learned_inbetween, self.butterworth, self.learned_smooth,
            self.learned_smooth_quality,
        )
        return f"| {label} | " + " | ".join(f"{x:.1f}" for x in v) + " |"


def measure(
    folder: Path, setup: Setup, fps: float = 24.0, frames: int = 121, every: int = 30, iterations: int = 35,
    rotate_mode: str = "QUATERNION",
) -> Errors:
    """The errors of the README's table for one set-up (cm): the learned
    methods in the panel's default mode (fast), the smooth also in quality
    mode (``iterations`` per clip)."""
    bvh = clip_bvh(folder, fps, frames)
    span = np.arange(1, frames + 1)
    key_frames = np.unique(np.append(span[::every], span[-1]))
    between = ~np.isin(span, key_frames)

    obj = import_rig(bvh, setup, rotate_mode)
    truth = positions(obj, span, setup.cm_per_world_unit)
    s = bpy.context.scene.phasemp
    s.range_mode = "ACTION"
    original = obj.animation_data.action
    keep_only_keys(original, key_frames)
    blender = error_cm(positions(obj, span, setup.cm_per_world_unit), truth, between)
    run_op(bpy.ops.phasemp.inbetween, inbetween_method="BEZIER")
    addon = error_cm(positions(obj, span, setup.cm_per_world_unit), truth, between)
    obj.animation_data.action = original
    run_op(bpy.ops.phasemp.inbetween, inbetween_method="PHASEMP_INBETWEEN")
    learned = error_cm(positions(obj, span, setup.cm_per_world_unit), truth, between)

    obj = import_rig(bvh, setup, rotate_mode)
    original = obj.animation_data.action
    jitter(original, setup)
    s = bpy.context.scene.phasemp
    s.range_mode = "ACTION"
    run_op(bpy.ops.phasemp.smooth, smooth_method="BUTTERWORTH")
    butter = error_cm(positions(obj, span, setup.cm_per_world_unit), truth)
    obj.animation_data.action = original
    run_op(bpy.ops.phasemp.smooth, smooth_method="PHASEMP_DENOISE")
    smooth = error_cm(positions(obj, span, setup.cm_per_world_unit), truth)
    obj.animation_data.action = original
    run_op(bpy.ops.phasemp.smooth, smooth_method="PHASEMP_DENOISE", mode="QUALITY", iterations=iterations)
    quality = error_cm(positions(obj, span, setup.cm_per_world_unit), truth)
    return Errors(blender, addon, learned, butter, smooth, quality)


TOES = ["mixamorig:LeftToeBase", "mixamorig:RightToeBase"]
PLANTED_CM = 0.5  # a capture's toe slower than this (cm per frame, horizontally) is planted


@dataclass
class Feet:
    """Toe speeds (cm per frame, horizontal) on the in-between frames where
    the capture's own toe is planted."""

    planted: int  # (frame, toe) pairs planted in the capture, between the keys
    blender_bezier: float
    learned_inbetween: float


def toe_speeds(p: np.ndarray) -> np.ndarray:
    """``(F, 2)`` horizontal speeds (Blender's world is Z up) of ``(F, 2, 3)`` toe positions; frame 0 copies frame 1."""
    v = np.linalg.norm(np.diff(p[:, :, :2], axis=0), axis=-1)
    return np.concatenate([v[:1], v])


def feet(folder: Path, source: Path, setup: Setup, fps: float = 24.0, frames: int = 121, every: int = 30) -> Feet:
    """Keys every ``every`` frames of ``source`` imported in ``setup``: how fast the
    toes of Blender's Bézier keys and of the learned in-between slide where the
    capture's stand."""
    bvh = clip_bvh(folder, fps, frames, source)
    span = np.arange(1, clip_frames(bvh) + 1)
    key_frames = np.unique(np.append(span[::every], span[-1]))
    between = ~np.isin(span, key_frames)
    obj = import_rig(bvh, setup)
    truth = toe_speeds(positions(obj, span, setup.cm_per_world_unit, TOES))
    planted = (truth < PLANTED_CM) & between[:, None]
    bpy.context.scene.phasemp.range_mode = "ACTION"
    keep_only_keys(obj.animation_data.action, key_frames)
    blender = toe_speeds(positions(obj, span, setup.cm_per_world_unit, TOES))
    run_op(bpy.ops.phasemp.inbetween, inbetween_method="PHASEMP_INBETWEEN")
    learned = toe_speeds(positions(obj, span, setup.cm_per_world_unit, TOES))
    return Feet(int(planted.sum()), float(blender[planted].mean()), float(learned[planted].mean()))


# ---------------------------------------------------------------------------
# What real rigs bring
# ---------------------------------------------------------------------------

EXTRA_BONES = ("mixamorig:LeftHandIndex1", "mixamorig:LeftHandIndex2", "mixamorig:LeftForeArmTwist", "IK_Foot_L", "ctrl.prop")


def add_extra_bones(obj: Any) -> None:
    """Finger, twist, IK and control bones, keyed (a finger curl, an IK
    target sliding): none of them is in the bone map."""
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode="EDIT")
    eb = obj.data.edit_bones
    hand, fore = eb["mixamorig:LeftHand"], eb["mixamorig:LeftForeArm"]
    d = (hand.tail - hand.head).normalized() * (hand.length or 1.0) * 0.5
    f1 = eb.new(EXTRA_BONES[0])
    f1.head, f1.tail, f1.parent = hand.tail, hand.tail + d, hand
    f2 = eb.new(EXTRA_BONES[1])
    f2.head, f2.tail, f2.parent = f1.tail, f1.tail + d, f1
    tw = eb.new(EXTRA_BONES[2])
    tw.head, tw.tail, tw.parent = fore.head, fore.head + (fore.tail - fore.head) * 0.5, fore
    foot = eb["mixamorig:LeftFoot"]
    ik = eb.new(EXTRA_BONES[3])
    ik.head, ik.tail = foot.head, foot.head + (foot.tail - foot.head)
    prop = eb.new(EXTRA_BONES[4])
    prop.head, prop.tail = (0.0, 0.0, 0.0), (0.0, 0.0, hand.length or 1.0)
    bpy.ops.object.mode_set(mode="OBJECT")
    lo, hi = (int(round(f)) for f in obj.animation_data.action.frame_range)
    for name in EXTRA_BONES:
        pb = obj.pose.bones[name]
        pb.rotation_mode = "XYZ" if name.endswith("1") else "QUATERNION"
    for f in range(lo, hi + 1, 10):
        w = (f - lo) / max(hi - lo, 1)
        for name in EXTRA_BONES:
            pb = obj.pose.bones[name]
            if pb.rotation_mode == "XYZ":
                pb.rotation_euler = (0.8 * w, 0.0, 0.1)
                pb.keyframe_insert("rotation_euler", frame=f)
            else:
                pb.rotation_quaternion = (math.cos(0.3 * w), math.sin(0.3 * w), 0.0, 0.0)
                pb.keyframe_insert("rotation_quaternion", frame=f)
            if name in ("IK_Foot_L", "ctrl.prop"):
                pb.location = (0.0, w * 10.0, 0.0)
                pb.keyframe_insert("location", frame=f)


def root_carries_motion(obj: Any) -> None:
    """Moves the hips' travel over the ground onto the ``Root`` bone above
    them (as game rigs carry root motion), every world position unchanged."""
    action = obj.animation_data.action
    root, hips = obj.data.bones["Root"], obj.data.bones["mixamorig:Hips"]
    r_root = np.array(root.matrix_local.to_3x3())
    r_hips = np.array(hips.matrix_local.to_3x3())
    up = np.array(obj.matrix_world.to_3x3().inverted() @ mathutils.Vector((0.0, 0.0, 1.0)))
    up /= np.linalg.norm(up)
    curves = {(fc.data_path.split('"')[1], fc.data_path.rsplit(".", 1)[1], fc.array_index): fc for fc in fcurves(action)}
    hl = [curves[("mixamorig:Hips", "location", i)] for i in range(3)]
    rl = [curves.get(("Root", "location", i)) for i in range(3)]
    n = len(hl[0].keyframe_points)
    co = [np.empty(2 * n, dtype=np.float32) for _ in range(3)]
    for i in range(3):
        hl[i].keyframe_points.foreach_get("co", co[i])
    co = [c.reshape(n, 2) for c in co]
    loc = np.stack([c[:, 1] for c in co], axis=1).astype(np.float64)
    # The hips' head in armature space is rest head + rest rotation · location.
    travel = (np.array(hips.head_local) + loc @ r_hips.T)
    travel -= np.outer(travel @ up, up)  # over the ground only
    root_loc = travel @ r_root  # R_root^T · travel, per row
    hips_loc = loc - travel @ r_hips  # loc − R_hips^T · travel
    for i in range(3):
        co[i][:, 1] = hips_loc[:, i]
        hl[i].keyframe_points.foreach_set("co", co[i].ravel())
        hl[i].update()
        fc = rl[i]
        if fc is None:  # the Root bone had no location curve
            path = 'pose.bones["Root"].location'
            if hasattr(action, "layers"):
                fc = action.layers[0].strips[0].channelbag(obj.animation_data.action_slot).fcurves.new(path, index=i)
            else:
                fc = action.fcurves.new(path, index=i)
        fc.keyframe_points.clear()
        fc.keyframe_points.add(n)
        c = co[i].copy()
        c[:, 1] = root_loc[:, i]
        fc.keyframe_points.foreach_set("co", c.ravel())
        fc.update()


def add_nla_track(obj: Any) -> Any:
    """An NLA track under the active action holding another take (a copy of
    the clip, shifted in time); returns the strip."""
    other = obj.animation_data.action.copy()
    other.name = "other_take"
    track = obj.animation_data.nla_tracks.new()
    track.name = "earlier takes"
    strip = track.strips.new("other_take", int(bpy.context.scene.frame_start) + 7, other)
    return strip


# ---------------------------------------------------------------------------
# The README's table and picture: python tests/blender/truth.py [--picture PNG]
# ---------------------------------------------------------------------------

PARENTS = {  # the 21 body bones' parents (the canonical hierarchy)
    MIXAMO[j]: MIXAMO[p] for j, p in (
        ("Spine", "Hips"), ("Chest", "Spine"), ("Neck", "Chest"), ("Head", "Neck"),
        ("Shoulder_L", "Chest"), ("UpperArm_L", "Shoulder_L"), ("LowerArm_L", "UpperArm_L"), ("Hand_L", "LowerArm_L"),
        ("Shoulder_R", "Chest"), ("UpperArm_R", "Shoulder_R"), ("LowerArm_R", "UpperArm_R"), ("Hand_R", "LowerArm_R"),
        ("UpperLeg_L", "Hips"), ("LowerLeg_L", "UpperLeg_L"), ("Foot_L", "LowerLeg_L"), ("Toes_L", "Foot_L"),
        ("UpperLeg_R", "Hips"), ("LowerLeg_R", "UpperLeg_R"), ("Foot_R", "LowerLeg_R"), ("Toes_R", "Foot_R"),
    )
}


def _tubes(points: dict[str, np.ndarray], radius: float) -> tuple[list[Any], list[Any]]:
    """Vertices and faces of a tube along every bone of a pose (``points``:
    bone name → head position)."""
    verts: list[Any] = []
    faces: list[Any] = []
    n = 8
    for child, parent in PARENTS.items():
        a, b = points[parent], points[child]
        d = b - a
        length = float(np.linalg.norm(d))
        if length < 1e-6:
            continue
        d /= length
        u = np.cross(d, [0.0, 0.0, 1.0] if abs(d[2]) < 0.9 else [1.0, 0.0, 0.0])
        u /= np.linalg.norm(u)
        v = np.cross(d, u)
        base = len(verts)
        for end in (a, b):
            for k in range(n):
                t = 2 * math.pi * k / n
                verts.append(tuple(end + radius * (math.cos(t) * u + math.sin(t) * v)))
        for k in range(n):
            k2 = (k + 1) % n
            faces.append((base + k, base + k2, base + n + k2, base + n + k))
        faces.append(tuple(base + k for k in range(n)))
        faces.append(tuple(base + n + k for k in reversed(range(n))))
    return verts, faces


def picture(folder: Path, path: Path, fps: float = 24.0, frames: int = 121, every: int = 30) -> None:
    """Renders (Workbench, headless) the original, Blender's keys-only curves
    and the learned in-between over the key gap where Blender's curves err
    most: one row each, a pose every 6 frames (spread out as on a film
    strip), the two keys light."""
    setup = SETUP["blender_cm"]
    bvh = clip_bvh(folder, fps, frames)
    span = np.arange(1, frames + 1)
    keys = np.unique(np.append(span[::every], span[-1]))
    obj = import_rig(bvh, setup)
    rows = {"original": positions(obj, span, 0.01)}  # metres
    original = obj.animation_data.action
    keep_only_keys(original, keys)
    rows["keys only (Blender's Bézier)"] = positions(obj, span, 0.01)
    run_op(bpy.ops.phasemp.inbetween, inbetween_method="PHASEMP_INBETWEEN")
    rows["learned in-between"] = positions(obj, span, 0.01)
    err = np.linalg.norm(rows["keys only (Blender's Bézier)"] - rows["original"], axis=-1).mean(axis=1)
    gaps = [(int(a), int(b)) for a, b in zip(keys[:-1], keys[1:])]
    lo, hi = max(gaps, key=lambda g: err[g[0] - 1 : g[1]].mean())
    shown = list(range(lo, hi + 1, 6)) + ([hi] if (hi - lo) % 6 else [])

    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    colours = {"original": (0.6, 0.6, 0.6), "keys only (Blender's Bézier)": (0.9, 0.4, 0.2), "learned in-between": (0.25, 0.5, 0.95)}
    hips = rows["original"][lo - 1 : hi, 0]
    travel = hips[-1] - hips[0]
    travel[2] = 0.0
    ahead = travel / max(float(np.linalg.norm(travel)), 1e-9)  # the walking direction (horizontal)
    centre = hips.mean(axis=0)
    row_gap, spacing = 2.2, 0.45  # metres between rows; extra spacing between poses, as on a film strip
    for r, (label, pos) in enumerate(rows.items()):
        for n, f in enumerate(shown):
            shift = ahead * spacing * (n - (len(shown) - 1) / 2) + np.array([0.0, 0.0, -row_gap * r])
            pts = {b: pos[f - 1, i] - centre + shift for i, b in enumerate(BODY)}
            verts, faces = _tubes(pts, 0.022)
            mesh = bpy.data.meshes.new(f"{label}.{f}")
            mesh.from_pydata(verts, [], faces)
            ob = bpy.data.objects.new(mesh.name, mesh)
            c = np.array(colours[label])
            if f in (lo, hi):  # the keys: the same in every row
                c = 0.3 * c + 0.7
            ob.color = (*c, 1.0)
            scene.collection.objects.link(ob)
        text = bpy.data.curves.new(f"label.{r}", type="FONT")
        text.body = label
        text.size = 0.22
        t = bpy.data.objects.new(text.name, text)
        t.color = (0.9, 0.9, 0.9, 1.0)
        # In the picture plane (the camera looks along −X), above the row's left end.
        t.rotation_euler = (math.pi / 2, 0.0, math.pi / 2)
        start = ahead * (spacing * (len(shown) - 1) / 2 + 0.9)  # the leading end: the picture's left
        t.location = (0.0, float(start[1]), 0.95 - row_gap * r)
        scene.collection.objects.link(t)
    # The walk travels along Blender's −Y: look at it from the side (+X), orthographic.
    cam = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    scene.collection.objects.link(cam)
    cam.data.type = "ORTHO"
    cam.data.ortho_scale = 6.9
    cam.location = (8.0, 0.0, 0.05 - row_gap)
    cam.rotation_euler = (math.pi / 2, 0.0, math.pi / 2)
    scene.camera = cam
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.display.shading.color_type = "OBJECT"
    scene.display.shading.light = "STUDIO"
    scene.render.resolution_x, scene.render.resolution_y = 600, 600
    scene.world = bpy.data.worlds.new("world")
    scene.world.color = (0.03, 0.03, 0.035)
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGB"
    scene.render.image_settings.compression = 100
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    gap = slice(lo, hi - 1)  # the frames strictly between the two keys (0-based lo..hi-2 = frames lo+1..hi-1)
    errs = {k: float(np.linalg.norm(v[gap] - rows["original"][gap], axis=-1).mean() * 100) for k, v in rows.items()}
    print(f"wrote {path}: frames {lo}–{hi} every 6 (the keys light); error between the keys: "
          + ", ".join(f"{k} {e:.1f} cm" for k, e in errs.items() if k != "original"))


def main() -> int:
    import argparse
    import glob
    import os
    import tempfile

    ap = argparse.ArgumentParser(description="The learned methods against the truth on three rig set-ups.")
    ap.add_argument("--zip", default=None, help="the extension zip (default: dist/phasemp-*.zip)")
    ap.add_argument("--picture", type=Path, default=None, help="also render the in-between picture to this PNG")
    ap.add_argument("--fps", type=float, default=24.0)
    ap.add_argument("--iterations", type=int, default=35)
    args = ap.parse_args()
    zips = [args.zip] if args.zip else sorted(glob.glob(str(ROOT / "dist" / "phasemp-*.zip")))
    if not zips:
        raise SystemExit("no dist/phasemp-*.zip: run scripts/build_extension first")
    import addon_utils

    assert os.environ.get("BLENDER_USER_RESOURCES"), "run as a script (it sets a temporary Blender user folder)"
    bpy.ops.extensions.package_install_files(filepath=zips[-1], repo="user_default", enable_on_install=True)
    folder = Path(tempfile.mkdtemp(prefix="phasemp-truth-"))
    try:
        print("| rig set-up | Blender's own Bézier keys | add-on Bézier | learned in-between | add-on Butterworth "
              "| learned smooth | learned smooth, quality |")
        print("|---|---:|---:|---:|---:|---:|---:|")
        for s in SETUPS:
            print(measure(folder, s, fps=args.fps, iterations=args.iterations).row(s.label), flush=True)
        if args.picture:
            picture(folder, args.picture, fps=args.fps)
    finally:
        addon_utils.disable("bl_ext.user_default.phasemp", default_set=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
