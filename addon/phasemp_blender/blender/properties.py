"""Settings stored in the .blend: the bone map on each armature, the task
settings on the scene, the progress of a running job on the window manager."""

from __future__ import annotations

from typing import Any

import bpy
from bpy.props import (
    BoolProperty,
    CollectionProperty,
    EnumProperty,
    FloatProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)

from ..core import tasks


def _method_items(task: str) -> list[tuple[str, str, str]]:
    return [(m.id, m.label, m.description) for m in tasks.methods(task)]


SMOOTH_METHODS = _method_items("SMOOTH")
INBETWEEN_METHODS = _method_items("INBETWEEN")

RANGE_MODES = [
    ("ACTION", "Action", "The first to the last key of the action"),
    ("SCENE", "Scene", "The scene's frame range"),
    ("CUSTOM", "Custom", "The frames set below"),
]

TASKS = [
    ("SMOOTH", "Smooth", "Clean noisy or baked motion (a new action, the original kept)"),
    ("INBETWEEN", "In-between", "Fill the frames between the action's keys (keys kept exactly)"),
]


# Method settings shared by the scene settings and the operators (so that a
# script can pass them to bpy.ops.phasemp.* and the panel can show them).
def cutoff_prop() -> Any:
    return FloatProperty(name="Cutoff (Hz)", description="Butterworth cutoff frequency", default=3.0, min=0.05, soft_max=15.0)


def order_prop() -> Any:
    return IntProperty(name="Order", description="Butterworth filter order", default=4, min=1, max=10)


def window_prop() -> Any:
    return IntProperty(name="Window", description="Savitzky–Golay window in frames (odd)", default=9, min=1, soft_max=61)


def polyorder_prop() -> Any:
    return IntProperty(name="Polynomial order", description="Savitzky–Golay polynomial order (less than the window)", default=3, min=0, max=10)


def iterations_prop() -> Any:
    return IntProperty(
        name="Iterations", default=70, min=1, soft_max=200,
        description=(
            "Quality mode: optimisation steps per 3-second clip: fewer is faster "
            "(70 is the paper's schedule; 35 fits as well on the benchmarks)"
        ),
    )


def mode_prop() -> Any:
    return EnumProperty(
        name="Mode", default="FAST",
        items=[
            ("FAST", "Fast", "The completion network alone: interactive (keys exact, planted feet)"),
            ("QUALITY", "Quality", "PhaseMP's optimisation from the network's answer and from the classical start; the lower energy is kept (slower)"),
        ],
        description="How much work the learned method does",
    )


def use_phase_prop() -> Any:
    return BoolProperty(
        name="Phase", default=True,
        description="Quality mode: condition the motion prior on the motion's phase (off: the ablation trained without phase)",
    )


def tracker_task_prop() -> Any:
    return EnumProperty(
        name="Trackers", default="TRACK",
        items=[
            ("TRACK", "Sparse", "A few trackers (head, hands, feet…): the prior fills in the rest of the body"),
            ("FILL", "Markers with gaps", "Markers on most joints, some occluded or missing for a while"),
        ],
        description="What the empties are; it picks the fit's weights",
    )


def _joint_items(self: Any, context: Any) -> list[tuple[str, str, str]]:
    return _JOINT_ITEMS


_JOINT_ITEMS: list[tuple[str, str, str]] = []


def _fill_joint_items() -> None:
    import phasemp

    _JOINT_ITEMS.clear()
    _JOINT_ITEMS.append(("AUTO", "Auto", "From the empty's name: a canonical joint or a bone of the bone map"))
    _JOINT_ITEMS.extend((j, j, f"This empty tracks the canonical joint {j}") for j in phasemp.canonical_skeleton().names)


def _is_armature(self: Any, obj: Any) -> bool:
    return obj.type == "ARMATURE"


class PHASEMP_PG_bone_map_item(bpy.types.PropertyGroup):
    """One canonical joint and the armature bone that drives it."""

    target: StringProperty(name="Joint", description="Canonical joint")  # type: ignore[valid-type]
    bone: StringProperty(name="Bone", description="Armature bone mapped to this joint (empty: unmapped)")  # type: ignore[valid-type]
    required: BoolProperty(name="Required", default=False)  # type: ignore[valid-type]


class PHASEMP_PG_settings(bpy.types.PropertyGroup):
    """The PhaseMP panel's settings (per scene)."""

    armature: PointerProperty(  # type: ignore[valid-type]
        name="Armature", type=bpy.types.Object, poll=_is_armature,
        description="Armature to work on (empty: the active object)",
    )
    range_mode: EnumProperty(name="Frames", items=RANGE_MODES, default="ACTION")  # type: ignore[valid-type]
    frame_start: IntProperty(name="Start", default=1)  # type: ignore[valid-type]
    frame_end: IntProperty(name="End", default=250)  # type: ignore[valid-type]
    task: EnumProperty(name="Task", items=TASKS, default="SMOOTH")  # type: ignore[valid-type]
    smooth_method: EnumProperty(name="Method", items=SMOOTH_METHODS)  # type: ignore[valid-type]
    inbetween_method: EnumProperty(name="Method", items=INBETWEEN_METHODS)  # type: ignore[valid-type]
    cutoff_hz: cutoff_prop()  # type: ignore[valid-type]
    order: order_prop()  # type: ignore[valid-type]
    window: window_prop()  # type: ignore[valid-type]
    polyorder: polyorder_prop()  # type: ignore[valid-type]
    mode: mode_prop()  # type: ignore[valid-type]
    use_phase: use_phase_prop()  # type: ignore[valid-type]
    iterations: iterations_prop()  # type: ignore[valid-type]
    tracker_task: tracker_task_prop()  # type: ignore[valid-type]
    keypoints_file: StringProperty(  # type: ignore[valid-type]
        name="Keypoints", subtype="FILE_PATH",
        description="2D keypoints of a video as JSON (the phasemp CLI's format; COCO-17 or canonical joints)",
    )
    keypoint_camera: EnumProperty(  # type: ignore[valid-type]
        name="Camera", default="SCENE",
        items=[
            ("SCENE", "Scene camera", "The scene's active camera saw the keypoints"),
            ("FILE", "File", "The camera stored in the keypoint file (the benchmark's when it has none)"),
        ],
    )


# The add-on's root package (``bl_ext.<repository>.phasemp_blender`` as an
# extension, ``phasemp_blender`` as a legacy add-on): its preferences' id.
ADDON_ID = __package__.rpartition(".")[0] if __package__ else "phasemp_blender"


class PHASEMP_AP_preferences(bpy.types.AddonPreferences):
    """The add-on's preferences: a completion network of one's own."""

    bl_idname = ADDON_ID

    network_dir: StringProperty(  # type: ignore[valid-type]
        name="Completion network", subtype="DIR_PATH",
        description=(
            "A folder from `phasemp train completion` (its OUT/best, e.g. fine-tuned on your library) "
            "for the learned methods; empty: the network shipped with the add-on"
        ),
    )

    def draw(self, context: Any) -> None:
        self.layout.prop(self, "network_dir")


def network_dir(context: Any) -> str:
    """The completion network folder of the add-on's preferences ('' for the shipped one)."""
    addon = context.preferences.addons.get(ADDON_ID)
    if addon is None or addon.preferences is None:
        return ""
    return bpy.path.abspath(addon.preferences.network_dir) if addon.preferences.network_dir else ""


classes = (PHASEMP_AP_preferences, PHASEMP_PG_bone_map_item, PHASEMP_PG_settings)


def register_props() -> None:
    _fill_joint_items()
    bpy.types.Object.phasemp_joint = EnumProperty(
        name="Tracks", items=_joint_items,
        description="The canonical joint this empty tracks (PhaseMP's Track Trackers)",
    )
    bpy.types.Scene.phasemp = PointerProperty(type=PHASEMP_PG_settings)
    bpy.types.Armature.phasemp_bone_map = CollectionProperty(type=PHASEMP_PG_bone_map_item)
    bpy.types.Armature.phasemp_bone_map_index = IntProperty(default=0)
    bpy.types.Armature.phasemp_preset = StringProperty(name="Preset", description="Detected bone-map preset")
    bpy.types.WindowManager.phasemp_progress = FloatProperty(min=0.0, max=1.0, subtype="FACTOR")
    bpy.types.WindowManager.phasemp_running = StringProperty()


def unregister_props() -> None:
    for owner, name in (
        (bpy.types.WindowManager, "phasemp_running"),
        (bpy.types.WindowManager, "phasemp_progress"),
        (bpy.types.Armature, "phasemp_preset"),
        (bpy.types.Armature, "phasemp_bone_map_index"),
        (bpy.types.Armature, "phasemp_bone_map"),
        (bpy.types.Scene, "phasemp"),
        (bpy.types.Object, "phasemp_joint"),
    ):
        if hasattr(owner, name):
            delattr(owner, name)
