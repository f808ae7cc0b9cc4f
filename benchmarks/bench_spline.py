"""The periodic spline refinement, Python reference against the native core, and the main job.

Per arm (pend5's out-and-back line, the ur5 and panda tool squares of the timing tests): the
median per-loop time of ``rik_pin.reference.smooth_loop_reference`` (scipy spline, numpy
grid, Pinocchio's Python FK and the Python Newton batch per round) and of ``smooth_loop`` (the
whole refinement in C++), run interleaved, and whether their nodes are identical. Then the
main job (``python scripts/solve.py --urdf urdf/pend5.urdf``: 100 entries, timed) in fresh
processes, with the native refinement and with the Python reference put in its place (the
timing's ``smooth_loops`` replaced, loop by loop), interleaved, ``--repeats`` each. Results go
to ``benchmarks/results/spline.json``.

Example:
    python benchmarks/bench_spline.py --repeats 5
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from machine import machine

ROOT = Path(__file__).resolve().parents[1]

JOB = """
import sys
import time

if sys.argv[1] == "python":  # every candidate refined by the Python reference instead
    import rik_pin.timing.cycle as cycle
    from rik_pin.errors import SplineTrackingError
    from rik_pin.reference import smooth_loop_reference

    def reference_loops(arm, loop, qloops, options, *rest, **named):
        out = []
        for qloop in qloops:
            start = time.perf_counter()
            try:
                item = smooth_loop_reference(arm, loop, qloop, options)
            except SplineTrackingError as exc:
                item = exc
            out.append((item, time.perf_counter() - start))
        return out

    cycle.smooth_loops = reference_loops
from rik_pin.cli.main import main

sys.exit(main(["solve", "--urdf", "urdf/pend5.urdf", "--out", sys.argv[2]]))
"""


def cases():
    import rik_pin as rk

    pend5 = rk.load_robot("pend5")
    loop = rk.line(start=[3.5, 0.1], delta=[0.0, 1.0])
    entries = rk.sample_entry_configurations(pend5, loop.start, 4, np.random.default_rng(0))
    yield "pend5", pend5, loop, rk.solve(pend5, loop, entries.configurations[0])
    for name in ("ur5", "panda"):
        arm = rk.load_robot(name)
        ready = rk.start_posture(arm)
        loop = rk.tool_loop(arm, "rectangle", ready, width=0.1, height=0.1)
        yield name, arm, loop, rk.solve(arm, loop, ready)


def per_loop(repeats: int) -> dict[str, dict[str, object]]:
    from rik_pin.reference import smooth_loop_reference
    from rik_pin.timing.spline import smooth_loop

    out: dict[str, dict[str, object]] = {}
    for name, arm, loop, qloop in cases():
        python, native = smooth_loop_reference(arm, loop, qloop), smooth_loop(arm, loop, qloop)
        times: dict[str, list[float]] = {"python": [], "native": []}
        for _ in range(repeats):
            for label, function in (("python", smooth_loop_reference), ("native", smooth_loop)):
                start = time.perf_counter()
                function(arm, loop, qloop)
                times[label].append(time.perf_counter() - start)
        py, nat = statistics.median(times["python"]), statistics.median(times["native"])
        out[name] = {
            "python_ms": 1e3 * py,
            "native_ms": 1e3 * nat,
            "speedup": py / nat,
            "nodes": len(native.spline.s),
            "inserted": native.inserted,
            "identical_nodes": bool(np.array_equal(native.spline.s, python.spline.s)),
            "max_q_difference": float(np.max(np.abs(native.q - python.q))),
        }
        print(f"{name}: python {1e3 * py:.3f} ms, native {1e3 * nat:.3f} ms per loop", flush=True)
    return out


def job(mode: str, path: Path) -> float:
    start = time.perf_counter()
    run = subprocess.run(
        [sys.executable, "-c", JOB, mode, str(path)], cwd=ROOT, capture_output=True, text=True
    )
    wall = time.perf_counter() - start
    if run.returncode != 0:
        raise SystemExit(f"main job ({mode}) failed:\n{run.stderr[-2000:]}")
    return wall


def main_job(repeats: int) -> dict[str, object]:
    from rik_pin.job.result import JobResult

    walls: dict[str, list[float]] = {"python": [], "native": []}
    with __import__("tempfile").TemporaryDirectory() as tmp:
        files = {mode: Path(tmp) / f"{mode}.npz" for mode in walls}
        for _ in range(repeats):
            for mode in walls:
                walls[mode].append(job(mode, files[mode]))
        results = {mode: JobResult.read(files[mode]) for mode in walls}
    agreement = _agreement(results["python"], results["native"])
    out = {mode: {"best_s": min(w), "median_s": statistics.median(w)} for mode, w in walls.items()}
    print(f"main job: {out}, {agreement}", flush=True)
    return {**out, **agreement}


def _agreement(a, b) -> dict[str, object]:
    """Largest relative difference of the candidates' cycle time T and loop length L."""
    ta, tb = np.asarray(a.cycle_times, dtype=float), np.asarray(b.cycle_times, dtype=float)
    la = np.array([c.length_rad for c in a.candidates], dtype=float)
    lb = np.array([c.length_rad for c in b.candidates], dtype=float)
    finite = np.isfinite(ta) & np.isfinite(tb)
    ok = np.isfinite(la) & np.isfinite(lb)
    return {
        "timed": int(finite.sum()),
        "same_untimed": bool(np.array_equal(np.isfinite(ta), np.isfinite(tb))),
        "same_messages": a.timing_messages == b.timing_messages,
        "T_max_rel_difference": float(np.max(np.abs(ta[finite] - tb[finite]) / np.abs(ta[finite]))),
        "L_max_rel_difference": float(np.max(np.abs(la[ok] - lb[ok]) / np.abs(la[ok]))),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="main-job runs per variant")
    parser.add_argument("--loop-repeats", type=int, default=51, help="timed runs per loop")
    args = parser.parse_args()
    result = {
        "machine": machine(),
        "per_loop": per_loop(args.loop_repeats),
        "main_job": main_job(args.repeats),
    }
    path = ROOT / "benchmarks" / "results" / "spline.json"
    path.write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
