"""A rig's units, size and up axis, from what Blender knows (no bpy).

The learned methods work in PhaseMP's world: metres, Y up, a body of the
canonical skeleton's size. A rig in Blender can be in anything: metres;
Blender's default BVH import (1 unit = 1 BVH centimetre, the scene still
claiming metres); centimetre bones under an object turned 90° and scaled 0.01
(Mixamo's FBX files); a child or a giant. :func:`find_units` reads, in this
order,

1. the armature object's world matrix (its parents' included): its rotation
   (which way is up for the armature's data) and its uniform scale;
2. the scene's unit scale (metres per Blender unit);
3. the mapped bones' rest lengths against the canonical skeleton's: when the
   legs are not a human's length in the units Blender claims, the unit that
   makes them one (centimetres, millimetres, inches, feet, or Blender's unit
   times 100 or 1000) is taken, and said so.

It refuses, with the reason, a rig the prior cannot fit: a scale that is not
uniform or mirrors, legs no unit makes human, proportions far from a human's
(arms, spine, left against right), and bone maps whose bones do not chain
like the joints they stand for. :func:`check_pose` checks the animated pose
(upright, left and right the right way round) once it is read.

Every learned operator goes through here: the bridge reads the armature in
``RigUnits.rotation`` and ``RigUnits.unit_m`` (PhaseMP's frame, metres) and
writes back with the same two, so the result is in the rig's own units.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .rotations import Z_UP_TO_Y_UP

F64 = npt.NDArray[np.float64]

# Hip joint → knee → ankle of a human, as a multiple of the canonical
# skeleton's (0.80 m): a small child to a tall adult, with margin.
LEG_RANGE = (0.45, 1.6)

# Units a rig's lengths can be in, as (name, metres per unit). A rig whose
# legs are not human in Blender's units is read in the first of these (in
# this order of preference) that makes them human: the nearest to the
# canonical length wins among those that do.
UNITS = (
    ("metres", 1.0),
    ("centimetres", 0.01),
    ("millimetres", 0.001),
    ("inches", 0.0254),
    ("feet", 0.3048),
)

# Proportions against the canonical skeleton's: each ratio of the rig's
# (a length over its leg length) divided by the canonical's must lie within
# these factors of 1.
PROPORTION_FACTOR = 1.8
# The two legs (and the two arms) may differ by this factor at most.
SIDE_FACTOR = 1.25

LEG_CHAINS = (("UpperLeg_L", "LowerLeg_L", "Foot_L"), ("UpperLeg_R", "LowerLeg_R", "Foot_R"))
ARM_CHAINS = (("UpperArm_L", "LowerArm_L", "Hand_L"), ("UpperArm_R", "LowerArm_R", "Hand_R"))
SPINE_CHAIN = ("Hips", "Spine", "Chest", "Head")  # Neck is optional in a bone map


class RigError(ValueError):
    """A rig the prior cannot fit, with the reason in words a user can act on."""


@dataclass(frozen=True)
class RigUnits:
    """How to read a rig in PhaseMP's world.

    ``rotation (3, 3)``: armature space → PhaseMP's frame (world orientation,
    Y up, the object's origin at the origin); ``unit_m``: metres per armature
    unit; ``world_unit_m``: metres per Blender (world) unit; ``size``: the
    rig's legs over the canonical skeleton's (1 = the prior's body);
    ``unit``: the name of the armature's unit as found (``"metres"``,
    ``"centimetres"``, …); ``guessed``: why the unit is not Blender's own
    (``""`` when Blender's units were right)."""

    rotation: F64
    unit_m: float
    world_unit_m: float
    object_scale: float
    size: float
    unit: str
    guessed: str = ""

    @property
    def canonical_per_unit(self) -> float:
        """Canonical-body metres per armature unit (``unit_m / size``): what
        turns the rig's lengths into the prior's body's."""
        return self.unit_m / self.size

    def describe(self) -> str:
        """One line for the report: the unit found and the body's size."""
        legs = f"legs {self.size * canonical_leg():.2f} m"
        if self.guessed:
            return f"rig read in {self.unit} ({legs}; {self.guessed})"
        return f"rig in {self.unit}, {legs}"


def canonical_leg() -> float:
    """Length of the canonical skeleton's legs (hip joint → ankle, mean of both), metres."""
    return _canonical_lengths()["leg"]


_CANONICAL: dict[str, float] = {}


def _canonical_lengths() -> dict[str, float]:
    if not _CANONICAL:
        import phasemp

        s = phasemp.canonical_skeleton()
        par = s.parents
        off = s.offsets.astype(np.float64)
        pos = np.zeros_like(off)
        for j in range(len(par)):
            pos[j] = off[j] + (pos[par[j]] if par[j] >= 0 else 0.0)
        heads = {n: pos[i] for i, n in enumerate(s.names)}
        _CANONICAL.update(_lengths(heads))
    return _CANONICAL


def _chain(heads: Mapping[str, F64], joints: tuple[str, ...]) -> float:
    return float(sum(np.linalg.norm(heads[b] - heads[a]) for a, b in zip(joints[:-1], joints[1:])))


def _lengths(heads: Mapping[str, F64]) -> dict[str, float]:
    """Lengths (units of ``heads``) the checks use, from canonical joint heads."""
    legs = [_chain(heads, c) for c in LEG_CHAINS]
    arms = [_chain(heads, c) for c in ARM_CHAINS]
    return {
        "leg": float(np.mean(legs)),
        "leg_l": legs[0],
        "leg_r": legs[1],
        "arm": float(np.mean(arms)),
        "arm_l": arms[0],
        "arm_r": arms[1],
        "spine": _chain(heads, SPINE_CHAIN),
        "hips": float(np.linalg.norm(heads["UpperLeg_L"] - heads["UpperLeg_R"])),
    }


def object_transform(matrix_world: npt.ArrayLike, name: str = "the armature") -> tuple[F64, float]:
    """The rotation ``(3, 3)`` and uniform scale of a Blender ``matrix_world``;
    :class:`RigError` when the scale is not uniform, zero or mirrors."""
    m = np.asarray(matrix_world, dtype=np.float64)[:3, :3]
    if not np.isfinite(m).all():
        raise RigError(f"{name}: its transform is not finite")
    scales = np.linalg.norm(m, axis=0)
    if scales.min() < 1e-12:
        raise RigError(f"{name} is scaled to zero")
    if scales.max() / scales.min() > 1.01:
        s = ", ".join(f"{x:g}" for x in scales)
        raise RigError(
            f"{name} is scaled unevenly ({s}); the prior needs a body in proportion: "
            "apply the scale (Object ▸ Apply ▸ Scale) or make it the same on every axis"
        )
    r = m / scales
    if np.abs(r.T @ r - np.eye(3)).max() > 0.01:
        raise RigError(
            f"{name} is sheared (a parent scaled unevenly and a rotation between them); the prior needs a body "
            "in proportion: apply the parents' scale first"
        )
    if np.linalg.det(r) < 0:
        raise RigError(f"{name} is mirrored (a negative scale); apply the scale first")
    u, _, vt = np.linalg.svd(r)  # the nearest rotation (rounding)
    return u @ vt, float(scales.mean())


def find_units(
    matrix_world: npt.ArrayLike,
    scene_unit_scale: float,
    heads: Mapping[str, npt.ArrayLike],
    parents: Mapping[str, str | None],
    bone_map: Mapping[str, str],
    name: str = "the armature",
) -> RigUnits:
    """The units of a rig (see the module doc).

    ``heads``: rest head of every bone in armature space (armature units,
    ``bone.head_local``); ``parents``: every bone's parent (``None`` for a
    root); ``bone_map``: ``{canonical joint: bone}`` (required joints mapped).
    Raises :class:`RigError` naming what is wrong.
    """
    rot, obj_scale = object_transform(matrix_world, name)
    if not (math.isfinite(scene_unit_scale) and scene_unit_scale > 0):
        raise RigError(f"the scene's unit scale is {scene_unit_scale:g}; set a positive one (Scene ▸ Units)")
    check_chains(parents, bone_map, name)
    missing = [j for j in _needed() if j not in bone_map or bone_map[j] not in heads]
    if missing:
        raise RigError(f"{name}: no bone for " + ", ".join(missing))
    h = {j: np.asarray(heads[bone_map[j]], dtype=np.float64) for j in _needed()}
    have = _lengths(h)
    canon = _canonical_lengths()
    check_proportions(have, canon, name)

    claimed = scene_unit_scale * obj_scale  # metres per armature unit, as Blender says
    ratio = have["leg"] * claimed / canon["leg"]
    lo, hi = LEG_RANGE
    if lo <= ratio <= hi:
        unit = _unit_name(claimed)
        return RigUnits(Z_UP_TO_Y_UP @ rot, claimed, scene_unit_scale, obj_scale, ratio, unit)
    # Blender's units give no human: find the unit of the armature's numbers.
    candidates = []
    for unit, metres in UNITS:
        for factor, label in ((metres, unit), (claimed * 100.0, None), (claimed * 1000.0, None)):
            r = have["leg"] * factor / canon["leg"]
            if lo <= r <= hi:
                candidates.append((abs(math.log(r)), factor, label))
    if not candidates:
        legs = have["leg"]
        raise RigError(
            f"{name}: its legs are {legs:.4g} armature units long ({legs * claimed:.4g} m as Blender's units say); "
            "no unit (metres, centimetres, millimetres, inches, feet) makes that a human body: "
            "check the scene's unit scale and the armature's scale"
        )
    _, unit_m, label = min(candidates, key=lambda c: c[0])
    size = have["leg"] * unit_m / canon["leg"]
    unit = label or _unit_name(unit_m)
    guessed = f"Blender's units would make them {have['leg'] * claimed:.3g} m long"
    return RigUnits(Z_UP_TO_Y_UP @ rot, unit_m, unit_m / obj_scale, obj_scale, size, unit, guessed)


def _unit_name(metres: float) -> str:
    for unit, m in UNITS:
        if abs(metres / m - 1.0) < 1e-6:
            return unit
    return f"units of {metres:.4g} m"


def _needed() -> tuple[str, ...]:
    return tuple(dict.fromkeys(SPINE_CHAIN + sum(LEG_CHAINS, ()) + sum(ARM_CHAINS, ())))


def check_chains(parents: Mapping[str, str | None], bone_map: Mapping[str, str], name: str = "the armature") -> None:
    """Every mapped bone must sit below the bone of the nearest mapped joint
    above it in the canonical hierarchy (a knee below its hip, …);
    :class:`RigError` naming the joints that do not."""
    import phasemp

    canon = phasemp.canonical_skeleton()
    wrong = []
    for j, joint in enumerate(canon.names):
        bone = bone_map.get(joint, "")
        p = int(canon.parents[j])
        while p >= 0 and not bone_map.get(canon.names[p], ""):  # the nearest mapped joint above
            p = int(canon.parents[p])
        if p < 0 or not bone:
            continue
        above = bone_map[canon.names[p]]
        b: str | None = parents.get(bone)
        seen = 0
        while b is not None and b != above and seen < 10_000:
            b = parents.get(b)
            seen += 1
        if b != above:
            wrong.append(f"{joint} → '{bone}' is not below {canon.names[p]} → '{above}'")
    if wrong:
        raise RigError(f"{name}: the bone map does not follow the body's hierarchy: " + "; ".join(wrong))


def check_proportions(have: Mapping[str, float], canon: Mapping[str, float], name: str = "the armature") -> None:
    """:class:`RigError` when the rig's proportions are far from a human's."""
    if not have["leg"] > 0:
        raise RigError(f"{name}: the mapped leg bones have no length")
    problems = []
    for side in ("leg", "arm"):
        a, b = have[f"{side}_l"], have[f"{side}_r"]
        if min(a, b) <= 0 or max(a, b) / min(a, b) > SIDE_FACTOR:
            problems.append(f"the left {side} is {a:.3g} units long and the right {b:.3g}")
    for part, what in (("arm", "arms"), ("spine", "spine (hips to head)")):
        r = (have[part] / have["leg"]) / (canon[part] / canon["leg"])
        if not (1 / PROPORTION_FACTOR <= r <= PROPORTION_FACTOR):
            problems.append(f"its {what} are {r:.2f}× a human's for its legs")
    if problems:
        raise RigError(
            f"{name}: the body is far from human proportions ({'; '.join(problems)}); "
            "the motion prior was learned on human bodies (check the bone map)"
        )


def check_pose(positions: Mapping[str, npt.ArrayLike], name: str = "the armature") -> None:
    """Checks an animated body the way the prior needs it: upright on average
    (head above hips above feet) and facing the way its feet point (left and
    right not swapped); :class:`RigError` otherwise. ``positions``: ``(F, 3)``
    global positions (PhaseMP's frame: Y up) per mapped canonical joint."""
    p = {j: np.asarray(v, dtype=np.float64) for j, v in positions.items()}
    up = np.array([0.0, 1.0, 0.0])

    def cosine(a: F64, b: F64) -> float:
        n = np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1)
        return float(np.mean(np.sum(a * b, axis=-1) / np.maximum(n, 1e-12)))

    spine = p["Head"] - p["Hips"]
    legs = p["Hips"] - 0.5 * (p["Foot_L"] + p["Foot_R"])
    upright, standing = cosine(spine, up[None]), cosine(legs, up[None])
    if upright < 0.0 and standing < 0.0:
        raise RigError(
            f"{name}: the body is upside down in the world (its head below its hips, its feet above): "
            "check the armature's rotation"
        )
    if max(upright, standing) < 0.3:
        raise RigError(
            f"{name}: the body lies on its side in the world for the whole take (Blender's Z is up; the prior "
            "learned bodies that stand): turn the armature object so that the character stands up (an FBX import "
            "wants 90° about X); a take that lies or crawls throughout is not one the prior knows"
        )
    left = p["UpperLeg_L"] - p["UpperLeg_R"]
    if "Toes_L" in p and "Toes_R" in p:
        toes = 0.5 * ((p["Toes_L"] - p["Foot_L"]) + (p["Toes_R"] - p["Foot_R"]))
        if cosine(np.cross(left, up), toes) < -0.3:
            raise RigError(
                f"{name}: the left and right legs look swapped (the toes point backwards for the hips' left "
                "and right): check the bone map's _L and _R joints"
            )
    if cosine(p["UpperArm_L"] - p["UpperArm_R"], left) < -0.3:
        raise RigError(
            f"{name}: the arms are mapped to the other side than the legs (UpperArm_L sits on the right): "
            "check the bone map's _L and _R joints"
        )
