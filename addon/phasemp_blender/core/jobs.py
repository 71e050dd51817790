"""A unit of work run in a worker thread, with progress and cancel (no bpy).

The operator's modal loop polls :attr:`Job.progress` and :meth:`Job.done`
from Blender's main thread; Esc calls :meth:`Job.cancel`. The work itself
must not touch bpy data: read everything before, write everything after.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Generic, TypeVar

import phasemp

T = TypeVar("T")


class Job(Generic[T]):
    """Runs ``work(progress, cancel)`` in a daemon thread."""

    def __init__(self, work: Callable[[Callable[[float], None], phasemp.CancelToken], T]) -> None:
        self._work = work
        self.token = phasemp.CancelToken()
        self.progress = 0.0
        self.result: T | None = None
        self.error: BaseException | None = None
        self._thread = threading.Thread(target=self._main, name="phasemp-job", daemon=True)

    def _report(self, fraction: float) -> None:
        self.progress = fraction

    def _main(self) -> None:
        try:
            self.result = self._work(self._report, self.token)
        except BaseException as e:  # handed to the main thread, which reports it
            self.error = e

    def start(self) -> Job[T]:
        self._thread.start()
        return self

    def done(self) -> bool:
        return not self._thread.is_alive()

    def cancel(self) -> None:
        self.token.cancel()

    def wait(self, timeout: float | None = None) -> bool:
        self._thread.join(timeout)
        return self.done()

    @property
    def cancelled(self) -> bool:
        return isinstance(self.error, phasemp.Cancelled)


def run_now(work: Callable[[Callable[[float], None], phasemp.CancelToken], T], token: phasemp.CancelToken | None = None) -> T:
    """Runs the same work in the calling thread (background mode, scripts)."""
    return work(lambda f: None, token or phasemp.CancelToken())
