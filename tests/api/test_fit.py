"""The learned tasks in both modes (the completion network alone, and with
the motion prior's stage 3): keys kept, closer to the capture than the
classical curve, noise lowered, observations followed, diagnostics shaped as
documented, typed errors, progress and cancel."""

from __future__ import annotations

import numpy as np
import phasemp
import pytest

from conftest import BANDAI

FRAMES = 70  # just over the PAE's 61-frame minimum: quick, and a real clip


@pytest.fixture(scope="module")
def walk() -> phasemp.Motion:
    m = phasemp.to_canonical(phasemp.load_bvh(BANDAI[1]))
    assert abs(m.fps - 30.0) < 1e-3
    return m.slice(0, FRAMES)


@pytest.fixture(scope="module")
def model() -> phasemp.Model:
    return phasemp.Model()


def _keys(frames: int, every: int) -> np.ndarray:
    k = np.zeros(frames, dtype=bool)
    k[::every] = True
    k[-1] = True
    return k


def _positions_error(a: phasemp.Motion, b: phasemp.Motion) -> float:
    """Mean joint position error, metres."""
    return float(np.linalg.norm(a.global_positions() - b.global_positions(), axis=-1).mean())


def test_model_embedded_and_errors(model: phasemp.Model) -> None:
    assert model.uses_phase and model.fps == 30.0 and model.phase_features == 24
    ablation = phasemp.Model("nophase")
    assert not ablation.uses_phase and ablation.phase_features == 0
    assert "nophase" in repr(ablation)
    with pytest.raises(phasemp.InputError, match="'phase'"):
        phasemp.Model("bogus")
    with pytest.raises(phasemp.ModelError):
        phasemp.Model.load("/nonexistent/prior")


def test_fast_inbetween_beats_interp_against_the_capture(walk: phasemp.Motion, model: phasemp.Model) -> None:
    known = _keys(walk.frames, 20)
    seen: list[float] = []
    fit = phasemp.inbetween(walk, known, model=model, progress=seen.append)
    assert fit.start == "network" and fit.candidates == [] and fit.clips == []
    assert fit.network_share is None
    np.testing.assert_array_equal(fit.motion.rotations[known], walk.rotations[known])
    np.testing.assert_array_equal(fit.motion.translations[known], walk.translations[known])
    curve = phasemp.interp(walk, known)
    assert _positions_error(fit.motion, walk) < 0.8 * _positions_error(curve, walk)
    assert fit.contacts.shape == (walk.frames, 2) and set(np.unique(fit.contacts)) <= {0.0, 1.0}
    assert seen[0] == 0.0 and seen[-1] == 1.0
    with pytest.raises(phasemp.InputError, match="mode"):
        phasemp.inbetween(walk, known, model=model, mode="best")


def test_a_network_of_one_s_own_is_loaded_by_folder(walk: phasemp.Motion) -> None:
    from conftest import ROOT

    folder = ROOT / "rust" / "completion" / "model"
    own = phasemp.Model(network=folder)
    assert own.network == str(folder) and own.uses_phase
    assert phasemp.Model.load(folder).network == str(folder)
    assert phasemp.Model().network == "embedded"
    known = _keys(walk.frames, 20)
    a = phasemp.inbetween(walk, known, model=own).motion
    b = phasemp.inbetween(walk, known).motion
    np.testing.assert_allclose(a.global_positions(), b.global_positions(), atol=1e-5)
    with pytest.raises(phasemp.ModelError):
        phasemp.Model(network=folder / "missing")


def test_inbetween_keeps_keys_and_reports(walk: phasemp.Motion, model: phasemp.Model) -> None:
    known = _keys(walk.frames, 20)
    seen: list[float] = []
    fit = phasemp.inbetween(walk, known, mode="quality", model=model, progress=seen.append)
    out = fit.motion
    assert out.frames == walk.frames and out.names == walk.names
    np.testing.assert_allclose(out.rotations[known], walk.rotations[known], atol=1e-6)
    np.testing.assert_allclose(out.translations[known], walk.translations[known], atol=1e-6)
    assert np.isfinite(out.rotations).all() and np.isfinite(out.translations).all()
    # Between keys 20 frames apart the motion is filled, not held.
    assert np.abs(out.translations[1:20, 0] - out.translations[0, 0]).max() > 1e-3
    assert _positions_error(out, walk) < 0.15
    assert fit.contacts.shape == (walk.frames, 2)
    assert ((fit.contacts >= 0) & (fit.contacts <= 1)).all()
    assert fit.phase.shape == (walk.frames, 24)
    assert fit.clips and {"first_frame", "frames", "initial", "final", "diverged"} <= set(fit.clips[0])
    assert fit.clips[0]["final"]["total"] <= fit.clips[0]["initial"]["total"]
    assert not fit.diverged
    assert seen[0] == 0.0 and seen[-1] == 1.0 and seen == sorted(seen) and len(seen) > 10
    assert {c["start"] for c in fit.candidates} == {"network", "classical"}
    assert fit.start == min(fit.candidates, key=lambda c: c["energy"])["start"]


def test_inbetween_rejects_bad_input(walk: phasemp.Motion, model: phasemp.Model) -> None:
    one = np.zeros(walk.frames, dtype=bool)
    one[5] = True
    with pytest.raises(phasemp.InputError, match="key"):
        phasemp.inbetween(walk, one, model=model)
    with pytest.raises(phasemp.InputError, match="shape"):
        phasemp.inbetween(walk, np.ones(3, dtype=bool), model=model)
    with pytest.raises(phasemp.InputError, match="curve"):
        phasemp.inbetween(walk, _keys(walk.frames, 20), model=model, curve="spline")
    at24 = phasemp.resample(walk, 24.0)
    with pytest.raises(phasemp.InputError, match="fps"):
        phasemp.inbetween(at24, _keys(at24.frames, 20), model=model)
    raw = phasemp.load_bvh(BANDAI[1]).slice(0, FRAMES)  # the capture's own rig, not canonical
    with pytest.raises(phasemp.InputError):
        phasemp.inbetween(raw, _keys(FRAMES, 20), model=model)


def test_iterations_set_how_long_stage3_runs(walk: phasemp.Motion, model: phasemp.Model) -> None:
    known = _keys(walk.frames, 20)
    reports: dict[int | None, int] = {}
    for n in (None, 10):
        seen: list[float] = []
        fit = phasemp.inbetween(walk, known, mode="quality", model=model, iterations=n, progress=seen.append)
        np.testing.assert_allclose(fit.motion.rotations[known], walk.rotations[known], atol=1e-6)
        assert _positions_error(fit.motion, walk) < 0.15
        reports[n] = len(seen)
    # One report per iteration of each candidate: 10 per clip run in fewer than the seed's 70.
    assert reports[10] < reports[None] / 3
    with pytest.raises(phasemp.InputError, match="iterations"):
        phasemp.denoise(walk, model=model, iterations=0)
    with pytest.raises(phasemp.InputError, match="iterations"):
        phasemp.fit_positions(walk.global_positions(), iterations=-3)


def test_denoise_lowers_the_noise(walk: phasemp.Motion, model: phasemp.Model) -> None:
    rng = np.random.default_rng(1)
    t = walk.translations.copy()
    t[:, 0] += rng.normal(0.0, 0.03, (walk.frames, 3)).astype(np.float32)
    r = walk.rotations + rng.normal(0.0, 0.03, walk.rotations.shape).astype(np.float32)
    noisy = phasemp.Motion(walk.skeleton, t, r, walk.fps)
    fit = phasemp.denoise(noisy, model=model)
    assert fit.motion.frames == walk.frames
    assert _positions_error(fit.motion, walk) < 0.8 * _positions_error(noisy, walk)
    share = fit.network_share
    assert share is not None and 0.0 <= share <= 1.0
    assert (fit.start == "classical") == (share == 0.0)
    with pytest.raises(phasemp.InputError, match="cutoff"):
        phasemp.denoise(noisy, model=model, cutoff_hz=20.0)


def test_fit_positions_follows_trackers(walk: phasemp.Motion, model: phasemp.Model) -> None:
    truth = walk.global_positions()
    names = walk.names
    trackers = [names.index(n) for n in ("Hips", "Head", "Hand_L", "Hand_R", "Foot_L", "Foot_R")]
    obs = np.full_like(truth, np.nan)
    obs[:, trackers] = truth[:, trackers]
    fit = phasemp.fit_positions(obs, task="track", model=model)
    got = fit.motion.global_positions()
    err = np.linalg.norm(got[:, trackers] - truth[:, trackers], axis=-1).mean()
    assert err < 0.06, err
    with pytest.raises(phasemp.InputError, match="21 canonical joints"):
        phasemp.fit_positions(obs[:, :5])
    with pytest.raises(phasemp.InputError, match="nothing is observed"):
        phasemp.fit_positions(np.full_like(truth, np.nan), stage1_only=True)
    with pytest.raises(phasemp.InputError, match="task"):
        phasemp.fit_positions(obs, task="dance")


def _project(points: np.ndarray, cam: phasemp.Camera) -> np.ndarray:
    """The benchmark camera (identity rotation): world → pixels."""
    c = points - np.asarray(cam.position, dtype=np.float32)
    d = -c[..., 2]
    u = cam.principal[0] + cam.focal * c[..., 0] / d
    v = cam.principal[1] - cam.focal * c[..., 1] / d
    return np.stack([u, v], axis=-1).astype(np.float32)


def test_lift2d_stage1_lifts_projected_keypoints(walk: phasemp.Motion) -> None:
    cam = phasemp.Camera()
    truth = walk.global_positions()
    fit = phasemp.lift2d(_project(truth, cam), camera=cam, stage1_only=True)
    got = fit.motion.global_positions()
    rel = lambda p: p - p[:, :1]  # noqa: E731
    assert np.linalg.norm(rel(got) - rel(truth), axis=-1).mean() < 0.15
    assert fit.contacts.shape == (walk.frames, 0)
    with pytest.raises(phasemp.InputError, match="coco17"):
        phasemp.lift2d(_project(truth, cam), layout="coco17")
    with pytest.raises(phasemp.InputError, match="confidence"):
        phasemp.lift2d(_project(truth, cam), np.full(truth.shape[:2], 2.0), stage1_only=True)
    with pytest.raises(phasemp.InputError, match="focal"):
        phasemp.Camera(focal=-1.0)


def test_cancel_and_callback_errors(walk: phasemp.Motion, model: phasemp.Model) -> None:
    token = phasemp.CancelToken()
    token.cancel()
    with pytest.raises(phasemp.Cancelled):
        phasemp.denoise(walk, model=model, cancel=token)

    later = phasemp.CancelToken()

    def cancel_midway(f: float) -> None:
        if f > 0.1:
            later.cancel()

    with pytest.raises(phasemp.Cancelled):
        phasemp.inbetween(
            walk, _keys(walk.frames, 20), mode="quality", model=model, progress=cancel_midway, cancel=later
        )

    def boom(f: float) -> None:
        if f > 0.05:
            raise RuntimeError("from the callback")

    with pytest.raises(RuntimeError, match="from the callback"):
        phasemp.denoise(walk, model=model, progress=boom)


def test_extract_phase(walk: phasemp.Motion, model: phasemp.Model) -> None:
    track = phasemp.extract_phase(walk, model=model)
    assert track.frames == walk.frames and track.channels == 8 and track.fps == 30.0
    for a in (track.shift, track.frequency, track.amplitude, track.offset):
        assert a.shape == (walk.frames, 8) and np.isfinite(a).all()
    assert ((track.shift >= 0) & (track.shift < 1)).all()
    with pytest.raises(phasemp.InputError, match="frames"):
        phasemp.extract_phase(walk.slice(0, 20))


def test_observation_files(tmp_path: object) -> None:
    from pathlib import Path

    d = Path(str(tmp_path))
    (d / "p.json").write_text(
        '{"fps": 30, "unit": 0.01, "joints": ["Hips", "Head"], "frames": [[[0, 95, 0], null], [[1, 95, 0], [0, 160, 5]]]}'
    )
    positions, weights, fps = phasemp.load_positions(d / "p.json")
    hips, head = phasemp.canonical_skeleton().index("Hips"), phasemp.canonical_skeleton().index("Head")
    assert positions.shape == (2, 21, 3) and weights.shape == (2, 21) and fps == 30.0
    np.testing.assert_allclose(positions[1, head], [0.0, 1.6, 0.05], atol=1e-6)
    assert np.isnan(positions[0, head]).all() and weights[0, head] == 0.0 and weights[0, hips] > 0.0
    coco = [[float(k), 2.0 * k, 0.5] for k in range(17)]
    (d / "k.json").write_text('{"fps": 30, "layout": "coco17", "frames": [' + str(coco) + "]}")
    points, confidence, camera, fps = phasemp.load_keypoints(d / "k.json")
    assert points.shape == (1, 21, 2) and confidence.shape == (1, 21)
    np.testing.assert_allclose(points[0, hips], [11.5, 23.0])  # the middle of COCO's hips (11, 12)
    assert camera.focal == 1000.0 and confidence[0, hips] == 0.5
    assert np.isnan(points[0, phasemp.canonical_skeleton().index("Toes_L")]).all()
    (d / "bad.json").write_text('{"fps": 30, "layout": "coco17", "frames": [[[1, 2, 1]]]}')
    with pytest.raises(phasemp.InputError, match="17"):
        phasemp.load_keypoints(d / "bad.json")
