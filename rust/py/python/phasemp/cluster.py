"""A library of takes on a Ray cluster: one Ray task per file.

``ray_batch`` does what ``phasemp batch TASK IN_DIR OUT_DIR`` does on one
machine — the same per-take function (:func:`phasemp.process_take`), the same
outputs, bit for bit, and the same JSON report in ``OUT_DIR/phasemp-batch.json``
— with the takes spread over the workers of a Ray cluster::

    import ray, phasemp.cluster
    ray.init(address="auto")          # or nothing: a local cluster is started
    report = phasemp.cluster.ray_batch("denoise", "/mnt/takes", "/mnt/clean")
    print(report["done"], report["failed"])

The input and output folders must be reachable under the same paths from every
worker (a shared file system). Each take is one task using one CPU; a take that
cannot be processed is a ``"failed"`` line in the report with the reason, and
the others go on. Takes whose output exists are skipped unless
``overwrite=True``, so a stopped run can be started again.

Any other engine can run the same function: :func:`phasemp.find_takes` lists
the takes and :func:`phasemp.process_take` (plain, picklable arguments) does
one; ``Model`` objects pickle as the way they were made.

Needs ``pip install ray`` (it is not a dependency of ``phasemp``).
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ._native import InputError, Model, _check_take_options, find_takes, process_take

#: The report's file name in the output folder (as ``phasemp batch``).
REPORT_FILE = "phasemp-batch.json"

def _take_on_worker(
    task: str, input_dir: str, take: str, output_dir: str, options: dict[str, Any]
) -> dict[str, Any]:
    return process_take(task, input_dir, take, output_dir, **options)


def _inside(a: Path, b: Path) -> bool:
    return a.resolve().is_relative_to(b.resolve())


def ray_batch(
    task: str,
    input_dir: str | os.PathLike[str],
    output_dir: str | os.PathLike[str],
    *,
    every: int | None = None,
    fps: float | None = None,
    bone_map: str | dict[str, str] | None = None,
    scale: float | None = None,
    model: Model | None = None,
    iterations: int | None = None,
    mode: str = "fast",
    overwrite: bool = False,
    report: str | os.PathLike[str] | None = None,
    progress: Callable[[float], None] | None = None,
) -> dict[str, Any]:
    """Runs ``task`` (``"denoise"``, ``"inbetween"``, ``"convert"``) on every
    take under ``input_dir`` as Ray tasks and writes the results under
    ``output_dir`` (same relative paths) and the report (``report``, default
    ``output_dir/phasemp-batch.json``). Returns the report: ``takes``,
    ``done``, ``skipped``, ``failed``, ``seconds`` and ``results`` (one line per
    take, as :func:`phasemp.process_take` returns them, in the order of
    :func:`phasemp.find_takes`). The options are those of ``phasemp batch``;
    ``progress`` gets the fraction of takes finished.

    Starts a local Ray instance when none is connected (``ray.init()``).
    Raises :class:`InputError` for bad arguments or folders; a take that fails
    does not raise."""
    try:
        import ray  # type: ignore[import-not-found,import-untyped,unused-ignore]
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise InputError("phasemp.cluster.ray_batch needs Ray: pip install ray") from e

    # Bad options are refused here, once, rather than in every task.
    _check_take_options(
        task, every=every, fps=fps, bone_map=bone_map, scale=scale, iterations=iterations,
        mode=mode,
    )
    src, dst = Path(input_dir).absolute(), Path(output_dir).absolute()
    takes = find_takes(src)
    if not takes:
        raise InputError(f"no .bvh or .bvh.gz files under {src}")
    if _inside(dst, src) or _inside(src, dst):
        raise InputError(
            f"the output folder {dst} must lie outside the input folder {src} (and the reverse)"
        )
    dst.mkdir(parents=True, exist_ok=True)
    options: dict[str, Any] = dict(
        every=every, fps=fps, bone_map=bone_map, scale=scale, model=model,
        iterations=iterations, mode=mode, overwrite=overwrite,
    )
    if not ray.is_initialized():
        ray.init()
    remote = ray.remote(num_cpus=1)(_take_on_worker)
    started = time.monotonic()
    pending = {
        remote.remote(task, str(src), take, str(dst), options): i for i, take in enumerate(takes)
    }
    lines: list[dict[str, Any] | None] = [None] * len(takes)
    while pending:
        ready, _ = ray.wait(list(pending), num_returns=1)
        for ref in ready:
            lines[pending.pop(ref)] = ray.get(ref)
        if progress is not None:
            progress(1.0 - len(pending) / len(takes))
    results = [line for line in lines if line is not None]
    count = {s: sum(1 for line in results if line["status"] == s) for s in ("done", "skipped", "failed")}
    out = {
        "task": task,
        "input": str(src),
        "output": str(dst),
        "jobs": int(ray.cluster_resources().get("CPU", 0)),
        "takes": len(results),
        "done": count["done"],
        "skipped": count["skipped"],
        "failed": count["failed"],
        "seconds": time.monotonic() - started,
        "results": results,
    }
    path = Path(report) if report is not None else dst / REPORT_FILE
    path.write_text(json.dumps(out, indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
    return out
