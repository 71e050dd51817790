"""Presets, bone maps, the canonical skeleton, retargeting."""

from __future__ import annotations

import numpy as np
import phasemp
import pytest

from conftest import BANDAI, CMU


def test_presets_and_detection() -> None:
    names = phasemp.presets()
    assert {"bandai", "cmu", "mixamo", "lafan1", "rigify", "smpl"} <= set(names)
    bandai = phasemp.load_bvh(BANDAI[0])
    assert phasemp.detect_preset(bandai.names) == "bandai"
    assert phasemp.detect_preset(list(phasemp.preset_bone_map("mixamo").values())) == "mixamo"
    assert phasemp.detect_preset(["foo", "bar"]) is None
    scores = phasemp.preset_scores(["foo", "bar"])
    assert len(scores) == len(names) and all(missing for _, _, missing in scores)


def test_preset_bone_map_is_target_to_source() -> None:
    canon = phasemp.canonical_skeleton()
    assert len(canon) == 21 and canon.names[0] == "Hips"
    m = phasemp.preset_bone_map("lafan1")
    assert m["UpperArm_L"] == "LeftArm"
    assert set(phasemp.canonical_required()) <= set(m)
    spelled = phasemp.preset_bone_map("mixamo", ["mixamorig1:Hips", "mixamorig1:Spine1"])
    assert spelled["Hips"] == "mixamorig1:Hips"
    with pytest.raises(phasemp.BoneMapError, match="unknown preset"):
        phasemp.preset_bone_map("nope")


def test_to_canonical_and_retarget_agree() -> None:
    src = phasemp.load_bvh(BANDAI[0])
    canon = phasemp.to_canonical(src)
    assert canon.names == phasemp.canonical_skeleton().names and canon.frames == src.frames
    bone_map = phasemp.preset_bone_map("bandai", src.names)
    again = phasemp.retarget(src, bone_map, phasemp.canonical_skeleton())
    np.testing.assert_allclose(again.global_positions(), canon.global_positions(), atol=1e-5)
    phasemp.validate_bone_map(bone_map, src.skeleton, phasemp.canonical_skeleton())


@pytest.mark.skipif(not CMU.exists(), reason="CMU fixture not present")
def test_cmu_to_canonical() -> None:
    src = phasemp.load_bvh(CMU, scale=phasemp.preset_scale("cmu"))
    assert phasemp.detect_preset(src.names) == "cmu"
    out = phasemp.to_canonical(src, "cmu")
    assert out.joints == 21 and out.frames == src.frames


def test_unknown_bone_is_bone_map_error() -> None:
    src = phasemp.load_bvh(BANDAI[0])
    bone_map = phasemp.preset_bone_map("bandai", src.names)
    bone_map["Hips"] = "NoSuchBone"
    with pytest.raises(phasemp.BoneMapError, match="NoSuchBone"):
        phasemp.retarget(src, bone_map, phasemp.canonical_skeleton())
    del bone_map["Hips"]
    with pytest.raises(phasemp.BoneMapError, match="Hips"):
        phasemp.validate_bone_map(bone_map, src.skeleton, phasemp.canonical_skeleton())
    with pytest.raises(phasemp.BoneMapError):
        phasemp.to_canonical(phasemp.Motion(
            phasemp.Skeleton(["a", "b"], [-1, 0], np.zeros((2, 3))),
            np.zeros((2, 2, 3)), np.tile([1.0, 0, 0, 0], (2, 2, 1)), 30.0,
        ))


def test_resample() -> None:
    src = phasemp.load_bvh(BANDAI[0])
    half = phasemp.resample(src, src.fps / 2)
    assert half.frames == (src.frames - 1) // 2 + 1 and half.fps == pytest.approx(src.fps / 2)
    np.testing.assert_allclose(half.translations[1], src.translations[2], atol=1e-5)
    with pytest.raises(phasemp.InputError):
        phasemp.resample(src, -1.0)
