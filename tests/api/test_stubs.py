"""The .pyi stubs match the native module (mypy's stubtest) and type-check."""

from __future__ import annotations

import subprocess
import sys

from conftest import ROOT


def test_stubtest() -> None:
    r = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "phasemp"],
        capture_output=True, text=True, cwd=ROOT / "tests",
    )
    assert r.returncode == 0, r.stdout + r.stderr


def test_package_is_typed() -> None:
    import phasemp

    from pathlib import Path

    pkg = Path(phasemp.__file__).parent
    assert (pkg / "py.typed").exists() and (pkg / "_native.pyi").exists()
