"""The modal (UI) path of the task operators: worker thread, progress, Esc.

Headless Blender never fires timers and cannot add modal handlers, so these
tests drive the operators' own invoke/modal methods with a stand-in window
manager and TIMER/ESC events; the work, the reading and the writing are real.
"""

from __future__ import annotations

import time
from typing import Any

import bpy
import pytest

from conftest import assert_same, snapshot


class WindowManager:
    def __init__(self) -> None:
        self.phasemp_running = ""
        self.phasemp_progress = 0.0
        self.progress: list[float] = []
        self.handlers = 0
        self.timers = 0

    def event_timer_add(self, step: float, window: Any = None) -> object:
        self.timers += 1
        return object()

    def event_timer_remove(self, timer: object) -> None:
        self.timers -= 1

    def modal_handler_add(self, op: Any) -> None:
        self.handlers += 1

    def progress_begin(self, lo: float, hi: float) -> None:
        pass

    def progress_update(self, value: float) -> None:
        self.progress.append(value)

    def progress_end(self) -> None:
        pass


class Context:
    """bpy.context with a stand-in window manager and no window."""

    def __init__(self) -> None:
        self.window_manager = WindowManager()
        self.window = None
        self.screen = None

    def __getattr__(self, name: str) -> Any:
        return getattr(bpy.context, name)


class Event:
    def __init__(self, type: str, value: str = "NOTHING") -> None:
        self.type, self.value = type, value


def _operator(addon: Any, cls_name: str, **props: Any) -> Any:
    """An instance of the operator's logic outside bpy.ops (reports collected)."""
    cls = getattr(addon.blender.operators, cls_name)

    class Props:
        def is_property_set(self, name: str) -> bool:
            return name in props

    own = {k: v for k, v in vars(cls).items() if callable(v) and not k.startswith("__")}
    base = type("Base", (cls.__mro__[1],), own)  # the operator's logic, without bpy.types.Operator

    class Op(base):  # type: ignore[misc, valid-type]
        bl_label = cls.bl_label
        properties = Props()
        reports: list[tuple[set[str], str]] = []

        def report(self, kind: set[str], msg: str) -> None:
            self.reports.append((kind, msg))

    op = Op()
    for k, v in props.items():
        setattr(op, k, v)
    return op


@pytest.fixture(autouse=True)
def ui_mode(addon: Any, monkeypatch: pytest.MonkeyPatch) -> None:
    """Makes the operators take their UI (modal) path."""
    monkeypatch.setattr(addon.blender.runner, "headless", lambda: False)
    monkeypatch.setattr(addon.blender.operators, "headless", lambda: False)


def _drive(op: Any, ctx: Context, cancel_after: int | None = None, timeout: float = 30.0) -> set[str]:
    assert op.invoke(ctx, Event("LEFTMOUSE", "PRESS")) == {"RUNNING_MODAL"}
    assert ctx.window_manager.phasemp_running and ctx.window_manager.handlers == 1
    start, ticks = time.time(), 0
    while time.time() - start < timeout:
        if cancel_after is not None and ticks == cancel_after:
            assert op.modal(ctx, Event("ESC", "PRESS")) == {"RUNNING_MODAL"}
        r = op.modal(ctx, Event("TIMER"))
        ticks += 1
        if r != {"RUNNING_MODAL"}:
            return r  # type: ignore[no-any-return]
        time.sleep(0.01)
    pytest.fail("the job did not finish")


def test_modal_run_writes_the_action(walk: Any, addon: Any, monkeypatch: pytest.MonkeyPatch) -> None:
    original = walk.animation_data.action
    op = _operator(addon, "PHASEMP_OT_smooth", smooth_method="SAVGOL", window=9, polyorder=3)
    ctx = Context()
    assert _drive(op, ctx) == {"FINISHED"}
    assert walk.animation_data.action.name.startswith(original.name + ".phasemp")
    assert ctx.window_manager.progress and ctx.window_manager.progress[-1] == pytest.approx(1.0)
    assert ctx.window_manager.phasemp_running == "" and ctx.window_manager.timers == 0
    assert any("wrote action" in m for _, m in op.reports)


def test_esc_cancels_and_leaves_nothing(walk: Any, addon: Any, monkeypatch: pytest.MonkeyPatch) -> None:
    # Slow the work down so that Esc arrives while it runs.
    tasks = addon.core.tasks
    real_run = tasks.run

    def slow_run(*args: Any, **kwargs: Any) -> Any:
        time.sleep(0.3)
        return real_run(*args, **kwargs)

    monkeypatch.setattr(tasks, "run", slow_run)
    original = walk.animation_data.action
    before = snapshot(original)
    names = {a.name for a in bpy.data.actions}
    op = _operator(addon, "PHASEMP_OT_smooth", smooth_method="BUTTERWORTH", cutoff_hz=3.0, order=4)
    ctx = Context()
    assert _drive(op, ctx, cancel_after=0) == {"CANCELLED"}
    assert {a.name for a in bpy.data.actions} == names
    assert walk.animation_data.action == original
    assert_same(snapshot(original), before)
    assert any(kind == {"WARNING"} and "cancelled" in m for kind, m in op.reports)
    assert ctx.window_manager.phasemp_running == "" and ctx.window_manager.timers == 0


def test_modal_error_is_reported(walk: Any, addon: Any) -> None:
    op = _operator(addon, "PHASEMP_OT_smooth", smooth_method="SAVGOL", window=8, polyorder=3)
    ctx = Context()
    names = {a.name for a in bpy.data.actions}
    assert _drive(op, ctx) == {"CANCELLED"}
    assert any(kind == {"ERROR"} and "odd" in m for kind, m in op.reports)
    assert {a.name for a in bpy.data.actions} == names
