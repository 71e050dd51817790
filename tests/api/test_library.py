"""A library of takes: `process_take` is what `phasemp batch` does per file,
and `phasemp.cluster.ray_batch` on a local Ray cluster writes the same files,
bit for bit, and the same report lines as the CLI."""

from __future__ import annotations

import json
import os
import pickle
import subprocess
from pathlib import Path

import numpy as np
import phasemp
import pytest

from conftest import CMU, ROOT

# The test build's binary (cargo honours CARGO_TARGET_DIR, e.g. a target folder shared between clones).
CLI = Path(os.environ.get("CARGO_TARGET_DIR") or ROOT / "target") / "debug" / "phasemp"
ITERATIONS = "2"  # a real fit, kept short: the comparison is of bits, not quality


def _first_seconds(frames: int) -> str:
    """The CMU fixture (120 fps, inches-scaled ASF rig) cut to `frames` frames."""
    head, motion = CMU.read_text().split("MOTION", 1)
    lines = motion.strip("\n").splitlines()
    return f"{head}MOTION\nFrames: {frames}\n{lines[1]}\n" + "\n".join(lines[2 : 2 + frames]) + "\n"


@pytest.fixture(scope="module")
def library(tmp_path_factory: pytest.TempPathFactory) -> Path:
    lib = tmp_path_factory.mktemp("library")
    (lib / "sub").mkdir()
    take = _first_seconds(480)
    for name in ("walk_01.bvh", "run_01.bvh", "sub/kick_03.bvh"):
        (lib / name).write_text(take)
    (lib / "broken.bvh").write_text("HIERARCHY\nROOT Hips\n{\n")
    return lib


def _cli_batch(*args: str) -> subprocess.CompletedProcess[str]:
    if not CLI.exists():
        pytest.fail(f"{CLI} is missing: build it first (cargo build -p phasemp-cli)")
    return subprocess.run([str(CLI), "batch", *args], capture_output=True, text=True)


def _files(root: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(root)): p.read_bytes()
        for p in sorted(root.rglob("*.bvh"))
    }


def _comparable(line: dict[str, object]) -> dict[str, object]:
    return {k: v for k, v in line.items() if k != "seconds"}


def test_find_takes_lists_the_folder_as_the_cli_does(library: Path) -> None:
    assert phasemp.find_takes(library) == ["broken.bvh", "run_01.bvh", "sub/kick_03.bvh", "walk_01.bvh"]
    with pytest.raises(phasemp.InputError, match="not a folder"):
        phasemp.find_takes(library / "walk_01.bvh")


def test_process_take_converts_reports_and_skips(library: Path, tmp_path: Path) -> None:
    line = phasemp.process_take("convert", library, "walk_01.bvh", tmp_path, fps=30.0)
    assert line["status"] == "done" and line["frames"] == 120 and line["fps"] == 30.0
    assert "start" not in line  # a conversion fits nothing
    written = phasemp.load_bvh(tmp_path / "walk_01.bvh")
    # Retargeted onto the canonical skeleton: same hips height as the CMU take's
    # own conversion (metres on both sides).
    reference = phasemp.resample(phasemp.to_canonical(phasemp.load_bvh(library / "walk_01.bvh")), 30.0)
    assert written.skeleton.names == phasemp.canonical_skeleton().names
    assert abs(float(written.translations[0, 0, 1]) - float(reference.translations[0, 0, 1])) < 1e-3
    again = phasemp.process_take("convert", library, "walk_01.bvh", tmp_path, fps=30.0)
    assert again["status"] == "skipped"
    bad = phasemp.process_take("convert", library, "broken.bvh", tmp_path)
    assert bad["status"] == "failed" and "broken.bvh" in bad["error"]
    assert not (tmp_path / "broken.bvh").exists()


def test_process_take_refuses_bad_options(library: Path, tmp_path: Path) -> None:
    with pytest.raises(phasemp.InputError, match="task 'smooth'"):
        phasemp.process_take("smooth", library, "walk_01.bvh", tmp_path)
    with pytest.raises(phasemp.InputError, match="every"):
        phasemp.process_take("inbetween", library, "walk_01.bvh", tmp_path, every=0)
    with pytest.raises(phasemp.InputError, match="neither a preset"):
        phasemp.process_take("denoise", library, "walk_01.bvh", tmp_path, bone_map="no-such-rig")


def test_models_pickle_as_the_way_they_were_made() -> None:
    m = pickle.loads(pickle.dumps(phasemp.Model("nophase")))
    assert not m.uses_phase and repr(m) == repr(phasemp.Model("nophase"))


def test_ray_batch_matches_the_cli_batch_bit_for_bit(library: Path, tmp_path: Path) -> None:
    # scripts/test installs Ray and sets PHASEMP_REQUIRE_RAY: there a missing Ray fails.
    if os.environ.get("PHASEMP_REQUIRE_RAY") != "1":
        pytest.importorskip("ray")
    import ray
    from phasemp.cluster import ray_batch

    cli_out, ray_out = tmp_path / "cli", tmp_path / "ray"
    r = _cli_batch("denoise", str(library), str(cli_out), "--jobs", "2", "--iterations", ITERATIONS)
    assert r.returncode != 0 and "1 of 4 takes failed" in r.stderr, r.stdout + r.stderr
    cli_report = json.loads((cli_out / "phasemp-batch.json").read_text())

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        seen: list[float] = []
        report = ray_batch(
            "denoise", library, ray_out, iterations=int(ITERATIONS), progress=seen.append
        )
    finally:
        ray.shutdown()

    assert (report["done"], report["skipped"], report["failed"]) == (3, 0, 1)
    assert seen[-1] == 1.0 and len(seen) == 4
    assert json.loads((ray_out / "phasemp-batch.json").read_text())["results"] == report["results"]
    # The same takes, the same statuses and reasons, the same bytes.
    cli_lines = [_comparable(line) for line in cli_report["results"]]
    ray_lines = [
        _comparable({**line, "output": line["output"].replace(str(ray_out), str(cli_out))})
        for line in report["results"]
    ]
    assert ray_lines == cli_lines
    # Every denoised take says where its result came from (the CMU takes: Butterworth, the network unsure).
    assert {line.get("start") for line in cli_report["results"] if line["status"] == "done"} <= {"network", "classical"}
    assert all("start" in line for line in cli_report["results"] if line["status"] == "done")
    for line in cli_report["results"]:
        if line["status"] == "done":  # the network's share of each denoised answer
            share = line["network_share"]
            assert 0.0 <= share <= 1.0 and (line["start"] == "classical") == (share == 0.0)
    cli_files, ray_files = _files(cli_out), _files(ray_out)
    assert sorted(cli_files) == ["run_01.bvh", "sub/kick_03.bvh", "walk_01.bvh"]
    assert ray_files == cli_files
    # The cleaned take is on the take's own rig, rate and length.
    original = phasemp.load_bvh(library / "walk_01.bvh")
    cleaned = phasemp.load_bvh(ray_out / "walk_01.bvh")
    assert cleaned.skeleton.names == original.skeleton.names
    assert (cleaned.frames, cleaned.fps) == (original.frames, original.fps)
    # And near the clean capture it denoises (a unit slip is metres off).
    scale = phasemp.preset_scale("cmu")
    a = phasemp.load_bvh(library / "walk_01.bvh", scale=scale).global_positions()
    b = phasemp.load_bvh(ray_out / "walk_01.bvh", scale=scale).global_positions()
    assert float(np.linalg.norm(a - b, axis=-1).mean()) < 0.05


def test_ray_batch_refuses_bad_options_before_any_task(library: Path, tmp_path: Path) -> None:
    from phasemp.cluster import ray_batch

    with pytest.raises(phasemp.InputError, match="every"):
        ray_batch("inbetween", library, tmp_path / "out", every=0)
    with pytest.raises(phasemp.InputError, match="outside the input folder"):
        ray_batch("convert", library, library / "out")
    assert not (library / "out").exists(), "nothing is made inside the user's input folder"
