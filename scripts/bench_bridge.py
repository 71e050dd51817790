"""Times the Blender bridge: reading and writing 1,000 frames × 22 bones.

    .venv-bpy/bin/python scripts/bench_bridge.py [--zip dist/phasemp-0.1.0.zip] [--repeat 15]

Installs the built extension into a temporary Blender user folder, imports
the sample walk (22 bones, quaternion rotations, location and rotation keys
on every bone), stretches its action to 1,000 frames, then times
``bridge.read_take`` (F-curves → arrays, ``foreach_get``) and
``bridge.write_action`` (arrays → a new action, ``keyframe_points.add`` +
``foreach_set``). Target: read + write ≤ 50 ms. Prints one JSON line with
the median wall times, the CPU time of the process (the same work measured
without the time other processes take from it), the floor (the bare bpy calls
that any bridge needs: foreach_get of every key, Action.copy, foreach_set,
FCurve.update) and the load average.
"""

from __future__ import annotations

import argparse
import gzip
import importlib
import json
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FRAMES = 1000


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--zip", type=Path, default=None)
    ap.add_argument("--repeat", type=int, default=15)
    args = ap.parse_args()
    zips = [args.zip] if args.zip else sorted((ROOT / "dist").glob("phasemp-*.zip"))
    if not zips or not zips[-1].exists():
        sys.exit("no extension zip: run scripts/build_extension first")

    res = tempfile.mkdtemp(prefix="phasemp-bench-")
    os.environ["BLENDER_USER_RESOURCES"] = res
    import bpy
    import addon_utils
    import numpy as np

    bpy.ops.extensions.package_install_files(filepath=str(zips[-1]), repo="user_default", enable_on_install=True)
    try:
        bridge = importlib.import_module("bl_ext.user_default.phasemp.phasemp_blender.blender.bridge")
        tmp = Path(res) / "walk.bvh"
        tmp.write_bytes(gzip.decompress((ROOT / "samples/bandai/dataset-1_walk_proud_001.bvh.gz").read_bytes()))
        bpy.ops.wm.read_homefile(use_empty=True)
        bpy.ops.import_anim.bvh(filepath=str(tmp), rotate_mode="QUATERNION")
        obj = bpy.context.active_object
        action, slot = bridge.current_action(obj)
        curves = list(bridge.action_fcurves(action, slot))
        for fc in curves:  # stretch every curve to FRAMES keys (the walk, looped)
            n = len(fc.keyframe_points)
            co = np.empty(2 * n, np.float32)
            fc.keyframe_points.foreach_get("co", co)
            v = np.resize(co[1::2], FRAMES)
            new = np.stack([np.arange(1, FRAMES + 1, dtype=np.float32), v], -1)
            fc.keyframe_points.clear()
            fc.keyframe_points.add(FRAMES)
            fc.keyframe_points.foreach_set("co", new.ravel())
            fc.update()
        reads, writes, cpu = [], [], []
        for _ in range(args.repeat):
            c0 = time.process_time()
            t0 = time.perf_counter()
            take = bridge.read_take(obj, action, slot, 1, FRAMES, 30.0)
            t1 = time.perf_counter()
            results = {b.name: bridge.take_mod.BoneResult(b.rotation, b.location) for b in take.bones}
            t2 = time.perf_counter()
            new = bridge.write_action(obj, action, slot, take, results)
            t3 = time.perf_counter()
            cpu.append(time.process_time() - c0)
            reads.append(t1 - t0)
            writes.append(t3 - t2)
            obj.animation_data.action = action
            if slot is not None:
                obj.animation_data.action_slot = slot
            bpy.data.actions.remove(new)
        # The floor: the same bpy calls with no logic around them (read every
        # curve's keys, copy the action, write every curve's keys, update).
        floor = []
        co = np.empty(2 * FRAMES, np.float32)
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            for fc in curves:
                fc.keyframe_points.foreach_get("co", co)
            dup = action.copy()
            for fc in bridge.action_fcurves(dup, bridge._matching_slot(dup, slot)):
                fc.keyframe_points.foreach_set("co", co)
                fc.update()
            floor.append(time.perf_counter() - t0)
            bpy.data.actions.remove(dup)
        read_ms = 1000 * statistics.median(reads)
        write_ms = 1000 * statistics.median(writes)
        print(json.dumps({
            "blender": bpy.app.version_string,
            "frames": FRAMES,
            "bones": len(take.bones),
            "fcurves": len(curves),
            "read_ms": round(read_ms, 2),
            "write_ms": round(write_ms, 2),
            "total_ms": round(read_ms + write_ms, 2),
            "total_best_ms": round(1000 * min(r + w for r, w in zip(reads, writes)), 2),
            "total_cpu_ms": round(1000 * statistics.median(cpu), 2),
            "bpy_floor_ms": round(1000 * statistics.median(floor), 2),
            "bpy_floor_best_ms": round(1000 * min(floor), 2),
            "load_avg_1min": round(os.getloadavg()[0], 2),
            "target_ms": 50,
        }))
    finally:
        addon_utils.disable("bl_ext.user_default.phasemp", default_set=True)
        shutil.rmtree(res, ignore_errors=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
