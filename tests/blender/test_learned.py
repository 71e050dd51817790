"""The learned methods (PhaseMP's motion prior) in real headless Blender: a
new action with the keys kept, the original untouched, another frame rate,
and the phase extracted onto a new empty."""

from __future__ import annotations

from typing import Any

import bpy
import numpy as np
import pytest

from conftest import assert_same, fcurves, keep_only_keys, keys, snapshot

LO, HI = 1, 91  # one 90-frame clip of the walk: a few seconds of fitting
KEY_FRAMES = np.arange(LO, HI + 1, 15)


def _bone_curves(action: Any) -> list[Any]:
    return [fc for fc in fcurves(action) if fc.data_path.endswith((".location", ".rotation_quaternion"))]


def _range(lo: int = LO, hi: int = HI) -> None:
    s = bpy.context.scene.phasemp
    s.range_mode, s.frame_start, s.frame_end = "CUSTOM", lo, hi


def test_registered(extension: Any) -> None:
    assert hasattr(bpy.ops.phasemp, "extract_phase")
    props = bpy.context.scene.phasemp.bl_rna.properties
    assert "PHASEMP_INBETWEEN" in {i.identifier for i in props["inbetween_method"].enum_items}
    assert "PHASEMP_DENOISE" in {i.identifier for i in props["smooth_method"].enum_items}
    assert props["iterations"].default == 70 and props["iterations"].hard_min == 1


def test_learned_inbetween_keeps_keys(walk: Any) -> None:
    original = walk.animation_data.action
    keep_only_keys(original, KEY_FRAMES)
    before = snapshot(original)
    _range()
    assert bpy.ops.phasemp.inbetween(inbetween_method="PHASEMP_INBETWEEN") == {"FINISHED"}
    new = walk.animation_data.action
    assert new != original and new.name.startswith(original.name + ".phasemp")
    assert_same(snapshot(original), before)
    curves = _bone_curves(new)
    assert len(curves) > 40
    filled = 0
    for fc in curves:
        k = keys(fc)
        np.testing.assert_array_equal(k[:, 0], np.arange(LO, HI + 1))
        assert np.isfinite(k[:, 1]).all()
        orig = before[(fc.data_path, fc.array_index)][0].reshape(-1, 2)
        at = np.searchsorted(k[:, 0], orig[:, 0])
        assert k[at, 1].tobytes() == orig[:, 1].tobytes(), fc.data_path  # bit for bit
        # Between the keys: near the straight line between them, not on it.
        line = np.interp(k[:, 0], orig[:, 0], orig[:, 1])
        filled += int(np.abs(k[:, 1] - line).max() > 1e-4)
    assert filled > 10


def test_learned_inbetween_takes_fewer_iterations(walk: Any) -> None:
    original = walk.animation_data.action
    keep_only_keys(original, KEY_FRAMES)
    before = snapshot(original)
    _range()
    assert bpy.ops.phasemp.inbetween(inbetween_method="PHASEMP_INBETWEEN", iterations=3) == {"FINISHED"}
    new = walk.animation_data.action
    assert new != original
    assert_same(snapshot(original), before)
    for fc in _bone_curves(new):
        k = keys(fc)
        orig = before[(fc.data_path, fc.array_index)][0].reshape(-1, 2)
        at = np.searchsorted(k[:, 0], orig[:, 0])
        assert k[at, 1].tobytes() == orig[:, 1].tobytes(), fc.data_path


@pytest.mark.parametrize("fps", [30, 24])
def test_learned_smooth_writes_a_new_action(walk: Any, fps: int) -> None:
    bpy.context.scene.render.fps, bpy.context.scene.render.fps_base = fps, 1.0
    original = walk.animation_data.action
    before = snapshot(original)
    _range()
    assert bpy.ops.phasemp.smooth(smooth_method="PHASEMP_DENOISE") == {"FINISHED"}
    new = walk.animation_data.action
    assert new != original
    assert_same(snapshot(original), before)
    moved = 0
    for fc in _bone_curves(new):
        k = keys(fc)
        inside = (k[:, 0] >= LO) & (k[:, 0] <= HI)
        np.testing.assert_array_equal(k[inside, 0], np.arange(LO, HI + 1))
        assert np.isfinite(k[:, 1]).all()
        orig = before[(fc.data_path, fc.array_index)][0].reshape(-1, 2)
        o = orig[(orig[:, 0] >= LO) & (orig[:, 0] <= HI), 1]
        d = np.abs(k[inside, 1] - o)
        scale = 10.0 if fc.data_path.endswith("location") else 0.5  # cm in the file's units; quaternion units
        assert d.mean() < scale, fc.data_path
        moved += int(d.max() > 1e-5)
    assert moved > 20


def test_extract_phase_keys_a_new_empty(walk: Any) -> None:
    original = walk.animation_data.action
    before = snapshot(original)
    _range(1, 150)
    assert bpy.ops.phasemp.extract_phase() == {"FINISHED"}
    assert walk.animation_data.action == original
    assert_same(snapshot(original), before)
    empty = bpy.data.objects[f"{walk.name}.phase"]
    assert empty.type == "EMPTY"
    curves = {fc.data_path: keys(fc) for fc in fcurves(empty.animation_data.action)}
    assert {f'["phase_{k}"]' for k in range(8)} <= set(curves)
    wave = curves['["phase_0"]']
    np.testing.assert_array_equal(wave[:, 0], np.arange(1, 151))
    assert np.isfinite(wave[:, 1]).all() and np.ptp(wave[:, 1]) > 0


def test_extract_phase_of_a_short_range_is_reported(walk: Any) -> None:
    _range(1, 20)
    with pytest.raises(RuntimeError, match="frames"):
        bpy.ops.phasemp.extract_phase()
    assert f"{walk.name}.phase" not in bpy.data.objects


TRACKED = ("Hips", "Head", "Hand_L", "Hand_R", "Foot_L", "Foot_R")


def _tracker_empties(walk: Any, named: str = "bone") -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """Keyed empties following six of the walk's bones over LO..HI (named
    after the mapped bone, or ``"other"``: names no joint fits), and the
    bones' world head positions."""
    assert bpy.ops.phasemp.detect_bone_map() == {"FINISHED"}
    bone_map = {it.target: it.bone for it in walk.data.phasemp_bone_map}
    scene = bpy.context.scene
    truth: dict[str, list[np.ndarray]] = {j: [] for j in TRACKED}
    for f in range(LO, HI + 1):
        scene.frame_set(f)
        for j in TRACKED:
            truth[j].append(np.array(walk.matrix_world @ walk.pose.bones[bone_map[j]].head))
    empties = {}
    for k, j in enumerate(TRACKED):
        e = bpy.data.objects.new(bone_map[j] if named == "bone" else f"tracker.{k}", None)
        scene.collection.objects.link(e)
        for f, p in zip(range(LO, HI + 1), truth[j]):
            e.location = p
            e.keyframe_insert("location", frame=f)
        empties[j] = e
    for o in scene.objects:
        o.select_set(o in empties.values())
    scene.phasemp.armature = walk
    return empties, {j: np.array(v) for j, v in truth.items()}


def test_track_fits_the_armature_to_empties(walk: Any) -> None:
    empties, truth = _tracker_empties(walk)
    original = walk.animation_data.action
    before = snapshot(original)
    bone_map = {it.target: it.bone for it in walk.data.phasemp_bone_map}
    _range()
    assert bpy.ops.phasemp.track(tracker_task="TRACK") == {"FINISHED"}
    new = walk.animation_data.action
    assert new != original and new.name.endswith(".phasemp_track")
    assert_same(snapshot(original), before)
    assert original.use_fake_user
    scene = bpy.context.scene
    err = []
    for i, f in enumerate(range(LO, HI + 1)):
        scene.frame_set(f)
        for j in TRACKED:
            got = np.array(walk.matrix_world @ walk.pose.bones[bone_map[j]].head)
            err.append(np.linalg.norm(got - truth[j][i]))
    assert float(np.mean(err)) < 8.0, np.mean(err)  # the walk's units are centimetres


def test_track_reports_unknown_trackers(walk: Any) -> None:
    _tracker_empties(walk, named="other")
    original = walk.animation_data.action
    _range()
    with pytest.raises(RuntimeError, match=r"no joint for 'tracker\.0'"):
        bpy.ops.phasemp.track()
    assert walk.animation_data.action == original
    bpy.data.objects["tracker.0"].phasemp_joint = "Hips"
    with pytest.raises(RuntimeError, match=r"no joint for 'tracker\.1'"):
        bpy.ops.phasemp.track()


def test_lift2d_from_the_scene_camera(extension: Any, tmp_path: Any) -> None:
    """Keypoints projected from a canonical walk by the scene camera come back
    as the armature's motion, seen from the same camera."""
    import json
    import math

    import phasemp

    from conftest import WALK

    bpy.ops.wm.read_homefile(use_empty=True)
    assert bpy.ops.phasemp.import_bvh(filepath=str(WALK), canonical=True) == {"FINISHED"}
    arm = bpy.context.active_object
    arm.animation_data.action = None  # lift onto a bare armature
    scene = bpy.context.scene
    cam_data = bpy.data.cameras.new("cam")
    cam_data.lens, cam_data.sensor_width = 50.0, 36.0
    cam = bpy.data.objects.new("cam", cam_data)
    scene.collection.objects.link(cam)
    cam.location, cam.rotation_euler = (0.0, -8.0, 1.2), (math.pi / 2, 0.0, 0.0)
    scene.camera = cam
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 1920, 1080, 100
    scene.render.fps, scene.render.fps_base = 30, 1.0
    bpy.context.view_layer.update()

    walk = phasemp.to_canonical(phasemp.load_bvh(WALK)).slice(0, 90)
    truth = walk.global_positions()  # PhaseMP world: Y up, metres
    f = 50.0 / 36.0 * 1920
    c = truth - np.array([0.0, 1.2, 8.0])
    uv = np.stack([960 + f * c[..., 0] / -c[..., 2], 540 - f * c[..., 1] / -c[..., 2]], axis=-1)
    frames = [[[float(u), float(v), 1.0] for u, v in frame] for frame in uv]
    path = tmp_path / "keypoints.json"
    path.write_text(json.dumps({"fps": 30, "layout": "canonical", "joints": walk.names, "frames": frames}))

    s = scene.phasemp
    s.armature, s.keypoints_file, s.keypoint_camera = arm, str(path), "SCENE"
    assert bpy.ops.phasemp.lift2d() == {"FINISHED"}
    new = arm.animation_data.action
    assert new is not None and new.name.endswith(".phasemp_lift2d")
    z2y = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
    got = np.empty_like(truth)
    for t in range(walk.frames):
        scene.frame_set(scene.frame_start + t)
        for j, name in enumerate(walk.names):
            got[t, j] = z2y @ np.array(arm.matrix_world @ arm.pose.bones[name].head)
    rel = lambda p: p - p[:, :1]  # noqa: E731
    assert np.linalg.norm(rel(got) - rel(truth), axis=-1).mean() < 0.15
    assert np.linalg.norm(got[:, 0] - truth[:, 0], axis=-1).mean() < 0.6


def test_lift2d_without_a_camera_is_reported(walk: Any, tmp_path: Any) -> None:
    path = tmp_path / "k.json"
    path.write_text('{"fps": 30, "layout": "coco17", "frames": [[[1, 2, 1]]]}')
    s = bpy.context.scene.phasemp
    s.armature, s.keypoints_file, s.keypoint_camera = walk, str(path), "SCENE"
    bpy.context.scene.camera = None
    with pytest.raises(RuntimeError, match="no camera"):
        bpy.ops.phasemp.lift2d()
    s.keypoint_camera = "FILE"
    with pytest.raises(RuntimeError, match="17"):
        bpy.ops.phasemp.lift2d()


@pytest.mark.parametrize("mode", ["FILL"])
def test_track_with_marker_weights_follows_the_markers(walk: Any, mode: str) -> None:
    """The "markers with gaps" setting (the fill task's weights) on the same empties."""
    _, truth = _tracker_empties(walk)
    bone_map = {it.target: it.bone for it in walk.data.phasemp_bone_map}
    _range()
    assert bpy.ops.phasemp.track(tracker_task=mode) == {"FINISHED"}
    assert walk.animation_data.action.name.endswith(".phasemp_track")
    scene = bpy.context.scene
    err = []
    for i, f in enumerate(range(LO, HI + 1)):
        scene.frame_set(f)
        for j in TRACKED:
            err.append(np.linalg.norm(np.array(walk.matrix_world @ walk.pose.bones[bone_map[j]].head) - truth[j][i]))
    assert float(np.mean(err)) < 8.0, np.mean(err)
