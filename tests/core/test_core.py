"""The add-on's bpy-free logic: rotations, rig conversion, takes, tasks."""

from __future__ import annotations

import numpy as np
import phasemp
import pytest
from phasemp_blender.core import bonemap, jobs, rig, rotations, take, tasks

from conftest import BANDAI

RNG = np.random.default_rng(7)


def random_quats(n: int) -> np.ndarray:
    return rotations.qnormalize(RNG.normal(size=(n, 4)))


@pytest.mark.parametrize("order", rotations.EULER_ORDERS)
def test_euler_round_trip(order: str) -> None:
    angles = RNG.uniform(-1.4, 1.4, size=(200, 3))
    q = rotations.euler_to_quat(angles, order)
    np.testing.assert_allclose(rotations.quat_to_euler(q, order), angles, atol=1e-9)
    # With a reference 2π away, the equivalent angles nearest to it come back.
    ref = angles + 2 * np.pi
    np.testing.assert_allclose(rotations.quat_to_euler(q, order, ref=ref), ref, atol=1e-9)


def test_euler_order_convention() -> None:
    # "XYZ" applies X first: R = Rz · Ry · Rx.
    a = np.array([0.3, -0.5, 0.9])
    qx = rotations.euler_to_quat(np.array([a[0], 0, 0]), "XYZ")
    qy = rotations.euler_to_quat(np.array([0, a[1], 0]), "XYZ")
    qz = rotations.euler_to_quat(np.array([0, 0, a[2]]), "XYZ")
    expect = rotations.qmul(qz, rotations.qmul(qy, qx))
    np.testing.assert_allclose(rotations.euler_to_quat(a, "XYZ"), expect, atol=1e-12)


def test_matrix_quat_round_trip() -> None:
    q = random_quats(100)
    back = rotations.quat_from_matrix(rotations.matrix_from_quat(q))
    np.testing.assert_allclose(rotations.align_hemisphere(back, q), q, atol=1e-9)
    v = RNG.normal(size=(100, 3))
    np.testing.assert_allclose(
        rotations.qrotate(q, v), np.einsum("nij,nj->ni", rotations.matrix_from_quat(q), v), atol=1e-12
    )


def _chain_rig(roots: int = 1) -> rig.Rig:
    # Bones listed children first to check the parents-first ordering.
    names = ["c", "b", "a"] + [f"r{i}" for i in range(1, roots)]
    parents = ["b", "a", None] + [None] * (roots - 1)
    mats = rotations.matrix_from_quat(random_quats(len(names)))
    heads = RNG.normal(size=(len(names), 3))
    return rig.build_rig(names, parents, mats, heads)


@pytest.mark.parametrize("roots", [1, 2])
def test_rig_order_and_conversion_round_trip(roots: int) -> None:
    r = _chain_rig(roots)
    assert r.parents[0] == -1 and all(r.parents[i] < i for i in range(1, len(r.names)))
    if roots > 1:
        assert r.names[0] == rig.SYNTHETIC_ROOT
    nb = int((r.bone >= 0).sum())
    q = random_quats(5 * nb).reshape(5, nb, 4)
    loc = RNG.normal(size=(5, nb, 3))
    t, rq = rig.pose_to_motion(r, q, loc)
    q2, loc2 = rig.motion_to_pose(r, t, rq)
    np.testing.assert_allclose(rotations.align_hemisphere(q2, q), q, atol=1e-9)
    np.testing.assert_allclose(loc2, loc, atol=1e-9)


def test_rig_rest_pose_gives_rest_heads() -> None:
    r = _chain_rig()
    nb = len(r.names)
    q = np.tile([1.0, 0, 0, 0], (1, nb, 1))
    t, rq = rig.pose_to_motion(r, q, np.zeros((1, nb, 3)))
    skel = phasemp.Skeleton(r.names, r.parents.tolist(), r.offsets.astype(np.float32))
    m = phasemp.Motion(skel, t.astype(np.float32), rq.astype(np.float32), 30.0)
    np.testing.assert_allclose(m.global_positions()[0], r.heads, atol=1e-5)


def test_data_paths() -> None:
    name = 'odd "name" \\ here'
    path = take.data_path(name, "location")
    assert take.parse_data_path(path) == (name, "location")
    assert take.parse_data_path('pose.bones["Hips"].rotation_quaternion') == ("Hips", "rotation_quaternion")
    assert take.parse_data_path("location") is None


def test_bake_uses_keys_exactly_and_evaluates_elsewhere() -> None:
    ch = take.Channel(frames=np.array([1.0, 3.0, 5.0]), values=np.array([0.1, 0.3, 0.5]))
    frames = np.arange(1, 6)
    calls: list[float] = []
    out = take.bake(ch, frames, lambda f: calls.append(f) or -1.0)
    assert calls == [2.0, 4.0]
    np.testing.assert_array_equal(out, [0.1, -1.0, 0.3, -1.0, 0.5])
    np.testing.assert_array_equal(take.key_mask(ch.frames, frames), [True, False, True, False, True])


def _take(mode: str, key_every: int = 1, frames: int = 60) -> take.Take:
    f = np.arange(1, frames + 1)
    t = f / 30.0
    if mode == "QUATERNION":
        rot = rotations.euler_to_quat(np.stack([np.sin(t), 0.5 * t, np.cos(2 * t)], -1), "XYZ")
        prop, n = "rotation_quaternion", 4
    else:
        rot = np.stack([np.sin(t), 0.5 * t + 3.0, np.cos(2 * t)], -1)  # beyond ±π: continuity matters
        prop, n = "rotation_euler", 3
    loc = np.stack([t, np.sin(3 * t), np.zeros_like(t)], -1)
    keyed = f[::key_every].astype(np.float64)
    idx = np.searchsorted(f, keyed)
    keys = {("location", i): take.Channel(keyed, loc[idx, i]) for i in range(3)}
    keys.update({(prop, i): take.Channel(keyed, rot[idx, i]) for i in range(n)})
    b = take.BoneTake("bone", mode, rot, loc, animated={"location", prop}, keys=keys)
    return take.Take(frames=f, fps=30.0, bones=[b])


@pytest.mark.parametrize("mode", ["QUATERNION", "ZXY"])
@pytest.mark.parametrize("method", ["INTERP", "BEZIER"])
def test_inbetween_keeps_keys_exactly(mode: str, method: str) -> None:
    tk = _take(mode, key_every=10)
    seen: list[float] = []
    out = tasks.run(tasks.method(method), tk, {}, progress=seen.append)["bone"]
    known = tk.known()
    assert known.sum() == 6 and seen[-1] == 1.0
    b = tk.bones[0]
    np.testing.assert_array_equal(out.rotation[known], b.rotation[known])
    np.testing.assert_array_equal(out.location[known], b.location[known])
    # Between the first and last key: near the smooth original; after the last: held.
    span = slice(0, int(np.nonzero(known)[0][-1]) + 1)
    assert np.abs(out.location[span] - b.location[span]).max() < 0.15
    np.testing.assert_allclose(out.location[span.stop :], np.broadcast_to(b.location[span.stop - 1], out.location[span.stop :].shape), atol=1e-6)
    assert np.abs(np.diff(out.rotation, axis=0)).max() < 0.3  # continuous


@pytest.mark.parametrize("mode", ["QUATERNION", "YXZ"])
@pytest.mark.parametrize("method,settings", [("BUTTERWORTH", {"cutoff_hz": 3.0, "order": 4}), ("SAVGOL", {"window": 9, "polyorder": 3})])
def test_smooth_stays_close_to_smooth_input(mode: str, method: str, settings: dict[str, float]) -> None:
    tk = _take(mode)
    out = tasks.run(tasks.method(method), tk, settings)["bone"]
    b = tk.bones[0]
    assert np.abs(out.rotation - b.rotation).max() < 0.05
    assert np.abs(out.location - b.location).max() < 0.05


def test_task_errors_in_words() -> None:
    tk = _take("QUATERNION", key_every=100)
    with pytest.raises(tasks.TaskError, match="too few keys: 1 keyed frame"):
        tasks.run(tasks.method("INTERP"), tk, {})
    with pytest.raises(tasks.TaskError, match="animates no bone"):
        tasks.run(tasks.method("SAVGOL"), take.Take(tk.frames, 30.0, []), {"window": 9, "polyorder": 3})
    with pytest.raises(phasemp.InputError, match="odd"):
        tasks.run(tasks.method("SAVGOL"), tk, {"window": 8, "polyorder": 3})


def test_cancelled_job_returns_nothing() -> None:
    tk = _take("QUATERNION")
    m = tasks.method("BUTTERWORTH")
    job = jobs.Job(lambda p, c: tasks.run(m, tk, {"cutoff_hz": 3.0, "order": 4}, p, c))
    job.cancel()
    job.start().wait(10)
    assert job.done() and job.cancelled and job.result is None
    ok = jobs.Job(lambda p, c: tasks.run(m, tk, {"cutoff_hz": 3.0, "order": 4}, p, c)).start()
    ok.wait(10)
    assert ok.error is None and ok.progress == 1.0 and "bone" in ok.result  # type: ignore[operator]


def test_job_warnings_reach_the_caller() -> None:
    def work(progress, cancel):  # type: ignore[no-untyped-def]
        progress(0.5)
        jobs.warn(progress, "clip 2 diverged")
        return 7

    job = jobs.Job(work).start()
    job.wait(10)
    assert job.result == 7 and job.progress == 0.5 and job.warnings == ["clip 2 diverged"]
    reporter = jobs.Reporter()
    assert jobs.run_now(work, None, reporter) == 7 and reporter.warnings == ["clip 2 diverged"]
    jobs.warn(lambda f: None, "nowhere to go")  # a plain callback: no error
    jobs.warn(None, "nowhere to go")


def test_a_diverged_fit_warns_the_user() -> None:
    from phasemp_blender.core import learned

    class FakeFit:
        motion = "the motion"
        network_share = None
        clips = [
            {"first_frame": 0, "frames": 91, "diverged": False},
            {"first_frame": 90, "frames": 91, "diverged": True},
        ]

    reporter = jobs.Reporter()
    assert learned.fitted(FakeFit(), reporter) == "the motion"  # type: ignore[arg-type]
    assert len(reporter.warnings) == 1 and "frames 90–180" in reporter.warnings[0]
    FakeFit.clips[1]["diverged"] = False
    quiet = jobs.Reporter()
    learned.fitted(FakeFit(), quiet)  # type: ignore[arg-type]
    assert quiet.warnings == []


def test_a_denoise_partly_the_filter_s_tells_the_user() -> None:
    from phasemp_blender.core import learned

    class FakeFit:
        motion = "the motion"
        clips: list[dict[str, object]] = []
        network_share: float | None = 0.37

    reporter = jobs.Reporter()
    learned.fitted(FakeFit(), reporter)  # type: ignore[arg-type]
    assert reporter.warnings == [
        "the network was unsure of this motion; the result is blended 37 % network, 63 % Butterworth filter (3 Hz)"
    ]
    FakeFit.network_share = 0.0
    fell_back = jobs.Reporter()
    learned.fitted(FakeFit(), fell_back)  # type: ignore[arg-type]
    assert fell_back.warnings == ["the network was unsure of this motion; the result is the Butterworth filter's (3 Hz)"]
    FakeFit.network_share = 0.61
    refined = jobs.Reporter()
    learned.fitted(FakeFit(), refined, "quality")  # type: ignore[arg-type]
    assert refined.warnings == [
        "the network was unsure of this motion (61 % of the result is its own); PhaseMP's optimisation refined the rest"
    ]
    for share in (1.0, None):
        FakeFit.network_share = share
        quiet = jobs.Reporter()
        learned.fitted(FakeFit(), quiet)  # type: ignore[arg-type]
        assert quiet.warnings == []


def test_bone_map_problems() -> None:
    src = phasemp.load_bvh(BANDAI[0])
    preset, mapping = bonemap.auto_map(src.names)
    assert preset == "bandai" and not bonemap.problems(mapping, src.names)
    mapping["Hips"] = ""
    mapping["Spine"] = "Nope"
    mapping["Head"] = mapping["Neck"]
    text = "; ".join(bonemap.problems(mapping, src.names))
    assert "unmapped: Hips" in text and "not in the armature: Nope" in text and "mapped twice: Neck" in text
    preset, mapping = bonemap.auto_map(["a", "b"])
    assert preset is None and set(mapping.values()) == {""}


def test_bone_layout_heads_are_rest_positions() -> None:
    m = phasemp.load_bvh(BANDAI[0])
    heads, tails = rig.bone_layout(m.parents, m.offsets)
    rest = phasemp.Motion(m.skeleton, m.offsets[None], np.tile([1.0, 0, 0, 0], (1, m.joints, 1)), 30.0)
    np.testing.assert_allclose(heads @ rotations.Z_UP_TO_Y_UP.T, rest.global_positions()[0], atol=1e-5)
    assert (np.linalg.norm(tails - heads, axis=1) > 1e-3).all()  # no zero-length bone


def test_blender_camera_in_phasemp_world() -> None:
    from phasemp_blender.core import camera

    # A Blender camera at (0, -8, 1.2) (Z up) turned 90° about X looks along
    # +Y: in PhaseMP's world (Y up) it is the benchmark's camera at (0, 1.2, 8)
    # looking toward -Z.
    m = np.eye(4)
    m[:3, :3] = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]
    m[:3, 3] = [0.0, -8.0, 1.2]
    cam = camera.camera(m, 50.0, 36.0, 24.0, "AUTO", (0.0, 0.0), (1920, 1080))
    np.testing.assert_allclose(cam.position, (0.0, 1.2, 8.0), atol=1e-6)
    np.testing.assert_allclose(cam.rotation, (1.0, 0.0, 0.0, 0.0), atol=1e-6)
    assert cam.focal == pytest.approx(50.0 / 36.0 * 1920)
    assert cam.principal == (960.0, 540.0) and cam.size == (1920, 1080)
    assert camera.focal_pixels(50.0, 36.0, 24.0, "VERTICAL", 1920, 1080) == pytest.approx(50.0 / 24.0 * 1080)
    # An object's scale does not change the camera's rotation.
    m[:3, :3] *= 0.01
    np.testing.assert_allclose(camera.camera(m, 50.0, 36.0, 24.0, "AUTO", (0.0, 0.0), (1920, 1080)).rotation, (1, 0, 0, 0), atol=1e-6)


def test_world_to_object_inverts_the_placement() -> None:
    from phasemp_blender.core import camera

    walk = phasemp.to_canonical(phasemp.load_bvh(BANDAI[1])).slice(0, 20)
    m = np.eye(4)
    c, s = np.cos(0.7), np.sin(0.7)
    m[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]  # about Blender's Z (up)
    m[:3, 3] = [1.0, 2.0, 0.5]
    local = camera.world_to_object(walk, m)
    # Place the local motion back with the object's matrix (in PhaseMP's world).
    z2y = rotations.Z_UP_TO_Y_UP
    r = z2y @ m[:3, :3] @ z2y.T
    t = z2y @ m[:3, 3]
    back = local.global_positions() @ r.T + t
    np.testing.assert_allclose(back, walk.global_positions(), atol=1e-4)
