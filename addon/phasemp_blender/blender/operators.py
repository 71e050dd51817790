"""The operators: smoothing and in-betweening the action, the phase, BVH
import and export, the bone map; the whole-body fits live in
:mod:`.body_fit`. Each runs as :mod:`.runner` says (main thread, worker,
main thread; nothing written when it fails or is cancelled)."""


from __future__ import annotations

from collections.abc import Callable
from typing import Any

import bpy
import phasemp
from bpy.props import BoolProperty, EnumProperty, FloatProperty, StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper

from ..core import learned, tasks
from ..core.tasks import TaskError
from . import bridge
from .armature import (  # noqa: F401  (re-exported: panels, tests)
    bone_map_of,
    check_not_tweaking,
    checked_bone_map,
    fill_bone_map,
    frame_range,
    read_armature_take,
    read_body,
    rig_units,
    scene_fps,
    target_armature,
)
from .body_fit import PHASEMP_OT_lift2d, PHASEMP_OT_track, scene_camera, tracker_joints  # noqa: F401
from .properties import (
    INBETWEEN_METHODS,
    SMOOTH_METHODS,
    cutoff_prop,
    iterations_prop,
    mode_prop,
    network_dir,
    order_prop,
    polyorder_prop,
    use_phase_prop,
    window_prop,
)
from .runner import Finish, Work, _Runner, headless  # noqa: F401


class _ActionTask(_Runner):
    """Runs a method of ``task`` on the target armature's action and writes a
    new action ``<name>.phasemp``."""

    task = ""

    @classmethod
    def poll(cls, context: Any) -> bool:
        return target_armature(context) is not None

    def _method_id(self, context: Any) -> str:
        raise NotImplementedError

    def prepare(self, context: Any) -> tuple[Work, Finish]:
        obj, action, slot, lo, hi, take = read_armature_take(context, "to work on")
        method = tasks.method(self._method_id(context))
        settings = {n: self._setting(context, n) for n in method.settings}
        if "mode" in settings:
            settings["network"] = network_dir(context)
        body = None if method.per_bone else read_body(context, obj, take)
        obj_name, action_name = obj.name, action.name
        slot_id = slot.identifier if slot is not None else None

        def work(progress: Callable[[float], None], cancel: phasemp.CancelToken) -> Any:
            return tasks.run(method, take, settings, progress, cancel, body)

        def finish(context: Any, results: Any) -> str:
            obj = bpy.data.objects.get(obj_name)
            action = bpy.data.actions.get(action_name)
            if obj is None or action is None:
                raise TaskError(f"'{obj_name}' or its action '{action_name}' was removed while PhaseMP ran")
            slot = None
            if slot_id is not None:
                slot = next((s for s in action.slots if s.identifier == slot_id), None)
            new = bridge.write_action(obj, action, slot, take, results)
            msg = f"{method.label}: wrote action '{new.name}' (frames {lo}–{hi}, {len(take.bones)} bones); '{action.name}' is unchanged"
            if body is not None and body.units is not None and body.units.guessed:
                msg += f"; {body.units.describe()}"
            return msg

        return work, finish


class PHASEMP_OT_smooth(_ActionTask, bpy.types.Operator):
    """Smooth the armature's motion into a new action (the original is kept)"""

    bl_idname = "phasemp.smooth"
    bl_label = "Smooth Motion"
    task = "SMOOTH"

    smooth_method: EnumProperty(name="Method", items=SMOOTH_METHODS)  # type: ignore[valid-type]
    cutoff_hz: cutoff_prop()  # type: ignore[valid-type]
    order: order_prop()  # type: ignore[valid-type]
    window: window_prop()  # type: ignore[valid-type]
    polyorder: polyorder_prop()  # type: ignore[valid-type]
    mode: mode_prop()  # type: ignore[valid-type]
    use_phase: use_phase_prop()  # type: ignore[valid-type]
    iterations: iterations_prop()  # type: ignore[valid-type]

    def _method_id(self, context: Any) -> str:
        return str(self._setting(context, "smooth_method"))


class PHASEMP_OT_inbetween(_ActionTask, bpy.types.Operator):
    """Fill the frames between the action's keys into a new action (keys kept exactly)"""

    bl_idname = "phasemp.inbetween"
    bl_label = "In-between Keys"
    task = "INBETWEEN"

    inbetween_method: EnumProperty(name="Method", items=INBETWEEN_METHODS)  # type: ignore[valid-type]
    mode: mode_prop()  # type: ignore[valid-type]
    use_phase: use_phase_prop()  # type: ignore[valid-type]
    iterations: iterations_prop()  # type: ignore[valid-type]

    def _method_id(self, context: Any) -> str:
        return str(self._setting(context, "inbetween_method"))


class PHASEMP_OT_extract_phase(_Runner, bpy.types.Operator):
    """Extract the motion's phase with PhaseMP's periodic autoencoder and key it as curves on a new empty (the armature is not changed)"""

    bl_idname = "phasemp.extract_phase"
    bl_label = "Extract Phase"

    @classmethod
    def poll(cls, context: Any) -> bool:
        return target_armature(context) is not None

    def prepare(self, context: Any) -> tuple[Work, Finish]:
        obj, _, _, lo, hi, take = read_armature_take(context, "to read the phase of")
        body = read_body(context, obj, take)
        name = f"{obj.name}.phase"

        def work(progress: Callable[[float], None], cancel: phasemp.CancelToken) -> Any:
            progress(0.0)
            canonical = phasemp.retarget(body.motion, body.bone_map, phasemp.canonical_skeleton())
            track = phasemp.extract_phase(canonical, model=learned.model())
            if cancel.cancelled:
                raise phasemp.Cancelled("cancelled")
            progress(1.0)
            return track

        def finish(context: Any, track: Any) -> str:
            empty = bpy.data.objects.new(name, None)
            context.scene.collection.objects.link(empty)
            curves = learned.phase_curves(track)
            for key in curves:
                empty[key] = 0.0
            bridge.new_action_paths(
                empty, f"{name}.curves", take.frames, [(f'["{key}"]', 0, values, "Phase") for key, values in curves.items()]
            )
            return (
                f"phase of {track.channels} channels over frames {lo}–{hi} keyed on '{empty.name}' "
                "(select it and open the Graph Editor)"
            )

        return work, finish


class PHASEMP_OT_export_canonical_bvh(_Runner, ExportHelper, bpy.types.Operator):
    """Retarget the armature's motion onto the canonical skeleton by its bone map and write a BVH file"""

    bl_idname = "phasemp.export_canonical_bvh"
    bl_label = "Export Canonical BVH"
    bl_options = {"REGISTER"}
    filename_ext = ".bvh"
    filter_glob: StringProperty(default="*.bvh;*.bvh.gz", options={"HIDDEN"})  # type: ignore[valid-type]

    @classmethod
    def poll(cls, context: Any) -> bool:
        return target_armature(context) is not None

    def invoke(self, context: Any, event: Any) -> set[str]:
        if headless() or self.filepath:
            return _Runner.invoke(self, context, event)
        return ExportHelper.invoke(self, context, event)  # type: ignore[no-any-return]

    def prepare(self, context: Any) -> tuple[Work, Finish]:
        obj = target_armature(context)
        if obj is None:
            raise TaskError("select an armature (or set one in the PhaseMP panel)")
        action, slot = bridge.current_action(obj)
        if action is None:
            raise TaskError(f"armature '{obj.name}' has no action to export")
        lo, hi = frame_range(context, action, slot)
        take = bridge.read_take(obj, action, slot, lo, hi, scene_fps(context.scene))
        body = read_body(context, obj, take)
        motion, used = body.motion, body.bone_map
        path = bpy.path.abspath(self.filepath)
        if not path:
            raise TaskError("choose a file to write")

        def work(progress: Callable[[float], None], cancel: phasemp.CancelToken) -> Any:
            progress(0.0)
            out = phasemp.retarget(motion, used, phasemp.canonical_skeleton())
            if cancel.cancelled:
                raise phasemp.Cancelled("cancelled")
            phasemp.save_bvh(out, path)
            progress(1.0)
            return out.frames

        def finish(context: Any, frames: Any) -> str:
            return f"wrote {frames} frames on the canonical skeleton to {path}"

        return work, finish


class PHASEMP_OT_import_bvh(_Runner, ImportHelper, bpy.types.Operator):
    """Import a BVH file with PhaseMP's reader as a new armature and action (optionally on the canonical T-pose skeleton)"""

    bl_idname = "phasemp.import_bvh"
    bl_label = "Import BVH (PhaseMP)"
    bl_options = {"REGISTER", "UNDO"}
    filename_ext = ".bvh"
    filter_glob: StringProperty(default="*.bvh;*.bvh.gz", options={"HIDDEN"})  # type: ignore[valid-type]
    scale: FloatProperty(  # type: ignore[valid-type]
        name="Scale", default=0.0, min=0.0, soft_max=1.0, precision=5,
        description="Metres per file unit (0: from the detected skeleton preset; centimetres otherwise)",
    )
    canonical: BoolProperty(  # type: ignore[valid-type]
        name="Canonical T-pose", default=False,
        description="Retarget onto PhaseMP's canonical skeleton (clean T-pose rest, 21 joints)",
    )
    update_scene: BoolProperty(name="Scene frame rate and range", default=True)  # type: ignore[valid-type]

    def invoke(self, context: Any, event: Any) -> set[str]:
        if headless() or self.filepath:
            return _Runner.invoke(self, context, event)
        return ImportHelper.invoke(self, context, event)  # type: ignore[no-any-return]

    def prepare(self, context: Any) -> tuple[Work, Finish]:
        path = bpy.path.abspath(self.filepath)
        if not path:
            raise TaskError("choose a BVH file")
        scale, canonical, update_scene = float(self.scale), bool(self.canonical), bool(self.update_scene)
        name = bpy.path.display_name_from_filepath(path).removesuffix(".bvh")

        def work(progress: Callable[[float], None], cancel: phasemp.CancelToken) -> Any:
            progress(0.0)
            motion = phasemp.load_bvh(path, scale or 0.01)
            preset = phasemp.detect_preset(motion.names)
            if not scale and preset and phasemp.preset_scale(preset) != 0.01:
                motion = phasemp.load_bvh(path, phasemp.preset_scale(preset))
            if canonical:
                motion = phasemp.to_canonical(motion)
            if cancel.cancelled:
                raise phasemp.Cancelled("cancelled")
            progress(1.0)
            return motion

        def finish(context: Any, motion: Any) -> str:
            scene = context.scene
            if context.object is not None and context.object.mode != "OBJECT":
                bpy.ops.object.mode_set(mode="OBJECT")
            obj = bridge.create_armature(context, name, motion, scene.frame_start)
            if update_scene:
                scene.render.fps, scene.render.fps_base = round(motion.fps), round(motion.fps) / motion.fps
                scene.frame_end = scene.frame_start + motion.frames - 1
            return f"imported '{obj.name}': {motion.joints} joints, {motion.frames} frames at {motion.fps:g} fps"

        return work, finish


def menu_import(self: Any, context: Any) -> None:
    self.layout.operator(PHASEMP_OT_import_bvh.bl_idname, text="BVH via PhaseMP (.bvh, .bvh.gz)")


class PHASEMP_OT_detect_bone_map(bpy.types.Operator):
    """Detect the skeleton preset from the bone names and fill the bone map"""

    bl_idname = "phasemp.detect_bone_map"
    bl_label = "Detect Bone Map"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context: Any) -> bool:
        return target_armature(context) is not None

    def execute(self, context: Any) -> set[str]:
        arm = target_armature(context).data
        preset, issues = fill_bone_map(arm)
        if preset is None:
            self.report({"WARNING"}, "PhaseMP: no preset fits these bone names; pick the bones in the list")
        elif issues:
            self.report({"WARNING"}, f"PhaseMP: preset '{preset}'; " + "; ".join(issues))
        else:
            self.report({"INFO"}, f"PhaseMP: preset '{preset}', every required joint mapped")
        return {"FINISHED"}


classes = (
    PHASEMP_OT_import_bvh,
    PHASEMP_OT_detect_bone_map,
    PHASEMP_OT_smooth,
    PHASEMP_OT_inbetween,
    PHASEMP_OT_extract_phase,
    PHASEMP_OT_track,
    PHASEMP_OT_lift2d,
    PHASEMP_OT_export_canonical_bvh,
)
