"""Size of the offline playback page of a mesh arm, each mesh embedded once against every copy.

For each robot (panda, kinova): ``rik-pin solve --robot R --samples 10 --no-timing --out``
(seed 0, the command's defaults), then the page ``rik-pin view results.npz --candidates
0 1 2 3 4 --html`` writes (five arm copies; and with the default candidates, the shortest
and longest loops, as ``solve --html`` writes it), built twice from one recorded scene:

- before: every ``set_object`` whole, each copy carrying its own mesh files (the page as it
  was before the blobs were shared; ``RecordingWindow.static_html(share_blobs=False)``);
- after: each mesh file, texture and vertex array once, gzipped (``static_html()``).

Also: the meshes' own bytes (the distinct mesh files, and as often as the copies draw them),
the number of distinct blobs, and the time to build each page (the scene is recorded once).

Example:
    python benchmarks/bench_pages.py

"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import meshcat
from machine import machine

from rik_pin.job import JobResult
from rik_pin.kinematics import Arm
from rik_pin.viz import PlaybackOptions, RecordingWindow, build_scene, playback_entries

ROOT = Path(__file__).resolve().parent.parent
CANDIDATES = (0, 1, 2, 3, 4)


def mesh_bytes(arm: Arm, copies: int) -> tuple[int, int]:
    """Bytes of the arm's distinct visual mesh files, and of the files as the copies draw them."""
    visual = arm.visual_model
    paths = [g.meshPath for g in visual.geometryObjects if g.meshPath] if visual else []
    sizes = {p: Path(p).stat().st_size for p in paths if Path(p).is_file()}
    return sum(sizes.values()), copies * sum(sizes[p] for p in paths if p in sizes)


def solved(robot: str, folder: Path) -> JobResult:
    results = folder / f"{robot}.npz"
    subprocess.run(
        [sys.executable, "-m", "rik_pin", "solve", "--robot", robot, "--samples", "10",
         "--seed", "0", "--no-timing", "--out", str(results)],
        check=True, capture_output=True, text=True,
    )  # fmt: skip
    return JobResult.read(results)


def measure(robot: str, result: JobResult, candidates: list[int] | None) -> dict[str, object]:
    """Both pages of the robot's playback of ``candidates`` (None: shortest and longest)."""
    arm = result.arm_spec().build()
    entries = playback_entries(result.candidates, candidates)
    window = RecordingWindow()
    start = time.perf_counter()
    build_scene(meshcat.Visualizer(window=window), arm, result.loop, entries, PlaybackOptions())
    record_s = time.perf_counter() - start
    pages: dict[str, dict[str, float]] = {}
    for name, share in (("before", False), ("after", True)):
        start = time.perf_counter()
        html = window.static_html(share_blobs=share)
        pages[name] = {"bytes": len(html.encode()), "build_s": time.perf_counter() - start}
    distinct, drawn = mesh_bytes(arm, len(entries))
    before, after = pages["before"]["bytes"], pages["after"]["bytes"]
    print(
        f"{robot:8s} {len(entries)} copies: before {before / 1e6:6.1f} MB, after "
        f"{after / 1e6:5.1f} MB ({after / before:.1%}); distinct mesh files "
        f"{distinct / 1e6:.1f} MB, drawn {drawn / 1e6:.1f} MB; {len(window.blobs)} blobs"
    )
    return {
        "robot": robot,
        "candidates": "shortest and longest" if candidates is None else candidates,
        "copies": len(entries),
        "record_scene_s": record_s,
        "before": pages["before"],
        "after": pages["after"],
        "after_over_before": after / before,
        "distinct_mesh_file_bytes": distinct,
        "drawn_mesh_file_bytes": drawn,
        "distinct_blobs": len(window.blobs),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", nargs="+", default=["panda", "kinova"])
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "pages.json")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        results = {robot: solved(robot, Path(tmp)) for robot in args.robots}
    rows = [
        measure(robot, result, candidates)
        for candidates in (list(CANDIDATES), None)
        for robot, result in results.items()
    ]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"machine": machine(), "pages": rows}, indent=2) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
