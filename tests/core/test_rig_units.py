"""A rig's units, size and up axis from what Blender knows (core/units.py, no bpy)."""

from __future__ import annotations

import math

import numpy as np
import phasemp
import pytest
from phasemp_blender.core import units
from phasemp_blender.core.rotations import Z_UP_TO_Y_UP

CANON = phasemp.canonical_skeleton()
MAP = {j: f"mixamorig:{j}" for j in CANON.names}


def _rig(length: float = 1.0, extra: bool = True) -> tuple[dict[str, np.ndarray], dict[str, str | None]]:
    """The canonical skeleton as an armature (Z up, ``length`` armature units
    per metre), bones named by :data:`MAP`, with a root bone above the hips
    and a finger bone."""
    pos = np.zeros((len(CANON.names), 3))
    for j, p in enumerate(CANON.parents):
        pos[j] = CANON.offsets[j] + (pos[p] if p >= 0 else 0.0)
    heads = {MAP[n]: (pos[j] @ Z_UP_TO_Y_UP) * length for j, n in enumerate(CANON.names)}  # Y up → Z up
    parents: dict[str, str | None] = {
        MAP[n]: (MAP[CANON.names[p]] if p >= 0 else ("root" if extra else None)) for n, p in zip(CANON.names, CANON.parents)
    }
    if extra:
        heads["root"] = np.zeros(3)
        parents["root"] = None
        heads["finger"] = heads[MAP["Hand_L"]] + np.array([0.05, 0.0, 0.0]) * length
        parents["finger"] = MAP["Hand_L"]
    return heads, parents


def _world(scale: float = 1.0, rot_x: float = 0.0) -> np.ndarray:
    c, s = math.cos(rot_x), math.sin(rot_x)
    m = np.eye(4)
    m[:3, :3] = np.array([[1, 0, 0], [0, c, -s], [0, s, c]]) * scale
    return m


@pytest.mark.parametrize(
    "length, scale, scene, unit, guessed",
    [
        (1.0, 1.0, 1.0, "metres", False),  # a metre rig
        (100.0, 1.0, 1.0, "centimetres", True),  # Blender's default BVH import
        (100.0, 0.01, 1.0, "centimetres", False),  # cm bones under an object scaled 0.01 (Mixamo FBX)
        (100.0, 1.0, 0.01, "centimetres", False),  # a scene in centimetres
        (1000.0, 1.0, 1.0, "millimetres", True),
        (1 / 0.0254, 1.0, 1.0, "inches", True),
        (1.0, 0.01, 1.0, "metres", True),  # metre bones under 0.01: Blender's unit ×100
    ],
)
def test_units_from_what_blender_knows(length: float, scale: float, scene: float, unit: str, guessed: bool) -> None:
    heads, parents = _rig(length)
    u = units.find_units(_world(scale), scene, heads, parents, MAP)
    # Whatever the set-up, the armature's numbers times unit_m are the canonical body's metres.
    assert u.unit_m * length == pytest.approx(1.0, rel=1e-6)
    assert u.size == pytest.approx(1.0, rel=1e-6)
    assert u.world_unit_m == pytest.approx(u.unit_m / scale, rel=1e-9)
    assert bool(u.guessed) == guessed, u.guessed
    assert u.unit == unit and u.unit in u.describe()


def test_a_parents_scale_and_rotation_count() -> None:
    """matrix_world holds the parents' transforms: an FBX rig (Y-up data
    under a 90° turn) parented to an empty scaled 0.01."""
    heads, parents = _rig(100.0)
    # The armature's data Y up: turn the Z-up rig back by −90° about X.
    back = _world(1.0, -math.pi / 2)[:3, :3]
    heads = {k: back @ v for k, v in heads.items()}
    world = _world(0.01) @ _world(1.0, math.pi / 2)
    u = units.find_units(world, 1.0, heads, parents, MAP)
    assert u.unit_m == pytest.approx(0.01) and u.object_scale == pytest.approx(0.01)
    # Armature space → PhaseMP: the head ends up above the hips (Y up).
    hips, head = u.rotation @ heads[MAP["Hips"]], u.rotation @ heads[MAP["Head"]]
    assert head[1] - hips[1] > 40.0 and abs(head[0] - hips[0]) < 1e-6


def test_a_child_is_not_a_unit_problem() -> None:
    heads, parents = _rig(0.6)
    u = units.find_units(_world(), 1.0, heads, parents, MAP)
    assert u.unit == "metres" and not u.guessed and u.size == pytest.approx(0.6)
    assert u.canonical_per_unit == pytest.approx(1 / 0.6)


def test_units_that_make_no_human_are_refused() -> None:
    heads, parents = _rig(6.0)  # legs of 4.8 units: no unit makes them human
    with pytest.raises(units.RigError, match=r"legs are 4\.8\d* armature units long .*no unit"):
        units.find_units(_world(), 1.0, heads, parents, MAP, "armature 'A'")


def _sheared() -> np.ndarray:
    """Unit columns that are not orthogonal (what a parent's uneven scale over a turned child leaves)."""
    m = np.eye(4)
    m[:3, 1] = (math.sin(0.3), math.cos(0.3), 0.0)
    return m


@pytest.mark.parametrize(
    "matrix, match",
    [
        (np.diag([1.0, 1.0, 2.0, 1.0]), "scaled unevenly"),
        (np.diag([-1.0, 1.0, 1.0, 1.0]), "mirrored"),
        (np.diag([0.0, 0.0, 0.0, 1.0]), "scaled to zero"),
        (_sheared(), "sheared"),
    ],
)
def test_bad_object_transforms_are_refused(matrix: np.ndarray, match: str) -> None:
    heads, parents = _rig()
    with pytest.raises(units.RigError, match=match):
        units.find_units(matrix, 1.0, heads, parents, MAP)


def test_bad_scene_unit_is_refused() -> None:
    heads, parents = _rig()
    with pytest.raises(units.RigError, match="unit scale"):
        units.find_units(_world(), 0.0, heads, parents, MAP)


def test_a_bone_map_off_the_hierarchy_is_refused() -> None:
    heads, parents = _rig()
    wrong = dict(MAP, LowerLeg_L=MAP["LowerArm_L"], LowerArm_L=MAP["LowerLeg_L"])
    with pytest.raises(units.RigError, match=r"LowerLeg_L → 'mixamorig:LowerArm_L' is not below UpperLeg_L"):
        units.find_units(_world(), 1.0, heads, parents, wrong)


def test_the_hierarchy_check_looks_through_unmapped_joints() -> None:
    heads, parents = _rig()
    sparse = {j: b for j, b in MAP.items() if j not in ("Neck", "Shoulder_L", "Shoulder_R")}
    units.find_units(_world(), 1.0, heads, parents, sparse)
    wrong = dict(sparse, UpperArm_L=MAP["UpperLeg_L"], UpperLeg_L=MAP["UpperArm_L"])
    with pytest.raises(units.RigError, match=r"UpperArm_L → 'mixamorig:UpperLeg_L' is not below Chest"):
        units.find_units(_world(), 1.0, heads, parents, wrong)


def test_non_human_proportions_are_refused() -> None:
    heads, parents = _rig()
    for side in ("L", "R"):  # arms three times as long
        for j in ("LowerArm", "Hand"):
            n = MAP[f"{j}_{side}"]
            heads[n] = heads[MAP[f"UpperArm_{side}"]] + 3.0 * (heads[n] - heads[MAP[f"UpperArm_{side}"]])
    with pytest.raises(units.RigError, match=r"far from human proportions \(its arms are \d\.\d\d× a human's"):
        units.find_units(_world(), 1.0, heads, parents, MAP)
    heads, parents = _rig()
    heads[MAP["Foot_L"]] = heads[MAP["LowerLeg_L"]] + 2.0 * (heads[MAP["Foot_L"]] - heads[MAP["LowerLeg_L"]])
    with pytest.raises(units.RigError, match="the left leg is"):
        units.find_units(_world(), 1.0, heads, parents, MAP)


def _walk_positions() -> dict[str, np.ndarray]:
    from conftest import BANDAI

    m = phasemp.to_canonical(phasemp.load_bvh(BANDAI[1])).slice(0, 60)
    g = m.global_positions().astype(np.float64)
    return {n: g[:, j] for j, n in enumerate(m.names)}


def test_pose_checks() -> None:
    p = _walk_positions()
    units.check_pose(p)  # a walk stands, faces its toes, arms on the legs' sides
    turn = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # lying on its back
    with pytest.raises(units.RigError, match="lies on its side"):
        units.check_pose({j: v @ turn.T for j, v in p.items()})
    with pytest.raises(units.RigError, match="upside down"):
        units.check_pose({j: v * np.array([1.0, -1.0, 1.0]) for j, v in p.items()})
    swap = dict(p)
    for j in ("UpperLeg", "LowerLeg", "Foot", "Toes"):
        swap[f"{j}_L"], swap[f"{j}_R"] = p[f"{j}_R"], p[f"{j}_L"]
    with pytest.raises(units.RigError, match="legs look swapped"):
        units.check_pose(swap)
    swap = dict(p)
    for j in ("UpperArm", "LowerArm", "Hand"):
        swap[f"{j}_L"], swap[f"{j}_R"] = p[f"{j}_R"], p[f"{j}_L"]
    with pytest.raises(units.RigError, match="arms are mapped to the other side"):
        units.check_pose(swap)
