"""Smooths every BVH file in a folder with the PhaseMP extension; writes a
smoothed BVH and a .blend file (original and smoothed actions) per take.

In Blender (the extension installed and enabled):

    blender -b -P scripts/blender_batch_smooth.py -- IN_DIR OUT_DIR [--method SAVGOL] [--window 9]

or with the `bpy` package from PyPI (installs the built extension zip into a
temporary Blender user folder first):

    python scripts/blender_batch_smooth.py IN_DIR OUT_DIR --install dist/phasemp-0.1.0.zip

`.bvh.gz` files are decompressed first. Prints one line per take.
"""

from __future__ import annotations

import argparse
import gzip
import os
import shutil
import sys
import tempfile
from pathlib import Path


def parse(argv: list[str]) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description="Smooth every BVH in a folder with PhaseMP.")
    ap.add_argument("input", type=Path)
    ap.add_argument("output", type=Path)
    ap.add_argument("--method", default="BUTTERWORTH", choices=["BUTTERWORTH", "SAVGOL", "PHASEMP_DENOISE"])
    ap.add_argument("--cutoff-hz", type=float, default=3.0)
    ap.add_argument("--order", type=int, default=4)
    ap.add_argument("--window", type=int, default=9)
    ap.add_argument("--polyorder", type=int, default=3)
    ap.add_argument("--install", type=Path, help="extension zip to install first (bpy package only)")
    return ap.parse_args(argv)


def smooth_folder(args: argparse.Namespace) -> int:
    import bpy

    if not hasattr(bpy.ops.phasemp, "smooth") or not hasattr(bpy.types.Scene, "phasemp"):
        print("error: the PhaseMP extension is not enabled in this Blender", file=sys.stderr)
        return 2
    files = sorted(p for p in args.input.iterdir() if p.name.endswith((".bvh", ".bvh.gz")))
    if not files:
        print(f"error: no .bvh or .bvh.gz file in {args.input}", file=sys.stderr)
        return 2
    args.output.mkdir(parents=True, exist_ok=True)
    failures = 0
    with tempfile.TemporaryDirectory() as tmp:
        for src in files:
            stem = src.name.removesuffix(".gz").removesuffix(".bvh")
            path = src
            if src.name.endswith(".gz"):
                path = Path(tmp) / f"{stem}.bvh"
                path.write_bytes(gzip.decompress(src.read_bytes()))
            bpy.ops.wm.read_homefile(use_empty=True)
            bpy.ops.import_anim.bvh(filepath=str(path), rotate_mode="QUATERNION", update_scene_fps=True, update_scene_duration=True)
            obj = bpy.context.active_object
            kwargs = {"smooth_method": args.method}
            if args.method == "BUTTERWORTH":
                kwargs.update(cutoff_hz=args.cutoff_hz, order=args.order)
            else:
                kwargs.update(window=args.window, polyorder=args.polyorder)
            try:
                bpy.ops.phasemp.smooth(**kwargs)
            except RuntimeError as e:  # the operator's report
                print(f"{src.name}: FAILED {e}")
                failures += 1
                continue
            out_bvh = args.output / f"{stem}.smooth.bvh"
            bpy.ops.export_anim.bvh(filepath=str(out_bvh), frame_start=bpy.context.scene.frame_start, frame_end=bpy.context.scene.frame_end, rotate_mode="NATIVE")
            out_blend = args.output / f"{stem}.blend"
            bpy.ops.wm.save_as_mainfile(filepath=str(out_blend), check_existing=False)
            print(f"{src.name}: {obj.animation_data.action.name} -> {out_bvh.name}, {out_blend.name}")
    return 1 if failures else 0


def main(argv: list[str]) -> int:
    args = parse(argv)
    resources = None
    if args.install:
        resources = tempfile.mkdtemp(prefix="phasemp-batch-")
        os.environ["BLENDER_USER_RESOURCES"] = resources
    import bpy

    module = "bl_ext.user_default.phasemp"
    if args.install:
        bpy.ops.extensions.package_install_files(filepath=str(args.install), repo="user_default", enable_on_install=True)
    try:
        return smooth_folder(args)
    finally:
        if args.install:
            import addon_utils

            addon_utils.disable(module, default_set=True)
            shutil.rmtree(resources or "", ignore_errors=True)


if __name__ == "__main__":
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else sys.argv[1:]
    raise SystemExit(main(argv))
