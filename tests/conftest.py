"""Shared paths for the Python tests."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CMU = ROOT / "rust" / "motion" / "tests" / "fixtures" / "cmu_01_01.bvh"
BANDAI = sorted((ROOT / "samples" / "bandai").glob("*.bvh.gz"))
