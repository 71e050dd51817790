"""A unit of work run in a worker thread, with progress and cancel (no bpy).

The operator's modal loop polls :attr:`Job.progress` and :meth:`Job.done`
from Blender's main thread; Esc calls :meth:`Job.cancel`. The work itself
must not touch bpy data: read everything before, write everything after.

The work's progress callback is a :class:`Reporter`: besides the fraction
done, it collects warnings for the user (a fit that diverged in some clip,
say), which the operator shows in Blender's status bar when the work ends.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Generic, TypeVar

import phasemp

T = TypeVar("T")


class Reporter:
    """The progress callback handed to the work: ``reporter(fraction)``
    records the fraction done; :meth:`warn` adds a warning for the user."""

    def __init__(self) -> None:
        self.fraction = 0.0
        self.warnings: list[str] = []
        self._lock = threading.Lock()

    def __call__(self, fraction: float) -> None:
        self.fraction = fraction

    def warn(self, message: str) -> None:
        with self._lock:
            self.warnings.append(message)


def warn(progress: Callable[[float], None] | None, message: str) -> None:
    """Adds ``message`` to the run's warnings when ``progress`` is a
    :class:`Reporter` (a plain callback, or none, has nowhere to put it)."""
    if isinstance(progress, Reporter):
        progress.warn(message)


class Job(Generic[T]):
    """Runs ``work(progress, cancel)`` in a daemon thread."""

    def __init__(self, work: Callable[[Callable[[float], None], phasemp.CancelToken], T]) -> None:
        self._work = work
        self.token = phasemp.CancelToken()
        self.reporter = Reporter()
        self.result: T | None = None
        self.error: BaseException | None = None
        self._thread = threading.Thread(target=self._main, name="phasemp-job", daemon=True)

    @property
    def progress(self) -> float:
        return self.reporter.fraction

    @property
    def warnings(self) -> list[str]:
        return list(self.reporter.warnings)

    def _main(self) -> None:
        try:
            self.result = self._work(self.reporter, self.token)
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


def run_now(
    work: Callable[[Callable[[float], None], phasemp.CancelToken], T],
    token: phasemp.CancelToken | None = None,
    reporter: Reporter | None = None,
) -> T:
    """Runs the same work in the calling thread (background mode, scripts);
    ``reporter`` collects its warnings."""
    return work(reporter or Reporter(), token or phasemp.CancelToken())
