"""The "PhaseMP" tab of the 3D viewport's sidebar (N panel)."""

from __future__ import annotations

from typing import Any

import bpy

from ..core import bonemap, tasks
from ..core.tasks import TaskError
from . import bridge
from .armature import bone_map_of, rig_units, target_armature


class PHASEMP_UL_bone_map(bpy.types.UIList):
    """Canonical joints and the bones that drive them."""

    def draw_item(self, context: Any, layout: Any, data: Any, item: Any, icon: Any, active_data: Any, active_propname: str, index: int = 0) -> None:
        row = layout.row(align=True)
        row.alert = item.required and not item.bone
        row.label(text=item.target, icon="BONE_DATA" if item.bone else ("ERROR" if item.required else "BLANK1"))
        row.prop_search(item, "bone", data, "bones", text="")


class _Panel:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "PhaseMP"


class PHASEMP_PT_main(_Panel, bpy.types.Panel):
    bl_label = "PhaseMP"
    bl_idname = "PHASEMP_PT_main"

    def draw(self, context: Any) -> None:
        layout = self.layout
        s = context.scene.phasemp
        wm = context.window_manager
        layout.prop(s, "armature")
        layout.operator("phasemp.import_bvh", icon="IMPORT")
        obj = target_armature(context)
        if obj is None:
            layout.label(text="Select an armature", icon="INFO")
            return
        action, slot = bridge.current_action(obj)
        layout.label(text=f"Action: {action.name}" if action else "No action", icon="ACTION")
        row = layout.row()
        row.prop(s, "range_mode", expand=True)
        if s.range_mode == "CUSTOM":
            row = layout.row(align=True)
            row.prop(s, "frame_start")
            row.prop(s, "frame_end")
        if wm.phasemp_running:
            layout.progress(factor=wm.phasemp_progress, type="BAR", text=f"{wm.phasemp_running}… (Esc to cancel)")


class PHASEMP_PT_bone_map(_Panel, bpy.types.Panel):
    bl_label = "Bone Map"
    bl_parent_id = "PHASEMP_PT_main"
    bl_options = {"DEFAULT_CLOSED"}

    @classmethod
    def poll(cls, context: Any) -> bool:
        return target_armature(context) is not None

    def draw(self, context: Any) -> None:
        layout = self.layout
        obj = target_armature(context)
        arm = obj.data
        row = layout.row()
        row.label(text=f"Preset: {arm.phasemp_preset or '—'}")
        row.operator("phasemp.detect_bone_map", text="Detect", icon="VIEWZOOM")
        layout.template_list("PHASEMP_UL_bone_map", "", arm, "phasemp_bone_map", arm, "phasemp_bone_map_index", rows=6)
        if len(arm.phasemp_bone_map):
            mapping = bone_map_of(arm)
            issues = bonemap.problems(mapping, [b.name for b in arm.bones])
            for issue in issues:
                layout.label(text=issue, icon="ERROR")
            if not issues:
                # What the learned methods will read the rig as (or why they cannot).
                try:
                    text, icon = rig_units(context, obj, {j: b for j, b in mapping.items() if b}).describe(), "CHECKMARK"
                except TaskError as e:
                    text, icon = str(e), "ERROR"
                layout.label(text=text[:1].upper() + text[1:], icon=icon)


def settings(col: Any, s: Any, names: tuple[str, ...]) -> None:
    """A method's settings; those only quality mode reads greyed out in fast mode."""
    for name in names:
        row = col.row()
        if name in ("use_phase", "iterations"):
            row.enabled = getattr(s, "mode", "QUALITY") == "QUALITY"
        row.prop(s, name)


class PHASEMP_PT_task(_Panel, bpy.types.Panel):
    bl_label = "Task"
    bl_parent_id = "PHASEMP_PT_main"

    @classmethod
    def poll(cls, context: Any) -> bool:
        return target_armature(context) is not None

    def draw(self, context: Any) -> None:
        layout = self.layout
        s = context.scene.phasemp
        layout.prop(s, "task", expand=True)
        col = layout.column()
        col.enabled = not context.window_manager.phasemp_running
        if s.task == "SMOOTH":
            col.prop(s, "smooth_method")
            settings(col, s, tasks.method(s.smooth_method).settings)
            col.operator("phasemp.smooth", icon="MOD_SMOOTH")
        else:
            col.prop(s, "inbetween_method")
            settings(col, s, tasks.method(s.inbetween_method).settings)
            col.operator("phasemp.inbetween", icon="IPO_BEZIER")
        layout.separator()
        layout.operator("phasemp.extract_phase", icon="GRAPH")
        layout.operator("phasemp.export_canonical_bvh", icon="EXPORT")


class PHASEMP_PT_trackers(_Panel, bpy.types.Panel):
    """Sparse trackers (empties) → the armature's whole body."""

    bl_label = "Trackers"
    bl_parent_id = "PHASEMP_PT_main"
    bl_options = {"DEFAULT_CLOSED"}

    @classmethod
    def poll(cls, context: Any) -> bool:
        return target_armature(context) is not None

    def draw(self, context: Any) -> None:
        layout = self.layout
        empties = [o for o in context.selected_objects if o.type == "EMPTY"]
        if not empties:
            layout.label(text="Select the tracker empties", icon="INFO")
        for e in empties:
            row = layout.row()
            row.label(text=e.name, icon="EMPTY_AXIS")
            row.prop(e, "phasemp_joint", text="")
        col = layout.column()
        col.enabled = bool(empties) and not context.window_manager.phasemp_running
        col.prop(context.scene.phasemp, "tracker_task")
        col.prop(context.scene.phasemp, "mode")
        quality = col.column()
        quality.enabled = context.scene.phasemp.mode == "QUALITY"
        quality.prop(context.scene.phasemp, "use_phase")
        quality.prop(context.scene.phasemp, "iterations")
        col.operator("phasemp.track", icon="CON_TRACKTO")


class PHASEMP_PT_video(_Panel, bpy.types.Panel):
    """2D keypoints from a video → the armature's 3D motion."""

    bl_label = "Video (2D Keypoints)"
    bl_parent_id = "PHASEMP_PT_main"
    bl_options = {"DEFAULT_CLOSED"}

    @classmethod
    def poll(cls, context: Any) -> bool:
        return target_armature(context) is not None

    def draw(self, context: Any) -> None:
        layout = self.layout
        s = context.scene.phasemp
        layout.prop(s, "keypoints_file")
        layout.prop(s, "keypoint_camera")
        if s.keypoint_camera == "SCENE" and context.scene.camera is None:
            layout.label(text="The scene has no camera", icon="ERROR")
        col = layout.column()
        col.enabled = bool(s.keypoints_file) and not context.window_manager.phasemp_running
        col.prop(s, "mode")
        quality = col.column()
        quality.enabled = s.mode == "QUALITY"
        quality.prop(s, "use_phase")
        quality.prop(s, "iterations")
        col.operator("phasemp.lift2d", icon="CAMERA_DATA")


classes = (PHASEMP_UL_bone_map, PHASEMP_PT_main, PHASEMP_PT_bone_map, PHASEMP_PT_task, PHASEMP_PT_trackers, PHASEMP_PT_video)
