"""bpy ⇄ arrays: read an armature's action, write a new one.

Fast paths only: keys are read with ``foreach_get`` and written with
``keyframe_points.add`` + ``foreach_set``; joint positions come from FK on
arrays (``phasemp``), never from ``frame_set``.

Actions differ by Blender version: 4.4 and later keep keys in slotted
channelbags (``action.layers[0].strips[0].channelbag(slot)``); 4.2 has
``action.fcurves`` (removed in 5.0). :func:`action_fcurves` hides this.
"""

from __future__ import annotations

from typing import Any

import bpy
import numpy as np
import phasemp

from ..core import rig as rig_mod
from ..core import take as take_mod
from ..core.tasks import TaskError

ROTATION_MODES = ("QUATERNION", "XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")


# ---------------------------------------------------------------------------
# Actions, slots, F-curves
# ---------------------------------------------------------------------------


def is_slotted(action: Any) -> bool:
    """True for 4.4+ (layered, slotted) actions."""
    return hasattr(action, "layers")


def current_action(obj: Any) -> tuple[Any, Any]:
    """The object's action and (4.4+) its slot; ``(None, None)`` without one."""
    ad = obj.animation_data
    if ad is None or ad.action is None:
        return None, None
    return ad.action, getattr(ad, "action_slot", None)


def action_fcurves(action: Any, slot: Any) -> Any:
    """The F-curves of ``slot`` in ``action`` (a bpy collection; may be empty)."""
    if not is_slotted(action):
        return action.fcurves
    if slot is None:
        return []
    for layer in action.layers:
        for strip in layer.strips:
            cb = strip.channelbag(slot)
            if cb is not None:
                return cb.fcurves
    return []


def _channelbag(action: Any, slot: Any) -> Any:
    for layer in action.layers:
        for strip in layer.strips:
            cb = strip.channelbag(slot)
            if cb is not None:
                return cb
    return action.layers[0].strips[0].channelbag(slot, ensure=True)


def _new_fcurve(action: Any, slot: Any, path: str, index: int, group: str) -> Any:
    if not is_slotted(action):
        return action.fcurves.new(path, index=index, action_group=group)
    cb = _channelbag(action, slot)
    fc = cb.fcurves.new(path, index=index)
    grp = next((g for g in cb.groups if g.name == group), None) or cb.groups.new(group)
    fc.group = grp
    return fc


def read_keys(fc: Any) -> take_mod.Channel:
    """An F-curve's keys as arrays (float32 values widened exactly)."""
    n = len(fc.keyframe_points)
    co = np.empty(2 * n, dtype=np.float32)
    fc.keyframe_points.foreach_get("co", co)
    both = co.reshape(n, 2).T.astype(np.float64)
    return take_mod.Channel(frames=both[0], values=both[1])


def action_key_range(action: Any, slot: Any) -> tuple[int, int] | None:
    """First and last keyed frame (rounded outwards) of the slot's F-curves."""
    lo, hi = np.inf, -np.inf
    for fc in action_fcurves(action, slot):
        if len(fc.keyframe_points):
            a, b = fc.range()
            lo, hi = min(lo, a), max(hi, b)
    if lo > hi:
        return None
    return int(np.floor(lo + 1e-4)), int(np.ceil(hi - 1e-4))


# ---------------------------------------------------------------------------
# Reading
# ---------------------------------------------------------------------------


def _bone_curves(fcurves: Any, bones: Any) -> dict[tuple[str, str], dict[int, Any]]:
    out: dict[tuple[str, str], dict[int, Any]] = {}
    for fc in fcurves:
        p = take_mod.parse_data_path(fc.data_path)
        if p is None or p[0] not in bones:
            continue
        # An F-curve without keys (or muted) does not animate: the bone holds its value.
        if not len(fc.keyframe_points) or fc.mute:
            continue
        if p[1] in ("location", "rotation_quaternion", "rotation_euler", "rotation_axis_angle"):
            out.setdefault(p, {})[fc.array_index] = fc
    return out


def read_take(obj: Any, action: Any, slot: Any, frame_start: int, frame_end: int, fps: float) -> take_mod.Take:
    """The animated bones of ``action`` on frames ``frame_start..frame_end``.

    Raises :class:`TaskError` for bones whose rotation mode cannot be used.
    """
    frames = np.arange(frame_start, frame_end + 1, dtype=np.int64)
    curves = _bone_curves(action_fcurves(action, slot), obj.pose.bones)
    bones = []
    axis_angle = []
    for pb in obj.pose.bones:
        name, mode = pb.name, pb.rotation_mode
        if mode not in ROTATION_MODES:
            if (name, "rotation_axis_angle") in curves:
                axis_angle.append(name)
            mode = "QUATERNION"  # not animated in a usable mode: ignored below
        rot_prop, size = take_mod.rotation_prop(mode)
        animated = {p for p in ("location", rot_prop) if (name, p) in curves}
        if pb.rotation_mode not in ROTATION_MODES:
            animated.discard(rot_prop)
        if not animated:
            continue
        keys = {}
        arrays = {}
        for prop, n in (("location", 3), (rot_prop, size)):
            cur = np.array(getattr(pb, prop), dtype=np.float64)
            arr = np.empty((len(frames), n))
            fcs = curves.get((name, prop), {})
            for i in range(n):
                fc = fcs.get(i)
                if fc is None:
                    arr[:, i] = cur[i]
                    continue
                ch = read_keys(fc)
                keys[(prop, i)] = ch
                arr[:, i] = take_mod.bake(ch, frames, fc.evaluate)
            arrays[prop] = arr
        bones.append(
            take_mod.BoneTake(name, mode, arrays[rot_prop], arrays["location"], animated=animated, keys=keys)
        )
    if axis_angle:
        raise TaskError(
            "bones with Axis Angle rotation: " + ", ".join(axis_angle)
            + " (set their rotation mode to Quaternion or an Euler order, or bake them first)"
        )
    return take_mod.Take(frames=frames, fps=fps, bones=bones)


def read_rig(obj: Any, scale: float = 1.0, frame: Any = None) -> rig_mod.Rig:
    """The armature's rest pose (bone order of ``obj.data.bones``); ``scale``
    and ``frame``: metres per armature unit and armature space → PhaseMP's
    frame (:class:`..core.units.RigUnits`; default: armature units, Z up)."""
    bones = obj.data.bones
    n = len(bones)
    mats = np.empty(16 * n, dtype=np.float32)
    heads = np.empty(3 * n, dtype=np.float32)
    bones.foreach_get("matrix_local", mats)
    bones.foreach_get("head_local", heads)
    # foreach_get flattens each 4×4 matrix column by column.
    rot = mats.reshape(n, 4, 4).transpose(0, 2, 1)[:, :3, :3]
    names = [b.name for b in bones]
    parents = [b.parent.name if b.parent else None for b in bones]
    return rig_mod.build_rig(names, parents, rot, heads.reshape(n, 3), scale, frame)


def rest_heads(obj: Any) -> tuple[dict[str, np.ndarray], dict[str, str | None]]:
    """Every bone's rest head (armature space and units) and parent name."""
    bones = obj.data.bones
    heads = np.empty(3 * len(bones), dtype=np.float32)
    bones.foreach_get("head_local", heads)
    h = heads.reshape(-1, 3).astype(np.float64)
    return {b.name: h[i] for i, b in enumerate(bones)}, {b.name: (b.parent.name if b.parent else None) for b in bones}


def motion_from_take(
    obj: Any, take: take_mod.Take, scale: float = 1.0, frame: Any = None
) -> tuple[phasemp.Motion, rig_mod.Rig]:
    """The armature's motion over the take's frames as a PhaseMP motion (Y up,
    ``scale`` metres per armature unit, armature space turned by ``frame``;
    FK-correct); bones without animation hold their current pose."""
    rig = read_rig(obj, scale, frame)
    bones = obj.data.bones
    f = len(take.frames)
    quats = np.zeros((f, len(bones), 4))
    locs = np.zeros((f, len(bones), 3))
    by_name = {b.name: b for b in take.bones}
    for i, b in enumerate(bones):
        pb = obj.pose.bones[b.name]
        t = by_name.get(b.name)
        if t is not None:
            quats[:, i] = t.quaternions()
            locs[:, i] = t.location
        else:
            mode = pb.rotation_mode
            if mode == "QUATERNION":
                q = np.array(pb.rotation_quaternion)
            elif mode in ROTATION_MODES:
                from ..core.rotations import euler_to_quat

                q = euler_to_quat(np.array(pb.rotation_euler), mode)
            else:
                q = np.array([1.0, 0.0, 0.0, 0.0])
            quats[:, i] = q
            locs[:, i] = np.array(pb.location)
    trans, rots = rig_mod.pose_to_motion(rig, quats, locs, scale)
    skel = phasemp.Skeleton(rig.names, rig.parents.tolist(), rig.offsets.astype(np.float32))
    return phasemp.Motion(skel, trans.astype(np.float32), rots.astype(np.float32), take.fps), rig


# ---------------------------------------------------------------------------
# Writing
# ---------------------------------------------------------------------------


_KEY_ATTRS = (
    ("handle_left", np.float32, 2),
    ("handle_right", np.float32, 2),
    ("interpolation", np.int32, 1),
    ("handle_left_type", np.int32, 1),
    ("handle_right_type", np.int32, 1),
    ("easing", np.int32, 1),
)


def _write_curve(fc: Any, frames: np.ndarray, values: np.ndarray, known: take_mod.Channel | None = None) -> None:
    """Replaces the keys of ``fc`` on ``frames[0]..frames[-1]`` by one key per
    frame with ``values``; keys outside the range stay as they were (with
    their handles and interpolation). ``known``: the curve's keys when the
    caller has them already (saves reading them again)."""
    kp = fc.keyframe_points
    n = len(kp)
    m = len(frames)
    if known is not None and len(known.frames) == n:
        if n == m and np.array_equal(known.frames, frames):
            # Baked on the same frames: new values into the same keys (their
            # interpolation and handle types are kept).
            co = np.empty((m, 2), dtype=np.float32)
            co[:, 0] = frames
            co[:, 1] = values
            kp.foreach_set("co", co.ravel())
            _recalc_handles(fc)
            return
        x = known.frames
        co_old = np.empty((n, 2), dtype=np.float32)
        co_old[:, 0] = known.frames
        co_old[:, 1] = known.values
    else:
        co_old = np.empty(2 * n, dtype=np.float32)
        kp.foreach_get("co", co_old)
        co_old = co_old.reshape(n, 2)
        x = co_old[:, 0]
    before = x < frames[0] - 1e-4
    after = x > frames[-1] + 1e-4
    nb, na = int(before.sum()), int(after.sum())
    total = nb + m + na
    # Enum and handle attributes have no fast foreach path: read them only
    # when keys outside the range must keep theirs.
    old: dict[str, np.ndarray] = {}
    if nb or na:
        for attr, dt, w in _KEY_ATTRS:
            a = np.empty(w * n, dtype=dt)
            kp.foreach_get(attr, a)
            old[attr] = a.reshape(n, w) if w > 1 else a
    kp.clear()
    kp.add(total)
    co = np.empty((total, 2), dtype=np.float32)
    co[:nb] = co_old[before]
    co[nb : nb + m, 0] = frames
    co[nb : nb + m, 1] = values
    co[nb + m :] = co_old[after]
    kp.foreach_set("co", co.ravel())
    for attr, dt, w in _KEY_ATTRS if old else ():
        cur = np.empty(w * total, dtype=dt)
        kp.foreach_get(attr, cur)
        cur = cur.reshape(total, w) if w > 1 else cur
        cur[:nb] = old[attr][before]
        cur[nb + m :] = old[attr][after]
        kp.foreach_set(attr, cur.ravel())
    _recalc_handles(fc)


def _recalc_handles(fc: Any) -> None:
    """Auto handles after new values; the keys are written sorted, so the sort
    that ``FCurve.update()`` also does is not needed."""
    kp = fc.keyframe_points
    if hasattr(kp, "handles_recalc"):
        kp.handles_recalc()
    else:
        fc.update()


def _matching_slot(new_action: Any, slot: Any) -> Any:
    if slot is None or not is_slotted(new_action):
        return None
    return next((s for s in new_action.slots if s.identifier == slot.identifier), None)


def write_action(
    obj: Any,
    action: Any,
    slot: Any,
    take: take_mod.Take,
    results: dict[str, take_mod.BoneResult],
    suffix: str = ".phasemp",
) -> Any:
    """A new action: a copy of ``action`` whose animated bone channels hold
    ``results`` on the take's frames; assigned to ``obj`` (and its slot). The
    original action is not modified (it gets a fake user so that it is kept).
    On any error the new action is removed and the object keeps its action."""
    new = action.copy()
    try:
        new.name = action.name + suffix
        new_slot = _matching_slot(new, slot)
        fcs = action_fcurves(new, new_slot)
        for b in take.bones:
            res = results[b.name]
            for prop in sorted(b.animated):
                vals = res.location if prop == "location" else res.rotation
                path = take_mod.data_path(b.name, prop)
                for i in range(vals.shape[1]):
                    fc = fcs.find(path, index=i) or _new_fcurve(new, new_slot, path, i, b.name)
                    _write_curve(fc, take.frames, vals[:, i], b.keys.get((prop, i)))
        ad = obj.animation_data
        ad.action = new
        if new_slot is not None:
            ad.action_slot = new_slot
    except BaseException:
        ad = obj.animation_data
        if ad is not None and ad.action == new:
            ad.action = action
            if slot is not None:
                ad.action_slot = slot
        bpy.data.actions.remove(new)
        raise
    action.use_fake_user = True
    return new


# ---------------------------------------------------------------------------
# Creating an armature and its action from a PhaseMP motion
# ---------------------------------------------------------------------------


def new_action(obj: Any, name: str, frames: np.ndarray, curves: list[tuple[str, str, int, np.ndarray]]) -> Any:
    """A new action on ``obj`` with one key per frame for each ``(bone,
    property, index, values)``; assigned to the object (and a new slot on 4.4+)."""
    return new_action_paths(
        obj, name, frames, [(take_mod.data_path(bone, prop), index, values, bone) for bone, prop, index, values in curves]
    )


def new_action_paths(obj: Any, name: str, frames: np.ndarray, curves: list[tuple[str, int, np.ndarray, str]]) -> Any:
    """A new action on ``obj`` with one key per frame for each ``(data path,
    index, values, group)``; assigned to the object (and a new slot on 4.4+)."""
    action = bpy.data.actions.new(name)
    slot = None
    if is_slotted(action):
        slot = action.slots.new(id_type="OBJECT", name=obj.name)
        action.layers.new("Layer").strips.new(type="KEYFRAME").channelbag(slot, ensure=True)
    co = np.empty((len(frames), 2), dtype=np.float32)
    co[:, 0] = frames
    for path, index, values, group in curves:
        fc = _new_fcurve(action, slot, path, index, group)
        fc.keyframe_points.add(len(frames))
        co[:, 1] = values
        fc.keyframe_points.foreach_set("co", co.ravel())
        _recalc_handles(fc)
    ad = obj.animation_data or obj.animation_data_create()
    ad.action = action
    if slot is not None:
        ad.action_slot = slot
    return action


def create_armature(context: Any, name: str, motion: phasemp.Motion, first_frame: int = 1) -> Any:
    """A new armature object posed by ``motion`` (PhaseMP conventions, metres)
    through a new action; linked to the scene and made active. Blender units
    are metres (scene unit scale 1). On any error nothing is left behind."""
    arm = bpy.data.armatures.new(name)
    obj = bpy.data.objects.new(name, arm)
    action = None
    try:
        context.scene.collection.objects.link(obj)
        context.view_layer.objects.active = obj
        obj.select_set(True)
        heads, tails = rig_mod.bone_layout(motion.parents, motion.offsets)
        bpy.ops.object.mode_set(mode="EDIT")
        bones = []
        for i, joint in enumerate(motion.names):
            eb = arm.edit_bones.new(joint)
            eb.head, eb.tail = heads[i].tolist(), tails[i].tolist()
            p = int(motion.parents[i])
            if p >= 0:
                eb.parent = bones[p]
            bones.append(eb)
        bpy.ops.object.mode_set(mode="OBJECT")
        rig = read_rig(obj)
        order = [rig.names.index(n) for n in motion.names]  # motion joint -> rig joint
        t = np.empty_like(motion.translations, dtype=np.float64)
        r = np.empty_like(motion.rotations, dtype=np.float64)
        t[:, order], r[:, order] = motion.translations, motion.rotations
        quats, locs = rig_mod.motion_to_pose(rig, t, r)
        frames = np.arange(first_frame, first_frame + motion.frames)
        curves = []
        for b, bone in enumerate(arm.bones):
            obj.pose.bones[bone.name].rotation_mode = "QUATERNION"
            curves += [(bone.name, "location", i, locs[:, b, i]) for i in range(3)]
            curves += [(bone.name, "rotation_quaternion", i, quats[:, b, i]) for i in range(4)]
        action = new_action(obj, name, frames, curves)
        return obj
    except BaseException:
        if context.object is obj and obj.mode != "OBJECT":
            bpy.ops.object.mode_set(mode="OBJECT")
        if action is not None:
            bpy.data.actions.remove(action)
        bpy.data.objects.remove(obj)
        bpy.data.armatures.remove(arm)
        raise
