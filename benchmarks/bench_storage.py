"""Time the binary results container (.npz) against the JSON results file of earlier versions.

The main job's pend5 line ((3.5, 0.1) to (3.5, 1.1) and back) is solved from ``--entries``
sampled entry configurations (seed 0, default band options, ``solve_all`` on every core;
best of ``--repeats``); those real loops are then tiled (repeated in order) to N = 10^3,
10^4 and 10^5 candidates, since solving 10^5 loops here would dominate the run. For each N:

- write: ``pack_loops`` + ``write_npz_atomic`` against the schema-1 JSON layout (one
  ``QLoop.to_dict`` record per loop, ``write_json_atomic``, as rik_pin wrote it before the
  ``.npz``);
- read: ``read_npz`` + ``unpack_loops`` against ``rik_pin.job.legacy.read_legacy``, the
  reader of that layout (each read is checked to give back the loops written);
- file sizes, the peak memory the .npz write and read allocate (tracemalloc, in a separate
  untimed pass), and the write time over the time ``solve_all`` takes for N loops (its
  measured time per loop times N).

JSON is skipped at an N whose estimated write time (from the previous N, scaled by N)
exceeds ``--json-limit`` seconds; the output says so. Times are the best of ``--repeats``
(JSON: one run at N >= 10^4).

Example:
    python benchmarks/bench_storage.py --entries 500

"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import math  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
import tracemalloc  # noqa: E402
from collections.abc import Callable  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402
from machine import machine  # noqa: E402

import rik_pin as rk  # noqa: E402
from rik_pin._io import read_npz, write_json_atomic, write_npz_atomic  # noqa: E402
from rik_pin.job.legacy import LEGACY_SCHEMA_VERSION, read_legacy  # noqa: E402
from rik_pin.solver import QLoop, pack_loops, unpack_loops  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SIZES = (10**3, 10**4, 10**5)


@dataclass(frozen=True)
class Loops:
    """Solved loops and what they were solved for (the records either file holds)."""

    robot: dict[str, Any]
    loop: dict[str, Any]
    options: dict[str, Any]
    candidates: tuple[QLoop, ...]
    seed: int


def best_time(action: Callable[[], Any], repeats: int) -> tuple[float, Any]:
    """Best wall time of ``repeats`` calls [s], and the last call's result."""
    best, result = math.inf, None
    for _ in range(repeats):
        start = time.perf_counter()
        result = action()
        best = min(best, time.perf_counter() - start)
    return best, result


def peak_mb(action: Callable[[], Any]) -> float:
    """Peak memory ``action`` allocates while it runs [MB] (tracemalloc; numpy included)."""
    tracemalloc.start()
    try:
        action()
        return tracemalloc.get_traced_memory()[1] / 1e6
    finally:
        tracemalloc.stop()


def solve_loops(entries: int, repeats: int) -> tuple[Loops, float]:
    """The main job's loops from ``entries`` entries, and ``solve_all``'s time per loop [s]."""
    arm = rk.load_robot("pend5")
    loop = rk.line(start=[3.5, 0.1], delta=[0.0, 1.0])
    options = rk.BandOptions()
    configurations = rk.sample_entry_configurations(
        arm, loop.start, entries, np.random.default_rng(0)
    ).configurations
    seconds, loops = best_time(lambda: rk.solve_all(arm, loop, configurations, options), repeats)
    run = Loops(arm.describe(), loop.describe(), options.to_dict(), tuple(loops), seed=0)
    return run, seconds / len(loops)


def tiled(run: Loops, count: int) -> Loops:
    """``run`` with its candidates repeated in order up to ``count``."""
    reps = -(-count // len(run.candidates))
    return Loops(run.robot, run.loop, run.options, (run.candidates * reps)[:count], run.seed)


def write_npz(run: Loops, path: Path) -> Path:
    """The run as the binary container: its loops packed, the rest as the summary."""
    summary = {"robot": run.robot, "loop": run.loop, "options": run.options, "seed": run.seed}
    return write_npz_atomic(path, pack_loops(run.candidates), summary)


def read_npz_loops(path: Path) -> tuple[QLoop, ...]:
    """The loops of a file written by :func:`write_npz`."""
    return unpack_loops(read_npz(path)[1])


def write_json(run: Loops, path: Path) -> Path:
    """The run in the JSON layout of earlier versions (schema 1), key by key."""
    record = {
        "schema_version": LEGACY_SCHEMA_VERSION,
        "robot": run.robot,
        "loop": run.loop,
        "options": run.options,
        "seed": run.seed,
        "candidates": [c.to_dict() for c in run.candidates],
    }
    return write_json_atomic(path, record)


def measure(
    run: Loops, folder: Path, repeats: int, per_loop: float, json_estimate: float, limit: float
) -> dict[str, Any]:
    """Write and read ``run`` both ways; times [s], sizes [MB], peaks [MB], ratios."""
    count = len(run.candidates)
    solve_s = per_loop * count
    npz_path, json_path = folder / f"run{count}.npz", folder / f"run{count}.json"
    write_s, _ = best_time(lambda: write_npz(run, npz_path), repeats)
    read_s, back = best_time(lambda: read_npz_loops(npz_path), repeats)
    if back != run.candidates:
        raise AssertionError(f"the .npz of {count} loops did not read back equal")
    row: dict[str, Any] = {
        "candidates": count,
        "solve_all_s_estimated": solve_s,
        "npz_write_s": write_s,
        "npz_read_s": read_s,
        "npz_mb": npz_path.stat().st_size / 1e6,
        "npz_write_peak_mb": peak_mb(lambda: write_npz(run, npz_path)),
        "npz_read_peak_mb": peak_mb(lambda: read_npz_loops(npz_path)),
        "npz_write_over_solve": write_s / solve_s,
    }
    npz_path.unlink()
    if json_estimate > limit:
        row["json_skipped"] = (
            f"estimated JSON write {json_estimate:.0f} s > {limit:.0f} s (scaled from the "
            "previous size)"
        )
        return row
    json_repeats = repeats if count < 10**4 else 1
    json_write_s, _ = best_time(lambda: write_json(run, json_path), json_repeats)
    json_read_s, back_run = best_time(lambda: read_legacy(json_path), json_repeats)
    if back_run.candidates != run.candidates:
        raise AssertionError(f"the JSON of {count} loops did not read back equal")
    row.update(
        json_write_s=json_write_s,
        json_read_s=json_read_s,
        json_mb=json_path.stat().st_size / 1e6,
        json_write_over_solve=json_write_s / solve_s,
        json_over_npz_write=json_write_s / write_s,
        json_over_npz_read=json_read_s / read_s,
    )
    json_path.unlink()
    return row


def _cell(row: dict[str, Any], key: str, spec: str) -> str:
    return format(row[key], spec) if key in row else "skipped"


def main(argv: list[str] | None = None) -> None:
    """Run every size, print a table and write ``benchmarks/results/storage.json``."""
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--entries", type=int, default=500, help="real loops solved, then tiled")
    parser.add_argument("--repeats", type=int, default=3, help="timed repeats (best kept)")
    parser.add_argument(
        "--json-limit", type=float, default=60.0, help="skip JSON above this estimate [s]"
    )
    parser.add_argument("--dir", type=Path, default=None, help="folder for the files (a temp)")
    parser.add_argument(
        "--out", type=Path, default=ROOT / "benchmarks" / "results" / "storage.json"
    )
    args = parser.parse_args(argv)
    run, per_loop = solve_loops(args.entries, args.repeats)
    nodes = [c.node_count for c in run.candidates]
    print(
        f"solved {len(run.candidates)} real main-job loops (pend5) with solve_all: "
        f"{per_loop * 1e3:.3f} ms per loop, median {np.median(nodes):.0f} nodes; "
        f"every N below tiles these {len(run.candidates)} loops"
    )
    print(
        f"{'N':>7} {'solve s':>8} {'npz w s':>8} {'npz r s':>8} {'npz MB':>7} "
        f"{'w peak MB':>9} {'r peak MB':>9} {'w/solve':>7} "
        f"{'json w s':>9} {'json r s':>9} {'json MB':>8} {'w/solve':>8}"
    )
    rows = []
    json_estimate = 0.0
    with tempfile.TemporaryDirectory(dir=args.dir) as folder:
        for count in SIZES:
            row = measure(
                tiled(run, count), Path(folder), args.repeats, per_loop, json_estimate,
                args.json_limit,
            )  # fmt: skip
            rows.append(row)
            if "json_write_s" in row:
                json_estimate = row["json_write_s"] * 10  # the next size is 10 x larger
            print(
                f"{count:>7} {row['solve_all_s_estimated']:>8.2f} {row['npz_write_s']:>8.3f} "
                f"{row['npz_read_s']:>8.3f} {row['npz_mb']:>7.1f} "
                f"{row['npz_write_peak_mb']:>9.1f} {row['npz_read_peak_mb']:>9.1f} "
                f"{row['npz_write_over_solve']:>7.2f} {_cell(row, 'json_write_s', '>9.2f')} "
                f"{_cell(row, 'json_read_s', '>9.2f')} {_cell(row, 'json_mb', '>8.1f')} "
                f"{_cell(row, 'json_write_over_solve', '>8.1f')}"
            )
            if "json_skipped" in row:
                print(f"        JSON skipped at N = {count}: {row['json_skipped']}")
    write_json_atomic(
        args.out,
        {
            "benchmark": "bench_storage",
            "case": "pend5 main job line (3.5, 0.1) +1 y, default band options",
            "real_loops": len(run.candidates),
            "tiled": "each N repeats the real loops in order",
            "solve_all_ms_per_loop": per_loop * 1e3,
            "median_nodes": float(np.median(nodes)),
            "machine": machine(),
            "sizes": rows,
        },
    )
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
