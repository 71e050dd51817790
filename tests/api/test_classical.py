"""The classical methods: keys kept, progress, cancel, GIL released."""

from __future__ import annotations

import threading
import time

import numpy as np
import phasemp
import pytest

from conftest import BANDAI


@pytest.fixture(scope="module")
def walk() -> phasemp.Motion:
    return phasemp.load_bvh(BANDAI[0])


def _known(frames: int, every: int) -> np.ndarray:
    k = np.zeros(frames, dtype=bool)
    k[::every] = True
    return k


@pytest.mark.parametrize("fn", [phasemp.interp, phasemp.bezier], ids=["interp", "bezier"])
def test_inbetween_keeps_keys_bit_for_bit(walk: phasemp.Motion, fn: object) -> None:
    known = _known(walk.frames, 10)
    out = fn(walk, known)  # type: ignore[operator]
    assert out.frames == walk.frames and out.names == walk.names
    np.testing.assert_array_equal(out.rotations[known], walk.rotations[known])
    np.testing.assert_array_equal(out.translations[known], walk.translations[known])
    assert not np.array_equal(out.rotations[~known], walk.rotations[~known])
    np.testing.assert_allclose(np.linalg.norm(out.rotations, axis=-1), 1.0, atol=1e-5)


@pytest.mark.parametrize(
    "call",
    [lambda m, **kw: phasemp.butterworth(m, 3.0, 4, **kw), lambda m, **kw: phasemp.savgol(m, 9, 3, **kw)],
    ids=["butterworth", "savgol"],
)
def test_smoothing_reduces_jitter(walk: phasemp.Motion, call: object) -> None:
    rng = np.random.default_rng(0)
    noisy_t = walk.translations + rng.normal(0, 0.01, walk.translations.shape).astype(np.float32)
    noisy_t[:, 1:] = walk.translations[:, 1:]
    noisy = phasemp.Motion(walk.skeleton, noisy_t, walk.rotations, walk.fps)
    seen: list[float] = []
    out = call(noisy, progress=seen.append)  # type: ignore[operator]
    assert seen[0] == 0.0 and seen[-1] == 1.0
    err_in = np.abs(noisy.translations[:, 0] - walk.translations[:, 0]).mean()
    err_out = np.abs(out.translations[:, 0] - walk.translations[:, 0]).mean()
    assert err_out < 0.7 * err_in


def test_bad_settings_are_input_errors(walk: phasemp.Motion) -> None:
    with pytest.raises(phasemp.InputError, match="odd"):
        phasemp.savgol(walk, 8, 3)
    with pytest.raises(phasemp.InputError):
        phasemp.butterworth(walk, cutoff_hz=walk.fps)  # above Nyquist
    with pytest.raises(phasemp.InputError, match="known"):
        phasemp.interp(walk, np.ones(3, bool))
    with pytest.raises(phasemp.InputError, match="no known frame"):
        phasemp.interp(walk, np.zeros(walk.frames, bool))


def test_cancel_token(walk: phasemp.Motion) -> None:
    token = phasemp.CancelToken()
    assert not token.cancelled
    token.cancel()
    assert token.cancelled and "True" in repr(token)
    for call in (
        lambda: phasemp.butterworth(walk, cancel=token),
        lambda: phasemp.savgol(walk, cancel=token),
        lambda: phasemp.interp(walk, _known(walk.frames, 5), cancel=token),
        lambda: phasemp.bezier(walk, _known(walk.frames, 5), cancel=token),
    ):
        with pytest.raises(phasemp.Cancelled):
            call()
    assert issubclass(phasemp.Cancelled, phasemp.PhaseMPError)


def test_progress_callback_errors_propagate(walk: phasemp.Motion) -> None:
    def boom(f: float) -> None:
        raise KeyError("from the callback")

    with pytest.raises(KeyError, match="from the callback"):
        phasemp.butterworth(walk, progress=boom)


def test_gil_is_released(walk: phasemp.Motion) -> None:
    """Another Python thread keeps running while the native work runs."""
    long = phasemp.Motion(
        walk.skeleton, np.tile(walk.translations, (20, 1, 1)), np.tile(walk.rotations, (20, 1, 1)), walk.fps
    )
    ticks = [0]
    stop = threading.Event()

    def spin() -> None:
        while not stop.is_set():
            ticks[0] += 1
            time.sleep(0.0005)

    t = threading.Thread(target=spin)
    t.start()
    try:
        start = time.perf_counter()
        before = ticks[0]
        phasemp.savgol(long, 31, 3)
        elapsed = time.perf_counter() - start
        during = ticks[0] - before
    finally:
        stop.set()
        t.join()
    if elapsed > 0.05:  # only meaningful when the call took a while
        assert during > 5
