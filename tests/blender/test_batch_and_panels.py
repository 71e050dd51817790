"""The batch example script, and the panels' draw code (headless Blender
cannot draw, so a recording layout checks every property they name)."""

from __future__ import annotations

import runpy
from pathlib import Path
from typing import Any

import bpy
import pytest

from conftest import ROOT, WALK, import_walk


def test_batch_script_smooths_a_folder(tmp_path: Path, extension: Any) -> None:
    src = tmp_path / "in"
    src.mkdir()
    (src / WALK.name).write_bytes(WALK.read_bytes())
    out = tmp_path / "out"
    mod = runpy.run_path(str(ROOT / "scripts" / "blender_batch_smooth.py"))
    assert mod["smooth_folder"](mod["parse"]([str(src), str(out), "--method", "SAVGOL"])) == 0
    stem = WALK.name.removesuffix(".bvh.gz")
    assert (out / f"{stem}.smooth.bvh").stat().st_size > 10_000
    assert (out / f"{stem}.blend").exists()
    bpy.ops.wm.open_mainfile(filepath=str(out / f"{stem}.blend"))
    names = {a.name for a in bpy.data.actions}
    assert {stem, stem + ".phasemp"} <= names


class Layout:
    """Accepts every layout call; checks that `prop` names real properties."""

    def __init__(self) -> None:
        self.calls: list[str] = []

    def __getattr__(self, name: str) -> Any:
        def call(*args: Any, **kwargs: Any) -> Layout:
            self.calls.append(name)
            if name in ("prop", "prop_search"):
                data, prop = args[0], args[1]
                assert prop in data.bl_rna.properties, f"{type(data).__name__} has no property {prop!r}"
            if name == "prop_search":
                assert args[3] in args[2].bl_rna.properties
            if name == "operator":
                group, op = args[0].split(".")
                assert hasattr(getattr(bpy.ops, group), op), args[0]
            if name == "template_list":
                assert args[0] in dir(bpy.types), args[0]
            return self

        return call

    def __setattr__(self, name: str, value: Any) -> None:
        object.__setattr__(self, name, value)


@pytest.mark.parametrize("task", ["SMOOTH", "INBETWEEN"])
def test_panels_draw(walk_bvh: Path, extension: Any, task: str) -> None:
    obj = import_walk(walk_bvh)
    bpy.ops.phasemp.detect_bone_map()
    bpy.context.scene.phasemp.task = task
    bpy.context.scene.phasemp.range_mode = "CUSTOM"
    bpy.context.window_manager.phasemp_running = "Smooth Motion"
    for panel in (bpy.types.PHASEMP_PT_main, bpy.types.PHASEMP_PT_bone_map, bpy.types.PHASEMP_PT_task):
        assert panel.poll(bpy.context) if hasattr(panel, "poll") else True
        fake = type("P", (), {"layout": Layout()})()
        panel.draw(fake, bpy.context)
        assert fake.layout.calls
    # The bone map panel says how the learned methods read the rig (the walk is in centimetres).
    labels: list[str] = []
    fake = type("P", (), {"layout": Layout()})()
    fake.layout.label = lambda text="", **kw: labels.append(text)  # type: ignore[method-assign]
    bpy.types.PHASEMP_PT_bone_map.draw(fake, bpy.context)
    assert any(t.startswith("Rig read in centimetres") for t in labels), labels
    item = obj.data.phasemp_bone_map[0]
    layout = Layout()
    bpy.types.PHASEMP_UL_bone_map.draw_item(None, bpy.context, layout, obj.data, item, 0, obj.data, "phasemp_bone_map_index")
    assert "prop_search" in layout.calls
    bpy.context.window_manager.phasemp_running = ""
