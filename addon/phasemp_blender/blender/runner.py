"""How a task operator runs: it reads Blender data on the main thread
(``prepare``), runs the work without touching bpy (in a worker thread with a
progress bar and Esc to cancel in the UI; straight from ``execute()`` in
background mode, where Blender runs ``execute()`` even for ``INVOKE_DEFAULT``
and timers never fire), then writes the result (``finish``). A failing or
cancelled run writes nothing."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import bpy
import phasemp

from ..core import jobs
from ..core.tasks import TaskError

Work = Callable[[Callable[[float], None], phasemp.CancelToken], Any]
Finish = Callable[[bpy.types.Context, Any], str]


def headless() -> bool:
    """True in background mode: no timers, no modal handlers; operators run
    straight from ``execute()``."""
    return bool(bpy.app.background)


class _Runner:
    """The shared run logic of the task operators (see the module doc)."""

    bl_options = {"REGISTER", "UNDO"}
    _job: jobs.Job[Any] | None = None
    _timer: Any = None
    _finish: Finish | None = None

    def prepare(self, context: Any) -> tuple[Work, Finish]:
        raise NotImplementedError

    def _setting(self, context: Any, name: str) -> Any:
        if self.properties.is_property_set(name):  # type: ignore[attr-defined]
            return getattr(self, name)
        return getattr(context.scene.phasemp, name)

    def _fail(self, e: BaseException) -> set[str]:
        if isinstance(e, phasemp.Cancelled):
            self.report({"WARNING"}, "PhaseMP: cancelled; nothing was changed")  # type: ignore[attr-defined]
        elif isinstance(e, (TaskError, phasemp.PhaseMPError)):
            self.report({"ERROR"}, f"PhaseMP: {e}")  # type: ignore[attr-defined]
        else:
            self.report({"ERROR"}, f"PhaseMP: unexpected error ({type(e).__name__}: {e})")  # type: ignore[attr-defined]
        return {"CANCELLED"}

    def _done(self, context: Any, finish: Finish, result: Any, warnings: list[str]) -> set[str]:
        try:
            msg = finish(context, result)
        except Exception as e:
            return self._fail(e)
        if warnings:
            self.report({"WARNING"}, f"PhaseMP: {msg}; " + "; ".join(warnings))  # type: ignore[attr-defined]
        else:
            self.report({"INFO"}, f"PhaseMP: {msg}")  # type: ignore[attr-defined]
        return {"FINISHED"}

    def run_sync(self, context: Any, token: phasemp.CancelToken | None = None) -> set[str]:
        """The whole run in the calling thread (``execute()``; scripts and tests)."""
        reporter = jobs.Reporter()
        try:
            work, finish = self.prepare(context)
            result = jobs.run_now(work, token, reporter)
        except Exception as e:
            return self._fail(e)
        return self._done(context, finish, result, reporter.warnings)

    def execute(self, context: Any) -> set[str]:
        return self.run_sync(context)

    def invoke(self, context: Any, event: Any) -> set[str]:
        if headless():
            return self.execute(context)
        wm = context.window_manager
        if wm.phasemp_running:
            self.report({"ERROR"}, f"PhaseMP: '{wm.phasemp_running}' is still running")  # type: ignore[attr-defined]
            return {"CANCELLED"}
        try:
            work, self._finish = self.prepare(context)
        except Exception as e:
            return self._fail(e)
        self._job = jobs.Job(work).start()
        self._timer = wm.event_timer_add(0.1, window=context.window)
        wm.phasemp_running = self.bl_label  # type: ignore[attr-defined]
        wm.phasemp_progress = 0.0
        wm.progress_begin(0.0, 1.0)
        wm.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def _cleanup(self, context: Any) -> None:
        wm = context.window_manager
        if self._timer is not None:
            wm.event_timer_remove(self._timer)
            self._timer = None
        wm.progress_end()
        wm.phasemp_running = ""
        wm.phasemp_progress = 0.0
        for area in context.screen.areas if context.screen else ():
            area.tag_redraw()

    def modal(self, context: Any, event: Any) -> set[str]:
        job = self._job
        assert job is not None
        if event.type == "ESC" and event.value == "PRESS":
            job.cancel()
            return {"RUNNING_MODAL"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        context.window_manager.phasemp_progress = job.progress
        context.window_manager.progress_update(job.progress)
        for area in context.screen.areas if context.screen else ():
            if area.type == "VIEW_3D":
                area.tag_redraw()
        if not job.done():
            return {"RUNNING_MODAL"}
        self._cleanup(context)
        if job.error is not None:
            return self._fail(job.error)
        assert self._finish is not None
        return self._done(context, self._finish, job.result, job.warnings)

    def cancel(self, context: Any) -> None:
        if self._job is not None:
            self._job.cancel()
            self._job.wait(5.0)
        self._cleanup(context)
