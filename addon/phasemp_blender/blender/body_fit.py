"""The whole-body fits of the target armature: Track Trackers (selected
empties) and Lift 2D Keypoints (a keypoint file seen by a camera), each into
a new action."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import bpy
import numpy as np
import phasemp
from bpy.props import StringProperty

from ..core import camera as camera_mod
from ..core import learned, tasks
from ..core import rig as rig_mod
from ..core.rotations import quat_to_euler
from ..core.tasks import TaskError
from . import bridge
from .armature import check_not_tweaking, checked_bone_map, frame_range, rig_units, scene_fps, target_armature
from .properties import iterations_prop, mode_prop, network_dir, tracker_task_prop, use_phase_prop
from .runner import Finish, Work, _Runner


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
