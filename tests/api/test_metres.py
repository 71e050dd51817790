"""The learned tasks state their units (metres) and refuse inputs clearly in another."""

from __future__ import annotations

import numpy as np
import phasemp
import pytest

from conftest import BANDAI


@pytest.fixture(scope="module")
def walk() -> phasemp.Motion:
    return phasemp.to_canonical(phasemp.load_bvh(BANDAI[1])).slice(0, 70)


def _scaled(m: phasemp.Motion, skeleton: float, root: float) -> phasemp.Motion:
    t = m.translations.copy()
    t[:, 1:] *= skeleton
    t[:, 0] *= root
    return phasemp.Motion(phasemp.Skeleton(m.names, m.parents.tolist(), m.offsets * skeleton), t, m.rotations, m.fps)


def test_docs_state_metres() -> None:
    assert "metres" in (phasemp.__doc__ or "")
    for fn in (phasemp.inbetween, phasemp.denoise, phasemp.fit_positions, phasemp.lift2d, phasemp.extract_phase):
        assert "metres" in (fn.__doc__ or ""), fn


@pytest.mark.parametrize(
    "skeleton, root, match",
    [
        (100.0, 100.0, r"legs are 80\.\d+ long, 100× .* look like centimetres: multiply by 0\.01"),
        (1000.0, 1000.0, "look like millimetres"),
        (1.0, 100.0, r"root is 9\d\.\d+ above the ground .* look like centimetres"),
    ],
)
def test_motions_not_in_metres_are_refused(walk: phasemp.Motion, skeleton: float, root: float, match: str) -> None:
    bad = _scaled(walk, skeleton, root)
    keys = np.zeros(walk.frames, dtype=bool)
    keys[::30] = keys[-1] = True
    for call in (
        lambda: phasemp.inbetween(bad, keys, iterations=1),
        lambda: phasemp.denoise(bad, iterations=1),
        lambda: phasemp.extract_phase(bad),
    ):
        with pytest.raises(phasemp.InputError, match=match):
            call()


def test_a_small_body_in_metres_is_not_refused(walk: phasemp.Motion) -> None:
    child = _scaled(walk, 0.6, 0.6)
    assert phasemp.extract_phase(child).frames == walk.frames


@pytest.mark.parametrize("scale, unit", [(100.0, "centimetres"), (1000.0, "millimetres"), (1 / 0.0254, "inches")])
def test_positions_not_in_metres_are_refused(walk: phasemp.Motion, scale: float, unit: str) -> None:
    p = walk.global_positions() * scale
    p[:, 6:] = np.nan  # a few trackers
    with pytest.raises(phasemp.InputError, match=f"positions must be metres. They look like {unit}"):
        phasemp.fit_positions(p, task="track", iterations=1)


def test_positions_in_metres_pass(walk: phasemp.Motion) -> None:
    p = walk.global_positions()
    p[:, 6:] = np.nan
    fit = phasemp.fit_positions(p, task="track", stage1_only=True)
    assert fit.motion.frames == walk.frames
