"""The exception hierarchy, and panics arriving as PhaseMPError."""

from __future__ import annotations

import phasemp
import pytest
from phasemp import _native

from conftest import BANDAI


def test_hierarchy() -> None:
    for cls in (phasemp.BvhError, phasemp.BoneMapError, phasemp.ModelError, phasemp.InputError, phasemp.Cancelled):
        assert issubclass(cls, phasemp.PhaseMPError) and cls.__module__ == "phasemp"
    assert issubclass(phasemp.PhaseMPError, Exception)


def test_panic_is_a_phasemp_error_not_a_panic_exception() -> None:
    with pytest.raises(phasemp.PhaseMPError, match="internal error.*boom") as info:
        _native._panic_for_tests("boom")
    assert type(info.value) is phasemp.PhaseMPError


def test_wrong_argument_types_are_type_errors() -> None:
    m = phasemp.load_bvh(BANDAI[0])
    with pytest.raises(TypeError):
        phasemp.retarget(m, {"Hips": 3}, phasemp.canonical_skeleton())  # type: ignore[dict-item]
