"""Reading the target armature on the main thread: which armature, its
action and frame range, its bone map, its units and its whole-body motion;
:class:`TaskError` naming what is missing."""

from __future__ import annotations

from typing import Any

import numpy as np
import phasemp

from ..core import bonemap, tasks
from ..core import units as units_mod
from ..core.tasks import TaskError
from . import bridge


def target_armature(context: Any) -> Any:
    """The panel's armature, else the active object when it is an armature."""
    s = getattr(context.scene, "phasemp", None)
    obj = s.armature if s is not None and s.armature is not None else context.active_object
    return obj if obj is not None and obj.type == "ARMATURE" else None


def frame_range(context: Any, action: Any, slot: Any) -> tuple[int, int]:
    s = context.scene.phasemp
    if s.range_mode == "SCENE":
        lo, hi = context.scene.frame_start, context.scene.frame_end
    elif s.range_mode == "CUSTOM":
        lo, hi = s.frame_start, s.frame_end
    else:
        r = bridge.action_key_range(action, slot)
        if r is None:
            raise TaskError(f"action '{action.name}' has no keys")
        lo, hi = r
    if hi - lo < 1:
        raise TaskError(f"the frame range {lo}–{hi} holds fewer than two frames")
    return lo, hi


def scene_fps(scene: Any) -> float:
    return float(scene.render.fps) / float(scene.render.fps_base)


def bone_map_of(arm: Any) -> dict[str, str]:
    return {it.target: it.bone for it in arm.phasemp_bone_map}


def fill_bone_map(arm: Any) -> tuple[str | None, list[str]]:
    """Detects the preset from the bone names and fills the armature's bone map;
    returns the preset and the problems left."""
    names = [b.name for b in arm.bones]
    preset, mapping = bonemap.auto_map(names)
    required = set(phasemp.canonical_required())
    arm.phasemp_bone_map.clear()
    for joint, bone in mapping.items():
        it = arm.phasemp_bone_map.add()
        it.target, it.bone, it.required = joint, bone, joint in required
    arm.phasemp_preset = preset or ""
    return preset, bonemap.problems(mapping, names)


def checked_bone_map(arm: Any) -> dict[str, str]:
    """The armature's bone map (detected first if it has none), without the
    unmapped joints; :class:`TaskError` naming every problem."""
    if not len(arm.phasemp_bone_map):
        fill_bone_map(arm)
    mapping = bone_map_of(arm)
    issues = bonemap.problems(mapping, [b.name for b in arm.bones])
    if issues:
        raise TaskError(f"bone map of '{arm.name}' is incomplete — " + "; ".join(issues))
    return {j: b for j, b in mapping.items() if b}


def check_not_tweaking(obj: Any) -> None:
    """:class:`TaskError` when a strip of ``obj`` is in NLA tweak mode (its
    action cannot be replaced by a new one then)."""
    ad = obj.animation_data
    if ad is not None and ad.use_tweak_mode:
        raise TaskError(
            f"armature '{obj.name}' is in NLA tweak mode: PhaseMP writes a new action, which Blender does not allow "
            "while a strip is tweaked; leave tweak mode (Tab in the NLA editor), pick the action in the Action "
            "Editor, then run again"
        )


def read_armature_take(context: Any, purpose: str) -> tuple[Any, Any, Any, int, int, Any]:
    """The target armature, its action and slot, the frame range and the take
    read over it (main thread); :class:`TaskError` naming what is missing
    (``purpose`` ends the no-action message, e.g. "to work on")."""
    obj = target_armature(context)
    if obj is None:
        raise TaskError("select an armature (or set one in the PhaseMP panel)")
    check_not_tweaking(obj)
    action, slot = bridge.current_action(obj)
    if action is None:
        ad = obj.animation_data
        if ad is not None and any(len(t.strips) for t in ad.nla_tracks):
            raise TaskError(
                f"armature '{obj.name}' has no active action {purpose}, only NLA strips: pick the strip's action "
                "in the Action Editor (it plays on top of the NLA tracks), then run again"
            )
        raise TaskError(f"armature '{obj.name}' has no action {purpose}")
    lo, hi = frame_range(context, action, slot)
    return obj, action, slot, lo, hi, bridge.read_take(obj, action, slot, lo, hi, scene_fps(context.scene))


def rig_units(context: Any, obj: Any, bone_map: dict[str, str]) -> units_mod.RigUnits:
    """The armature's units, size and up axis (:func:`..core.units.find_units`);
    :class:`TaskError` saying why a rig cannot be used."""
    heads, parents = bridge.rest_heads(obj)
    try:
        return units_mod.find_units(
            np.array(obj.matrix_world), float(context.scene.unit_settings.scale_length), heads, parents,
            bone_map, f"armature '{obj.name}'",
        )
    except units_mod.RigError as e:
        raise TaskError(str(e)) from None


def read_body(context: Any, obj: Any, take: Any) -> tasks.Body:
    """The whole-body input of a learned method (main thread): the
    armature's motion in metres, in PhaseMP's frame, checked upright and
    mapped the right way round."""
    used = checked_bone_map(obj.data)
    units = rig_units(context, obj, used)
    motion, rig = bridge.motion_from_take(obj, take, units.unit_m, units.rotation)
    g = motion.global_positions()
    try:
        units_mod.check_pose({j: g[:, rig.names.index(b)] for j, b in used.items()}, f"armature '{obj.name}'")
    except units_mod.RigError as e:
        raise TaskError(str(e)) from None
    return tasks.Body(motion, rig, used, units)
