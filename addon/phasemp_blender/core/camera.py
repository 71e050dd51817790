"""Blender cameras and object placements in PhaseMP's world (no bpy).

Blender's world is Z up, PhaseMP's Y up (:data:`.rotations.Z_UP_TO_Y_UP`).
A Blender camera looks down its local −Z with local +Y up in the image, as a
:class:`phasemp.Camera` does, so its camera-to-world rotation carries over
once both are turned Y up. Lengths are Blender units times ``unit_m``, the
metres per Blender unit that :func:`.units.find_units` found for the rig.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import phasemp

from .rotations import Z_UP_TO_Y_UP, qconj, qmul, qrotate, quat_from_matrix

F64 = npt.NDArray[np.float64]


def _rigid(matrix_world: npt.ArrayLike, local_z_up: bool = True) -> tuple[F64, F64]:
    """A Blender ``matrix_world`` (4×4, Z up) → its rotation (scale removed) as
    a ``(w, x, y, z)`` quaternion and its translation, both in PhaseMP's world.
    ``local_z_up``: the object's own frame is turned Y up too (an armature,
    whose space PhaseMP reads Y up); False for a camera, whose local frame
    (−Z forward, +Y up) is PhaseMP's camera frame already."""
    m = np.asarray(matrix_world, dtype=np.float64)
    rot = m[:3, :3] / np.linalg.norm(m[:3, :3], axis=0, keepdims=True)
    r = Z_UP_TO_Y_UP @ rot @ (Z_UP_TO_Y_UP.T if local_z_up else np.eye(3))
    return quat_from_matrix(r), Z_UP_TO_Y_UP @ m[:3, 3]


def focal_pixels(lens_mm: float, sensor_width_mm: float, sensor_height_mm: float, sensor_fit: str, width: float, height: float) -> float:
    """Focal length in pixels of a perspective camera (square pixels) for an
    image of ``width`` × ``height`` pixels; ``sensor_fit`` is Blender's
    (``AUTO``: the sensor width spans the larger image side)."""
    if sensor_fit == "VERTICAL":
        return lens_mm / sensor_height_mm * height
    if sensor_fit == "HORIZONTAL":
        return lens_mm / sensor_width_mm * width
    return lens_mm / sensor_width_mm * max(width, height)


def camera(
    matrix_world: npt.ArrayLike,
    lens_mm: float,
    sensor_width_mm: float,
    sensor_height_mm: float,
    sensor_fit: str,
    shift: tuple[float, float],
    size: tuple[int, int],
    unit_m: float = 1.0,
) -> phasemp.Camera:
    """A Blender perspective camera as a :class:`phasemp.Camera` in PhaseMP's
    world (``size``: the render's pixels, the resolution percentage applied;
    ``shift``: Blender's lens shift, in units of the larger image side;
    ``unit_m``: metres per Blender unit, :attr:`.units.RigUnits.world_unit_m`)."""
    w, h = size
    q, t = _rigid(matrix_world, local_z_up=False)
    t = t * unit_m
    f = focal_pixels(lens_mm, sensor_width_mm, sensor_height_mm, sensor_fit, w, h)
    side = max(w, h)
    principal = (w / 2.0 - shift[0] * side, h / 2.0 + shift[1] * side)
    return phasemp.Camera(
        focal=f, principal=principal, size=(int(w), int(h)),
        position=tuple(float(x) for x in t), rotation=tuple(float(x) for x in q),
    )


def world_to_object(motion: phasemp.Motion, matrix_world: npt.ArrayLike) -> phasemp.Motion:
    """``motion`` (PhaseMP world) seen from an object at ``matrix_world``: its
    root translation and rotation in the object's frame, rotation and
    translation only (the object's scale is the retargeting's to handle, which
    scales the root by the rig's leg length)."""
    q, t = _rigid(matrix_world)
    inv = qconj(q)
    tr = motion.translations.astype(np.float64)
    rot = motion.rotations.astype(np.float64)
    tr[:, 0] = qrotate(np.broadcast_to(inv, (motion.frames, 4)), tr[:, 0] - t)
    rot[:, 0] = qmul(np.broadcast_to(inv, (motion.frames, 4)), rot[:, 0])
    return phasemp.Motion(motion.skeleton, tr.astype(np.float32), rot.astype(np.float32), motion.fps)
