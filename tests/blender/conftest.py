"""Headless Blender (the `bpy` package) with the built extension installed.

Run with the Python that has `bpy` (scripts/test uses .venv-bpy), one test
module per process. The extension zip comes from scripts/build_extension
(`dist/phasemp-*.zip`, or $PHASEMP_EXTENSION_ZIP). Blender's user resources
go to a temporary folder, so the user's own Blender setup is not touched.
"""

from __future__ import annotations

import gzip
import importlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType
from typing import Any

# Before bpy is imported: Blender reads it at start-up.
_RESOURCES = tempfile.mkdtemp(prefix="phasemp-blender-")
os.environ["BLENDER_USER_RESOURCES"] = _RESOURCES

import bpy  # noqa: E402  (first: it puts Blender's modules on the path)
import addon_utils  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
WALK = ROOT / "samples" / "bandai" / "dataset-1_walk_proud_001.bvh.gz"
MODULE = "bl_ext.user_default.phasemp"


def extension_zip() -> Path:
    env = os.environ.get("PHASEMP_EXTENSION_ZIP")
    if env:
        return Path(env)
    hits = sorted((ROOT / "dist").glob("phasemp-*.zip"))
    if not hits:
        pytest.fail("no dist/phasemp-*.zip: run scripts/build_extension first", pytrace=False)
    return hits[-1]


@pytest.fixture(scope="session", autouse=True)
def extension() -> Iterator[ModuleType]:
    r = bpy.ops.extensions.package_install_files(
        filepath=str(extension_zip()), repo="user_default", enable_on_install=True
    )
    assert r == {"FINISHED"}
    mod = importlib.import_module(MODULE)
    try:
        yield mod
    finally:
        # Unregister before the interpreter exits (4.2 crashes, 4.5 hangs otherwise).
        addon_utils.disable(MODULE, default_set=True)
        shutil.rmtree(_RESOURCES, ignore_errors=True)


@pytest.fixture
def addon(extension: ModuleType) -> Any:
    """The add-on's package (operators, bridge, core) as installed in Blender."""
    return importlib.import_module(MODULE + ".phasemp_blender")


@pytest.fixture(scope="session")
def walk_bvh(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("bvh") / "walk.bvh"
    path.write_bytes(gzip.decompress(WALK.read_bytes()))
    return path


def import_walk(path: Path, rotate_mode: str = "QUATERNION") -> Any:
    """An empty scene with the sample walk imported; returns the armature."""
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.import_anim.bvh(filepath=str(path), rotate_mode=rotate_mode, update_scene_fps=True, update_scene_duration=True)
    obj = bpy.context.active_object
    assert obj is not None and obj.type == "ARMATURE" and obj.animation_data.action is not None
    return obj


@pytest.fixture
def walk(walk_bvh: Path, extension: ModuleType) -> Any:
    return import_walk(walk_bvh)


def fcurves(action: Any, slot: Any = None) -> list[Any]:
    """Every F-curve of an action (all slots), whatever the Blender version."""
    if not hasattr(action, "layers"):
        return list(action.fcurves)
    out = []
    for layer in action.layers:
        for strip in layer.strips:
            for cb in strip.channelbags:
                if slot is None or cb.slot == slot:
                    out.extend(cb.fcurves)
    return out


def keys(fc: Any) -> np.ndarray:
    n = len(fc.keyframe_points)
    co = np.empty(2 * n, dtype=np.float32)
    fc.keyframe_points.foreach_get("co", co)
    return co.reshape(n, 2)


def snapshot(action: Any) -> dict[tuple[str, int], tuple[np.ndarray, ...]]:
    """Every key of every F-curve (co, handles, interpolation) as arrays."""
    out = {}
    for fc in fcurves(action):
        n = len(fc.keyframe_points)
        arrays = []
        for attr, width, dt in (("co", 2, np.float32), ("handle_left", 2, np.float32), ("handle_right", 2, np.float32), ("interpolation", 1, np.int32)):
            a = np.empty(n * width, dtype=dt)
            fc.keyframe_points.foreach_get(attr, a)
            arrays.append(a)
        out[(fc.data_path, fc.array_index)] = tuple(arrays)
    return out


def assert_same(a: dict[Any, tuple[np.ndarray, ...]], b: dict[Any, tuple[np.ndarray, ...]]) -> None:
    assert a.keys() == b.keys()
    for k in a:
        for x, y in zip(a[k], b[k]):
            assert x.tobytes() == y.tobytes(), k


def keep_only_keys(action: Any, frames: np.ndarray) -> None:
    """Reduces every F-curve of the action to its keys on ``frames`` (test input)."""
    for fc in fcurves(action):
        co = keys(fc)
        kept = co[np.isin(np.round(co[:, 0]).astype(int), frames)]
        fc.keyframe_points.clear()
        fc.keyframe_points.add(len(kept))
        fc.keyframe_points.foreach_set("co", kept.ravel())
        fc.update()
