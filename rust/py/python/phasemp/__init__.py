"""PhaseMP: motion prior, BVH I/O, retargeting, in-betweening and cleanup.

The heavy work is Rust (``phasemp._native``); this package re-exports it.

Conventions
-----------
* Lengths in metres, Y up. The learned tasks refuse (:class:`InputError`)
  motions and positions that are clearly not metres — legs 100× the
  canonical skeleton's, say — and say which unit they look like.
  :func:`load_bvh` reads centimetres by default (``scale=0.01``);
  :func:`to_canonical` and :func:`retarget` onto :func:`canonical_skeleton`
  give metres whatever the source's unit.
* ``Motion.translations``: ``(F, J, 3)`` float32, each joint's local
  translation in its parent's frame (the root's is its global position).
* ``Motion.rotations``: ``(F, J, 4)`` float32 unit quaternions in
  ``(w, x, y, z)`` order (Blender's order), local to the parent.
* ``Motion.parents``: ``(J,)`` int32, ``-1`` for the root; parents come
  before children.
* A bone map is a ``dict`` ``{target joint: source joint}``; for the canonical
  skeleton the keys are canonical joint names (``canonical_skeleton().names``).
* Long functions take ``progress`` (a callable receiving a fraction in
  ``[0, 1]``) and ``cancel`` (a :class:`CancelToken`); a cancelled call raises
  :class:`Cancelled`. They release the GIL while they work, so they can run in
  a worker thread.

Learned tasks (the motion prior; canonical skeleton at 30 fps, see
:func:`to_canonical`, :func:`retarget`, :func:`resample`):
:func:`inbetween` (keys kept exactly), :func:`denoise`, :func:`fit_positions`
(gaps, occlusions, sparse trackers), :func:`lift2d` (2D keypoints and a
:class:`Camera`); each returns a :class:`Fit`. :func:`extract_phase` gives the
PAE's phase. A :class:`Model` picks the prior (default: the embedded one).

A library of takes (BVH files on any rig): :func:`find_takes` lists a folder
and :func:`process_take` runs one task on one file, exactly as ``phasemp
batch`` does; :mod:`phasemp.cluster` runs a folder on a Ray cluster.

Errors: every exception raised here derives from :class:`PhaseMPError`:
:class:`BvhError`, :class:`BoneMapError`, :class:`ModelError`,
:class:`InputError`, :class:`Cancelled`.
"""

from ._native import (
    BoneMapError,
    BvhError,
    Camera,
    CancelToken,
    Cancelled,
    Fit,
    InputError,
    Model,
    ModelError,
    Motion,
    PhaseMPError,
    PhaseTrack,
    Skeleton,
    __version__,
    bezier,
    butterworth,
    bvh_string,
    canonical_required,
    canonical_skeleton,
    detect_preset,
    find_takes,
    interp,
    load_bvh,
    load_keypoints,
    load_positions,
    parse_bvh,
    preset_bone_map,
    preset_scale,
    preset_scores,
    presets,
    process_take,
    resample,
    retarget,
    save_bvh,
    savgol,
    to_canonical,
    validate_bone_map,
)
from ._learned import denoise, extract_phase, fit_positions, inbetween, lift2d

__all__ = [
    "BoneMapError",
    "BvhError",
    "Camera",
    "CancelToken",
    "Cancelled",
    "Fit",
    "InputError",
    "Model",
    "ModelError",
    "Motion",
    "PhaseMPError",
    "PhaseTrack",
    "Skeleton",
    "__version__",
    "bezier",
    "butterworth",
    "bvh_string",
    "canonical_required",
    "canonical_skeleton",
    "denoise",
    "detect_preset",
    "extract_phase",
    "find_takes",
    "fit_positions",
    "inbetween",
    "interp",
    "lift2d",
    "load_bvh",
    "load_keypoints",
    "load_positions",
    "parse_bvh",
    "preset_bone_map",
    "preset_scale",
    "preset_scores",
    "presets",
    "process_take",
    "resample",
    "retarget",
    "save_bvh",
    "savgol",
    "to_canonical",
    "validate_bone_map",
]
