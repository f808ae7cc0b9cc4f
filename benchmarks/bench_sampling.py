"""Sampling entry configurations: the batched sampler against one entry at a time.

``batched`` is :func:`rik_pin.sample_entry_configurations` (one draw call per batch, the
native Newton projection, vectorised wrap and limit tests, near-duplicates tested a batch at
a time against k-d trees). ``one at a time`` is the loop it replaced, kept here: a draw, a
wrap, a limit test and a k-d-tree query (rebuilt every 256 insertions, the newest scanned)
per entry, with the same native projection. Both run in the same process from the same seed
and must keep the same configurations (checked and reported). ``full Newton`` is the batched
sampler with ``stall_window=0``: every failing start runs all 60 iterations (the sampler
before starts that stall were given up); how many of its entries the default keeps as well
is reported. The Newton projection alone is timed too, as the floor of either. Writes
``benchmarks/results/sampling.json``.

Example:
    python benchmarks/bench_sampling.py --counts 1000 10000 100000 --old-max 10000
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

import numpy as np
from machine import machine
from scipy.spatial import cKDTree

import rik_pin as rk
from rik_pin._io import write_json_atomic
from rik_pin.solver.sampling import BATCH, SamplingOptions, project

ROOT = Path(__file__).resolve().parent.parent


def one_at_a_time(arm: rk.Arm, x0: np.ndarray, count: int, seed: int) -> np.ndarray:
    """The per-entry loop the batched sampler replaced (same draws, same projection)."""
    options, rng = SamplingOptions(), np.random.default_rng(seed)
    kept: list[np.ndarray] = []
    tree, in_tree, attempts = None, 0, 0
    max_attempts = max(count * options.max_attempts_factor, 50)
    while len(kept) < count and attempts < max_attempts:
        size = min(max(count - len(kept), 8), max_attempts - attempts, BATCH)
        starts = np.array([arm.random_configuration(rng) for _ in range(size)])
        projected, converged = project(arm, starts, x0, options)
        for q, ok in zip(projected, converged, strict=True):
            if len(kept) == count:
                break
            attempts += 1
            q = arm.wrap(q) if ok else q
            if not ok or not arm.limits.contains(q):
                continue
            if tree is not None and tree.query(q)[0] < options.min_distance:
                continue
            recent = kept[in_tree:]
            if (
                recent
                and np.min(np.linalg.norm(np.asarray(recent) - q, axis=1)) < options.min_distance
            ):
                continue
            kept.append(q)
            if len(kept) - in_tree >= 256:
                tree, in_tree = cKDTree(np.asarray(kept)), len(kept)
    return np.array(kept)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--counts", type=int, nargs="+", default=[1000, 10000, 100000])
    parser.add_argument(
        "--old-max", type=int, default=10000, help="largest count run one at a time"
    )
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    arm = rk.load_robot("pend5")
    x0 = rk.line(start=[3.5, 0.1], delta=[0.0, 1.0]).start  # the main job's loop start
    rk.sample_entry_configurations(arm, x0, 100, np.random.default_rng(1))  # warm up
    rows: list[dict[str, Any]] = []
    for count in args.counts:
        start = time.perf_counter()
        entries = rk.sample_entry_configurations(arm, x0, count, np.random.default_rng(args.seed))
        batched = time.perf_counter() - start
        starts = arm.random_configurations(np.random.default_rng(args.seed), entries.attempts)
        start = time.perf_counter()
        project(arm, starts, x0, SamplingOptions())
        newton = time.perf_counter() - start
        full_options = SamplingOptions(stall_window=0)
        start = time.perf_counter()
        full = rk.sample_entry_configurations(
            arm, x0, count, np.random.default_rng(args.seed), full_options
        )
        full_s = time.perf_counter() - start
        shared = len(
            {q.tobytes() for q in full.configurations}
            & {q.tobytes() for q in entries.configurations}
        )
        row: dict[str, Any] = {
            "count": count, "attempts": entries.attempts, "failed": entries.failed,
            "duplicates": entries.duplicates, "batched_s": batched, "newton_s": newton,
            "full_newton_s": full_s, "full_newton_attempts": full.attempts,
            "shared_with_full_newton": shared, "full_over_batched": full_s / batched,
        }  # fmt: skip
        line = (
            f"{count:>7} entries ({entries.attempts} starts, {entries.failed} failed, "
            f"{entries.duplicates} near-duplicates): batched {batched:.3f} s "
            f"(Newton projection alone {newton:.3f} s); full Newton {full_s:.3f} s "
            f"({full_s / batched:.2f}x, {full.attempts} starts, {shared} entries in common)"
        )
        if count <= args.old_max:
            start = time.perf_counter()
            old = one_at_a_time(arm, x0, count, args.seed)
            row["one_at_a_time_s"] = time.perf_counter() - start
            row["same_configurations"] = bool(np.array_equal(old, entries.configurations))
            row["ratio"] = row["one_at_a_time_s"] / batched
            line += (
                f", one at a time {row['one_at_a_time_s']:.3f} s: {row['ratio']:.1f}x, "
                f"same configurations: {row['same_configurations']}"
            )
        print(line)
        rows.append(row)
    out = ROOT / "benchmarks" / "results" / "sampling.json"
    write_json_atomic(out, {"machine": machine(), "arm": "pend5", "x0": x0.tolist(), "rows": rows})
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
