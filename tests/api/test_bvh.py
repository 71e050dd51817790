"""BVH round trips, array shapes and dtypes, typed errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import phasemp
import pytest

from conftest import BANDAI, CMU

SOURCES = ([CMU] if CMU.exists() else []) + BANDAI


def _scale(path: Path) -> float:
    return phasemp.preset_scale("cmu") if path == CMU else 0.01


@pytest.fixture(params=SOURCES, ids=lambda p: p.name)
def source(request: pytest.FixtureRequest) -> Path:
    return request.param  # type: ignore[no-any-return]


def test_samples_present() -> None:
    assert len(BANDAI) >= 2, "samples/bandai/*.bvh.gz are part of the repository"


def test_arrays_have_documented_shapes(source: Path) -> None:
    m = phasemp.load_bvh(source, scale=_scale(source))
    f, j = m.frames, m.joints
    assert f > 10 and j > 10 and len(m) == f
    assert m.translations.shape == (f, j, 3) and m.translations.dtype == np.float32
    assert m.rotations.shape == (f, j, 4) and m.rotations.dtype == np.float32
    assert m.offsets.shape == (j, 3) and m.offsets.dtype == np.float32
    assert m.parents.shape == (j,) and m.parents.dtype == np.int32
    assert m.parents[0] == -1 and (m.parents[1:] < np.arange(1, j)).all()
    assert len(m.names) == j and m.skeleton.names == m.names
    np.testing.assert_allclose(np.linalg.norm(m.rotations, axis=-1), 1.0, atol=1e-5)
    g = m.global_positions()
    assert g.shape == (f, j, 3) and g.dtype == np.float32
    np.testing.assert_allclose(g[:, 0], m.translations[:, 0], atol=1e-6)
    assert m.global_rotations().shape == (f, j, 4)


def test_save_load_round_trip(source: Path, tmp_path: Path) -> None:
    m = phasemp.load_bvh(source, scale=_scale(source))
    for name in ("out.bvh", "out.bvh.gz"):
        path = tmp_path / name
        phasemp.save_bvh(m, path, scale=1.0 / _scale(source))
        back = phasemp.load_bvh(path, scale=_scale(source))
        assert back.names == m.names and back.frames == m.frames
        assert back.fps == pytest.approx(m.fps)
        np.testing.assert_allclose(back.global_positions(), m.global_positions(), atol=1e-3)
    text = phasemp.bvh_string(m, scale=1.0 / _scale(source))
    assert text.startswith("HIERARCHY")
    again = phasemp.parse_bvh(text.encode(), scale=_scale(source))
    assert again.frames == m.frames


def test_motion_from_arrays_round_trip() -> None:
    m = phasemp.load_bvh(BANDAI[0])
    rebuilt = phasemp.Motion(
        phasemp.Skeleton(m.names, m.parents.tolist(), m.offsets), m.translations, m.rotations, m.fps
    )
    np.testing.assert_array_equal(rebuilt.translations, m.translations)
    np.testing.assert_allclose(rebuilt.rotations, m.rotations, atol=1e-7)
    # (w, x, y, z): the identity is w = 1.
    rest = phasemp.Motion(m.skeleton, m.translations[:2], np.tile([1.0, 0, 0, 0], (2, m.joints, 1)), 30.0)
    assert (rest.rotations[..., 0] == 1.0).all()
    assert m.slice(2, 5).frames == 3


def test_bad_bvh_is_bvh_error(tmp_path: Path) -> None:
    with pytest.raises(phasemp.BvhError, match="line"):
        phasemp.parse_bvh("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n")
    with pytest.raises(phasemp.BvhError):
        phasemp.parse_bvh(b"\xff\xfe not text")
    bad = tmp_path / "bad.bvh"
    bad.write_text("MOTION\nFrames: 1\n")
    with pytest.raises(phasemp.BvhError, match="bad.bvh"):
        phasemp.load_bvh(bad)
    with pytest.raises(phasemp.BvhError):
        phasemp.load_bvh(tmp_path / "missing.bvh")
    assert issubclass(phasemp.BvhError, phasemp.PhaseMPError)


def test_bad_arrays_are_input_errors() -> None:
    m = phasemp.load_bvh(BANDAI[0])
    s = m.skeleton
    f, j = 4, m.joints
    t = np.zeros((f, j, 3), np.float32)
    q = np.tile(np.float32([1, 0, 0, 0]), (f, j, 1))
    with pytest.raises(phasemp.InputError, match="rotations"):
        phasemp.Motion(s, t, q[..., :3], 30.0)
    with pytest.raises(phasemp.InputError, match="translations"):
        phasemp.Motion(s, t[0], q, 30.0)
    with pytest.raises(phasemp.InputError):
        phasemp.Motion(s, t[:, :3], q[:, :3], 30.0)
    with pytest.raises(phasemp.InputError, match="non-finite"):
        phasemp.Motion(s, np.full_like(t, np.nan), q, 30.0)
    with pytest.raises(phasemp.InputError, match="zero quaternion"):
        phasemp.Motion(s, t, np.zeros_like(q), 30.0)
    with pytest.raises(phasemp.InputError, match="frame rate"):
        phasemp.Motion(s, t, q, 0.0)
    with pytest.raises(phasemp.InputError):
        phasemp.Motion(s, "not an array", q, 30.0)  # type: ignore[arg-type]
    with pytest.raises(phasemp.InputError):
        phasemp.Skeleton(["a", "b"], [-1], np.zeros((2, 3)))
    with pytest.raises(phasemp.InputError, match="before its parent"):
        phasemp.Skeleton(["a", "b"], [-1, 1], np.zeros((2, 3)))
    with pytest.raises(phasemp.InputError):
        s.index("no such joint")
    with pytest.raises(phasemp.InputError):
        phasemp.load_bvh(BANDAI[0], scale=0.0)
    # float64 and lists are accepted (cast to float32).
    ok = phasemp.Motion(s, t.astype(np.float64), q.tolist(), 30.0)
    assert ok.translations.dtype == np.float32
