"""The add-on's operators in real headless Blender: new actions, keys kept,
the original untouched, nothing left behind on failure or cancel, reports."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import bpy
import numpy as np
import pytest

from conftest import assert_same, fcurves, import_walk, keep_only_keys, keys, snapshot

KEY_FRAMES = np.arange(1, 332, 10)  # the walk has frames 1..331


def _new_action(obj: Any, original: Any) -> Any:
    new = obj.animation_data.action
    assert new is not None and new != original
    assert new.name.startswith(original.name + ".phasemp")
    if hasattr(new, "slots"):
        slot = obj.animation_data.action_slot
        assert slot is not None and slot.identifier == new.slots[0].identifier
    return new


def _bone_curves(action: Any) -> list[Any]:
    return [fc for fc in fcurves(action) if fc.data_path.endswith((".location", ".rotation_quaternion", ".rotation_euler"))]


def test_registered(extension: Any) -> None:
    assert hasattr(bpy.types.Scene, "phasemp") and hasattr(bpy.types.Armature, "phasemp_bone_map")
    for idname in ("smooth", "inbetween", "export_canonical_bvh", "detect_bone_map"):
        assert hasattr(bpy.ops.phasemp, idname)
    assert bpy.types.PHASEMP_PT_main.bl_category == "PhaseMP"


@pytest.mark.parametrize("method", ["BUTTERWORTH", "SAVGOL"])
def test_smooth_writes_a_new_action(walk: Any, method: str) -> None:
    original = walk.animation_data.action
    before = snapshot(original)
    n_actions = len(bpy.data.actions)
    assert bpy.ops.phasemp.smooth("INVOKE_DEFAULT", smooth_method=method) == {"FINISHED"}
    new = _new_action(walk, original)
    assert len(bpy.data.actions) == n_actions + 1
    assert_same(snapshot(original), before)
    assert original.use_fake_user
    changed = 0
    for fc in _bone_curves(new):
        k = keys(fc)
        np.testing.assert_array_equal(k[:, 0], np.arange(1, 332))
        orig = before[(fc.data_path, fc.array_index)][0].reshape(-1, 2)
        assert np.abs(k[:, 1] - orig[:, 1]).max() < 0.2 * max(1.0, np.abs(orig[:, 1]).max())
        changed += int(not np.array_equal(k[:, 1], orig[:, 1]))
    assert changed > 50
    assert tuple(new.frame_range) == tuple(original.frame_range)


@pytest.mark.parametrize("method", ["INTERP", "BEZIER"])
def test_inbetween_keeps_keys_exactly(walk: Any, method: str) -> None:
    original = walk.animation_data.action
    keep_only_keys(original, KEY_FRAMES)
    before = snapshot(original)
    assert bpy.ops.phasemp.inbetween(inbetween_method=method) == {"FINISHED"}
    new = _new_action(walk, original)
    assert_same(snapshot(original), before)
    for fc in _bone_curves(new):
        k = keys(fc)
        np.testing.assert_array_equal(k[:, 0], np.arange(1, 332))
        orig = before[(fc.data_path, fc.array_index)][0].reshape(-1, 2)
        at = np.searchsorted(k[:, 0], orig[:, 0])
        assert k[at, 1].tobytes() == orig[:, 1].tobytes(), fc.data_path  # bit for bit


def test_failing_run_leaves_nothing(walk: Any) -> None:
    original = walk.animation_data.action
    before = snapshot(original)
    names = {a.name for a in bpy.data.actions}
    with pytest.raises(RuntimeError, match="odd"):
        bpy.ops.phasemp.smooth(smooth_method="SAVGOL", window=8)
    assert {a.name for a in bpy.data.actions} == names
    assert walk.animation_data.action == original
    assert_same(snapshot(original), before)


def test_too_few_keys_is_reported(walk: Any) -> None:
    original = walk.animation_data.action
    keep_only_keys(original, KEY_FRAMES)
    s = bpy.context.scene.phasemp
    s.range_mode, s.frame_start, s.frame_end = "CUSTOM", 2, 9
    names = {a.name for a in bpy.data.actions}
    with pytest.raises(RuntimeError, match=r"too few keys: 0 keyed frame\(s\) between frames 2 and 9"):
        bpy.ops.phasemp.inbetween()
    assert {a.name for a in bpy.data.actions} == names


def test_custom_range_keeps_keys_outside(walk: Any) -> None:
    original = walk.animation_data.action
    before = snapshot(original)
    s = bpy.context.scene.phasemp
    s.range_mode, s.frame_start, s.frame_end = "CUSTOM", 50, 150
    assert bpy.ops.phasemp.smooth(smooth_method="BUTTERWORTH") == {"FINISHED"}
    new = _new_action(walk, original)
    for fc in _bone_curves(new)[:20]:
        k = keys(fc)
        orig = before[(fc.data_path, fc.array_index)][0].reshape(-1, 2)
        outside = (orig[:, 0] < 50) | (orig[:, 0] > 150)
        np.testing.assert_array_equal(k[(k[:, 0] < 50) | (k[:, 0] > 150)], orig[outside])


def test_cancelled_run_leaves_nothing(walk: Any, addon: Any, monkeypatch: pytest.MonkeyPatch) -> None:
    import phasemp

    token = phasemp.CancelToken()
    token.cancel()
    jobs = addon.core.jobs
    run_now = jobs.run_now
    monkeypatch.setattr(jobs, "run_now", lambda work, t=None, r=None: run_now(work, token, r))
    original = walk.animation_data.action
    before = snapshot(original)
    names = {a.name for a in bpy.data.actions}
    assert bpy.ops.phasemp.smooth(smooth_method="BUTTERWORTH") == {"CANCELLED"}
    assert {a.name for a in bpy.data.actions} == names
    assert walk.animation_data.action == original
    assert_same(snapshot(original), before)


def test_euler_bones_stay_euler_and_continuous(walk_bvh: Path, extension: Any) -> None:
    obj = import_walk(walk_bvh, rotate_mode="NATIVE")
    modes = {pb.rotation_mode for pb in obj.pose.bones}
    assert modes and "QUATERNION" not in modes
    original = obj.animation_data.action
    before = snapshot(original)
    assert bpy.ops.phasemp.smooth(smooth_method="SAVGOL") == {"FINISHED"}
    new = _new_action(obj, original)
    assert_same(snapshot(original), before)
    euler = [fc for fc in fcurves(new) if fc.data_path.endswith("rotation_euler")]
    assert euler and not any(fc.data_path.endswith("rotation_quaternion") for fc in fcurves(new))
    for fc in euler:
        k = keys(fc)
        orig = before[(fc.data_path, fc.array_index)][0].reshape(-1, 2)
        assert np.abs(k[:, 1] - orig[:, 1]).max() < 0.2  # same branch as the original angles
        assert np.abs(np.diff(k[:, 1])).max() < 0.5


def test_bone_map_detection(walk: Any) -> None:
    assert bpy.ops.phasemp.detect_bone_map() == {"FINISHED"}
    arm = walk.data
    assert arm.phasemp_preset == "bandai"
    mapping = {it.target: it.bone for it in arm.phasemp_bone_map}
    assert mapping["Hips"] == "Hips" and mapping["UpperArm_L"] == "UpperArm_L"


def test_unmapped_bones_are_reported(walk: Any, tmp_path: Path) -> None:
    bpy.ops.phasemp.detect_bone_map()
    for it in walk.data.phasemp_bone_map:
        if it.target in ("Hips", "Foot_L"):
            it.bone = ""
    out = tmp_path / "canon.bvh"
    with pytest.raises(RuntimeError, match="unmapped: Hips, Foot_L"):
        bpy.ops.phasemp.export_canonical_bvh(filepath=str(out))
    assert not out.exists()


def test_export_matches_the_rust_path(walk: Any, tmp_path: Path) -> None:
    """Blender import → bridge (FK arrays) → retarget ≈ reading the file in Rust."""
    import phasemp

    from conftest import WALK

    out = tmp_path / "canon.bvh"
    assert bpy.ops.phasemp.export_canonical_bvh(filepath=str(out)) == {"FINISHED"}
    via_blender = phasemp.load_bvh(out)
    direct = phasemp.to_canonical(phasemp.load_bvh(WALK))
    assert via_blender.names == direct.names and via_blender.frames == direct.frames
    a, b = via_blender.global_positions(), direct.global_positions()
    # Blender's units are the file's (cm, as a number); the retarget rescales to
    # canonical bone lengths, so both land on the same skeleton.
    assert np.abs(a - b).max() < 0.02


def test_fk_matches_blender_pose(walk: Any, addon: Any) -> None:
    bridge = addon.blender.bridge
    action, slot = bridge.current_action(walk)
    take = bridge.read_take(walk, action, slot, 1, 331, 30.0)
    motion, rig = bridge.motion_from_take(walk, take)
    g = motion.global_positions()
    a = addon.core.rotations.Z_UP_TO_Y_UP
    for f in (1, 120, 300):
        bpy.context.scene.frame_set(f)
        for j, name in enumerate(rig.names):
            head = np.array(walk.pose.bones[name].head)
            np.testing.assert_allclose(g[f - 1, j], a @ head, atol=1e-3 * max(1.0, np.abs(head).max()))


def test_reregister(extension: Any) -> None:
    import addon_utils

    addon_utils.disable("bl_ext.user_default.phasemp", default_set=True)
    assert not hasattr(bpy.types.Scene, "phasemp")
    addon_utils.enable("bl_ext.user_default.phasemp", default_set=True)
    assert hasattr(bpy.types.Scene, "phasemp") and hasattr(bpy.ops.phasemp, "smooth")


def test_whole_body_path_round_trips(walk: Any, addon: Any) -> None:
    """A whole-body (learned) method sees the canonical skeleton; with an
    identity method the armature's mapped bones come back where they were."""
    tasks, bridge, ops = addon.core.tasks, addon.blender.bridge, addon.blender.operators
    bpy.ops.phasemp.detect_bone_map()
    action, slot = bridge.current_action(walk)
    take = bridge.read_take(walk, action, slot, 1, 331, 30.0)
    body = ops.read_body(bpy.context, walk, take)
    seen = []

    def identity(m: Any, known: Any, s: Any, p: Any, c: Any) -> Any:
        seen.append(m.names)
        return m

    method = tasks.Method("IDENTITY", "Identity", "", "SMOOTH", identity, per_bone=False)
    results = tasks.run(method, take, {}, body=body)
    import phasemp

    assert seen == [phasemp.canonical_skeleton().names]
    new = bridge.write_action(walk, action, slot, take, results)
    new_slot = bridge._matching_slot(new, slot)
    # Read back as the learned methods read it: in metres (the rig is in the file's centimetres).
    assert body.units.unit == "centimetres" and abs(body.units.unit_m - 0.01) < 1e-9
    again, rig = bridge.motion_from_take(
        walk, bridge.read_take(walk, new, new_slot, 1, 331, 30.0), body.units.unit_m, body.units.rotation
    )
    mapped = [rig.names.index(b) for b in body.bone_map.values()]
    err = np.abs(again.global_positions()[:, mapped] - body.motion.global_positions()[:, mapped]).max()
    assert err < 0.005  # metres


@pytest.mark.parametrize("canonical", [False, True])
def test_import_bvh_via_phasemp(walk_bvh: Path, addon: Any, canonical: bool) -> None:
    """The Rust reader in Blender: the new armature's FK matches the file's."""
    import phasemp

    from conftest import WALK

    bpy.ops.wm.read_homefile(use_empty=True)
    assert bpy.ops.phasemp.import_bvh(filepath=str(WALK), canonical=canonical) == {"FINISHED"}
    obj = bpy.context.active_object
    expect = phasemp.load_bvh(WALK)
    if canonical:
        expect = phasemp.to_canonical(expect)
    assert obj.type == "ARMATURE" and len(obj.data.bones) == expect.joints
    assert bpy.context.scene.render.fps == 30 and bpy.context.scene.frame_end == expect.frames
    bridge = addon.blender.bridge
    action, slot = bridge.current_action(obj)
    assert action is not None and (slot is not None) == hasattr(action, "slots")
    take = bridge.read_take(obj, action, slot, 1, expect.frames, 30.0)
    got, rig = bridge.motion_from_take(obj, take)
    order = [rig.names.index(n) for n in expect.names]
    assert np.abs(got.global_positions()[:, order] - expect.global_positions()).max() < 1e-4


def test_import_bad_bvh_leaves_nothing(tmp_path: Path, extension: Any) -> None:
    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n")
    bpy.ops.wm.read_homefile(use_empty=True)
    with pytest.raises(RuntimeError, match="bad.bvh"):
        bpy.ops.phasemp.import_bvh(filepath=str(bad))
    assert len(bpy.data.objects) == 0 and len(bpy.data.armatures) == 0 and len(bpy.data.actions) == 0
