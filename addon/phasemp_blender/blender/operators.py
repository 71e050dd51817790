"""Operators. Each reads Blender data on the main thread (``prepare``), runs
the work without touching bpy (in a worker thread with a progress bar and Esc
to cancel in the UI; straight from ``execute()`` in background mode, where
Blender runs ``execute()`` even for ``INVOKE_DEFAULT`` and timers never fire),
then writes the result (``finish``). A failing or cancelled run writes
nothing."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import bpy
import numpy as np
import phasemp
from bpy.props import BoolProperty, EnumProperty, FloatProperty, StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper

from ..core import bonemap, jobs, learned, tasks
from ..core import camera as camera_mod
from ..core import rig as rig_mod
from ..core import units as units_mod
from ..core.rotations import quat_to_euler
from ..core.tasks import TaskError
from . import bridge
from .properties import (
    INBETWEEN_METHODS,
    SMOOTH_METHODS,
    cutoff_prop,
    iterations_prop,
    order_prop,
    polyorder_prop,
    tracker_task_prop,
    mode_prop,
    network_dir,
    use_phase_prop,
    window_prop,
)

Work = Callable[[Callable[[float], None], phasemp.CancelToken], Any]
Finish = Callable[[bpy.types.Context, Any], str]


def headless() -> bool:
    """True in background mode: no timers, no modal handlers; operators run
    straight from ``execute()``."""
    return bool(bpy.app.background)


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


class _Runner:
    """The shared run logic of the task operators (see the module doc)."""

    bl_options = {"REGISTER", "UNDO"}
    _job: jobs.Job[Any] | None = None
    _timer: Any = None
    _finish: Finish | None = None

    def prepare(self, context: Any) -> tuple[Work, Finish]:
        raise NotImplementedError

    def _setting(self, context: Any, name: str) -> Any:
        if self.properties.is_property_set(name):  # type: ignore[attr-defined]
            return getattr(self, name)
        return getattr(context.scene.phasemp, name)

    def _fail(self, e: BaseException) -> set[str]:
        if isinstance(e, phasemp.Cancelled):
            self.report({"WARNING"}, "PhaseMP: cancelled; nothing was changed")  # type: ignore[attr-defined]
        elif isinstance(e, (TaskError, phasemp.PhaseMPError)):
            self.report({"ERROR"}, f"PhaseMP: {e}")  # type: ignore[attr-defined]
        else:
            self.report({"ERROR"}, f"PhaseMP: unexpected error ({type(e).__name__}: {e})")  # type: ignore[attr-defined]
        return {"CANCELLED"}

    def _done(self, context: Any, finish: Finish, result: Any, warnings: list[str]) -> set[str]:
        try:
            msg = finish(context, result)
        except Exception as e:
            return self._fail(e)
        if warnings:
            self.report({"WARNING"}, f"PhaseMP: {msg}; " + "; ".join(warnings))  # type: ignore[attr-defined]
        else:
            self.report({"INFO"}, f"PhaseMP: {msg}")  # type: ignore[attr-defined]
        return {"FINISHED"}

    def run_sync(self, context: Any, token: phasemp.CancelToken | None = None) -> set[str]:
        """The whole run in the calling thread (``execute()``; scripts and tests)."""
        reporter = jobs.Reporter()
        try:
            work, finish = self.prepare(context)
            result = jobs.run_now(work, token, reporter)
        except Exception as e:
            return self._fail(e)
        return self._done(context, finish, result, reporter.warnings)

    def execute(self, context: Any) -> set[str]:
        return self.run_sync(context)

    def invoke(self, context: Any, event: Any) -> set[str]:
        if headless():
            return self.execute(context)
        wm = context.window_manager
        if wm.phasemp_running:
            self.report({"ERROR"}, f"PhaseMP: '{wm.phasemp_running}' is still running")  # type: ignore[attr-defined]
            return {"CANCELLED"}
        try:
            work, self._finish = self.prepare(context)
        except Exception as e:
            return self._fail(e)
        self._job = jobs.Job(work).start()
        self._timer = wm.event_timer_add(0.1, window=context.window)
        wm.phasemp_running = self.bl_label  # type: ignore[attr-defined]
        wm.phasemp_progress = 0.0
        wm.progress_begin(0.0, 1.0)
        wm.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def _cleanup(self, context: Any) -> None:
        wm = context.window_manager
        if self._timer is not None:
            wm.event_timer_remove(self._timer)
            self._timer = None
        wm.progress_end()
        wm.phasemp_running = ""
        wm.phasemp_progress = 0.0
        for area in context.screen.areas if context.screen else ():
            area.tag_redraw()

    def modal(self, context: Any, event: Any) -> set[str]:
        job = self._job
        assert job is not None
        if event.type == "ESC" and event.value == "PRESS":
            job.cancel()
            return {"RUNNING_MODAL"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        context.window_manager.phasemp_progress = job.progress
        context.window_manager.progress_update(job.progress)
        for area in context.screen.areas if context.screen else ():
            if area.type == "VIEW_3D":
                area.tag_redraw()
        if not job.done():
            return {"RUNNING_MODAL"}
        self._cleanup(context)
        if job.error is not None:
            return self._fail(job.error)
        assert self._finish is not None
        return self._done(context, self._finish, job.result, job.warnings)

    def cancel(self, context: Any) -> None:
        if self._job is not None:
            self._job.cancel()
            self._job.wait(5.0)
        self._cleanup(context)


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


def tracker_joints(context: Any, bone_map: dict[str, str]) -> dict[str, Any]:
    """``{canonical joint: empty}`` of the selected empties; :class:`TaskError`
    naming the empties whose joint is unknown or taken twice."""
    empties = [o for o in context.selected_objects if o.type == "EMPTY"]
    if not empties:
        raise TaskError(
            "select the tracker empties (each named after a canonical joint or a mapped bone, "
            "or with its joint set in the PhaseMP panel)"
        )
    out: dict[str, Any] = {}
    unknown, twice = [], []
    for e in empties:
        explicit = "" if e.phasemp_joint == "AUTO" else e.phasemp_joint
        j = learned.tracker_joint(e.name, explicit, bone_map)
        if j is None:
            unknown.append(e.name)
        elif j in out:
            twice.append(f"{out[j].name} and {e.name} both track {j}")
        else:
            out[j] = e
    if unknown or twice:
        parts = []
        if unknown:
            parts.append("no joint for " + ", ".join(f"'{n}'" for n in unknown) + " (set 'Tracks' in the PhaseMP panel)")
        parts += twice
        raise TaskError("; ".join(parts))
    return out


def tracker_range(context: Any, trackers: dict[str, Any]) -> tuple[int, int]:
    """The frames to track: the trackers' key range for "Action", else the scene's or the custom range."""
    s = context.scene.phasemp
    if s.range_mode != "ACTION":
        return frame_range(context, None, None)
    ranges = []
    for e in trackers.values():
        action, slot = bridge.current_action(e)
        r = bridge.action_key_range(action, slot) if action is not None else None
        if r is not None:
            ranges.append(r)
    if not ranges:
        raise TaskError("the trackers have no keys: animate them, or set the frame range to Scene or Custom")
    lo, hi = min(r[0] for r in ranges), max(r[1] for r in ranges)
    if hi - lo < 1:
        raise TaskError(f"the frame range {lo}–{hi} holds fewer than two frames")
    return lo, hi


def write_body_action(obj_name: str, rig: Any, used: dict[str, str], frames: Any, pose: Any, suffix: str) -> tuple[Any, Any]:
    """Writes a whole-body pose (``(quats, locs)`` of
    :func:`.rig.motion_to_pose`, one row per frame of ``frames``) as a new
    action ``<armature>.<suffix>`` on the armature: rotations of the mapped
    bones and of those above the root (in each bone's rotation mode),
    locations of the root and above. The previous action, if any, keeps a
    fake user and is not changed. Returns ``(new action, previous action)``."""
    obj = bpy.data.objects.get(obj_name)
    if obj is None:
        raise TaskError(f"'{obj_name}' was removed while PhaseMP ran")
    quats, locs = pose
    root = used[phasemp.canonical_skeleton().names[0]]
    driven = set(used.values())
    j = rig.names.index(root)
    while rig.parents[j] >= 0:
        j = int(rig.parents[j])
        driven.add(rig.names[j])
    curves = []
    for k, name in enumerate(rig.names):
        b = int(rig.bone[k])
        if b < 0 or name not in driven:
            continue
        q = quats[:, b].copy()
        for t in range(1, len(q)):  # one hemisphere along the clip
            if float(q[t] @ q[t - 1]) < 0.0:
                q[t] = -q[t]
        mode = obj.pose.bones[name].rotation_mode
        if mode == "QUATERNION":
            curves += [(name, "rotation_quaternion", i, q[:, i]) for i in range(4)]
        elif mode in bridge.ROTATION_MODES:
            e = quat_to_euler(q, mode)
            curves += [(name, "rotation_euler", i, e[:, i]) for i in range(3)]
        else:
            raise TaskError(f"bone '{name}' uses the {mode} rotation mode; set it to Quaternion or an Euler order")
        if name == root or name not in used.values():
            curves += [(name, "location", i, locs[:, b, i]) for i in range(3)]
    old, _ = bridge.current_action(obj)
    if old is not None:
        old.use_fake_user = True
    return bridge.new_action(obj, f"{obj.name}.{suffix}", frames, curves), old


class BodyTarget:
    """The armature a whole-body fit drives (read on the main thread): its
    name, bone map ``{canonical joint: bone}`` and rest pose."""

    def __init__(self, context: Any) -> None:
        obj = target_armature(context)
        if obj is None:
            raise TaskError("set the armature to drive in the PhaseMP panel")
        check_not_tweaking(obj)
        self.name = obj.name
        self.bone_map = checked_bone_map(obj.data)
        self.units = rig_units(context, obj, self.bone_map)
        self.rig = bridge.read_rig(obj, self.units.unit_m, self.units.rotation)
        self.skeleton = phasemp.Skeleton(self.rig.names, self.rig.parents.tolist(), self.rig.offsets.astype(np.float32))
        self.root_scale = tasks.root_scale(self.skeleton, self.bone_map)

    def pose(self, canonical: phasemp.Motion) -> Any:
        """A canonical motion (the armature's frame) → ``(quats, locs)`` of its bones (no bpy)."""
        back = tasks.to_rig(canonical, self.skeleton, self.bone_map, self.root_scale)
        return rig_mod.motion_to_pose(self.rig, back.translations, back.rotations, self.units.unit_m)

    def write(self, frames: Any, pose: Any, suffix: str) -> tuple[Any, Any]:
        return write_body_action(self.name, self.rig, self.bone_map, frames, pose, suffix)


class _BodyFit(_Runner):
    """An operator that fits the target armature's whole body (track, lift2d)."""

    @classmethod
    def poll(cls, context: Any) -> bool:
        return target_armature(context) is not None


class PHASEMP_OT_track(_BodyFit, bpy.types.Operator):
    """Fit the armature's whole body to the selected tracker empties through PhaseMP's motion prior, into a new action"""

    bl_idname = "phasemp.track"
    bl_label = "Track Trackers"

    mode: mode_prop()  # type: ignore[valid-type]
    use_phase: use_phase_prop()  # type: ignore[valid-type]
    iterations: iterations_prop()  # type: ignore[valid-type]
    tracker_task: tracker_task_prop()  # type: ignore[valid-type]

    def prepare(self, context: Any) -> tuple[Work, Finish]:
        target = BodyTarget(context)
        obj = bpy.data.objects[target.name]
        trackers = tracker_joints(context, target.bone_map)
        lo, hi = tracker_range(context, trackers)
        frames = np.arange(lo, hi + 1)
        # Trackers → the armature's space → PhaseMP's frame, in the canonical
        # body's metres (the rig's metres times the retargeting's root scale).
        frame = target.units.rotation * (target.units.unit_m * target.root_scale)
        canonical = phasemp.canonical_skeleton().names
        positions = np.full((len(frames), len(canonical), 3), np.nan, dtype=np.float32)
        scene = context.scene
        here = scene.frame_current
        to_armature = np.array(obj.matrix_world.inverted())
        try:
            for i, f in enumerate(frames):
                scene.frame_set(int(f))
                for j, e in trackers.items():
                    p = to_armature @ np.append(np.array(e.matrix_world.translation), 1.0)
                    positions[i, canonical.index(j)] = frame @ p[:3]
        finally:
            scene.frame_set(here)
        fps = scene_fps(scene)
        how = learned.How(
            str(self._setting(context, "mode")).lower(), bool(self._setting(context, "use_phase")),
            int(self._setting(context, "iterations")), network_dir(context),
        )
        tracker_task = str(self._setting(context, "tracker_task")).lower()

        def work(progress: Callable[[float], None], cancel: phasemp.CancelToken) -> Any:
            return target.pose(learned.track(positions, fps, how, tracker_task, progress, cancel))

        def finish(context: Any, pose: Any) -> str:
            new, old = target.write(frames, pose, "phasemp_track")
            kept = f"; '{old.name}' is unchanged" if old is not None else ""
            return f"tracked {len(trackers)} trackers over frames {lo}–{hi}: wrote action '{new.name}'{kept}"

        return work, finish


def scene_camera(context: Any, unit_m: float = 1.0) -> phasemp.Camera:
    """The scene camera as a :class:`phasemp.Camera` (PhaseMP's world;
    ``unit_m``: metres per Blender unit)."""
    cam = context.scene.camera
    if cam is None or cam.type != "CAMERA":
        raise TaskError("the scene has no camera: add one, or use the keypoint file's camera")
    d = cam.data
    if d.type != "PERSP":
        raise TaskError(f"camera '{cam.name}' is {d.type.lower()}; 2D keypoints need a perspective camera")
    r = context.scene.render
    pct = r.resolution_percentage / 100.0
    size = (round(r.resolution_x * pct), round(r.resolution_y * pct))
    return camera_mod.camera(
        np.array(cam.matrix_world), d.lens, d.sensor_width, d.sensor_height, d.sensor_fit, (d.shift_x, d.shift_y), size,
        unit_m,
    )


class PHASEMP_OT_lift2d(_BodyFit, bpy.types.Operator):
    """Lift 2D keypoints from a video (a JSON file of the phasemp CLI's format, COCO-17 or canonical) to the armature's 3D motion through PhaseMP's motion prior, into a new action"""

    bl_idname = "phasemp.lift2d"
    bl_label = "Lift 2D Keypoints"

    filepath: StringProperty(name="Keypoints", subtype="FILE_PATH")  # type: ignore[valid-type]
    mode: mode_prop()  # type: ignore[valid-type]
    use_phase: use_phase_prop()  # type: ignore[valid-type]
    iterations: iterations_prop()  # type: ignore[valid-type]

    def prepare(self, context: Any) -> tuple[Work, Finish]:
        target = BodyTarget(context)
        s = context.scene.phasemp
        path = bpy.path.abspath(self.filepath or s.keypoints_file)
        if not path:
            raise TaskError("choose the 2D keypoint file (JSON) in the PhaseMP panel")
        cam = scene_camera(context, target.units.world_unit_m) if s.keypoint_camera == "SCENE" else None
        # The rig's frame is the world's orientation at the object's origin (metres).
        placement = np.eye(4)
        placement[:3, 3] = np.array(bpy.data.objects[target.name].matrix_world)[:3, 3] * target.units.world_unit_m
        fps = scene_fps(context.scene)
        start = s.frame_start if s.range_mode == "CUSTOM" else context.scene.frame_start
        how = learned.How(
            str(self._setting(context, "mode")).lower(), bool(self._setting(context, "use_phase")),
            int(self._setting(context, "iterations")), network_dir(context),
        )
        frames_out: list[Any] = []

        def work(progress: Callable[[float], None], cancel: phasemp.CancelToken) -> Any:
            points, confidence, file_camera, file_fps = phasemp.load_keypoints(path)
            body = learned.lift(points, confidence, cam or file_camera, file_fps, fps, how, progress, cancel)
            frames_out.append(np.arange(start, start + body.frames))
            return target.pose(camera_mod.world_to_object(body, placement))

        def finish(context: Any, pose: Any) -> str:
            frames = frames_out[0]
            new, old = target.write(frames, pose, "phasemp_lift2d")
            kept = f"; '{old.name}' is unchanged" if old is not None else ""
            which = "the scene camera" if cam is not None else "the file's camera"
            return f"lifted {len(frames)} frames seen by {which} onto frames {frames[0]}–{frames[-1]}: wrote action '{new.name}'{kept}"

        return work, finish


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
