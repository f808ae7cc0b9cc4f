"""Drawing distinct entry configurations: the k-d tree against the pairwise scan it replaced.

Both variants run in the same process on the same projected configurations, so the ratio
holds on a noisy machine. Writes benchmarks/results/sampling.json.

Example:
    python benchmarks/bench_sampling.py --counts 1000 4000
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from machine import machine

import rik_pin as rk
from rik_pin._io import write_json_atomic
from rik_pin.solver.sampling import _Distinct

ROOT = Path(__file__).resolve().parent.parent


def pairwise(arm: rk.Arm, candidates: np.ndarray, min_distance: float) -> int:
    """How many are kept when each is compared with every kept one (the old rule)."""
    kept: list[np.ndarray] = []
    for q in candidates:
        if not any(arm.distance(q, other) < min_distance for other in kept):
            kept.append(q)
    return len(kept)


def tree(arm: rk.Arm, candidates: np.ndarray, min_distance: float) -> int:
    """How many are kept by :class:`_Distinct` (k-d tree and a scan of the newest)."""
    distinct = _Distinct(arm, min_distance)
    for q in candidates:
        if not distinct.near(q):
            distinct.add(q)
    return len(distinct.kept)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--counts", type=int, nargs="+", default=[1000, 4000])
    args = parser.parse_args()
    arm = rk.load_robot("pend5")
    loop = rk.line([3.5, 0.1], [0.0, 1.0])
    min_distance = rk.solver.SamplingOptions().min_distance
    rows = []
    for count in args.counts:
        entries = rk.sample_entry_configurations(arm, loop.start, count, np.random.default_rng(0))
        candidates = entries.configurations
        times = {}
        for name, rule in (("pairwise", pairwise), ("kd_tree", tree)):
            begin = time.perf_counter()
            kept = rule(arm, candidates, min_distance)
            times[name] = time.perf_counter() - begin
            assert kept == len(candidates)  # they were distinct already: both keep all
        begin = time.perf_counter()
        rk.sample_entry_configurations(arm, loop.start, count, np.random.default_rng(0))
        row = {
            "count": count,
            "pairwise_s": times["pairwise"],
            "kd_tree_s": times["kd_tree"],
            "ratio": times["pairwise"] / times["kd_tree"],
            "sampling_total_s": time.perf_counter() - begin,
        }
        rows.append(row)
        print(
            f"{count:>6} entries: pairwise {row['pairwise_s']:.3f} s, k-d tree "
            f"{row['kd_tree_s']:.3f} s ({row['ratio']:.0f}x); whole sampling "
            f"{row['sampling_total_s']:.2f} s"
        )
    out = ROOT / "benchmarks" / "results" / "sampling.json"
    write_json_atomic(out, {"machine": machine(), "robot": "pend5", "rows": rows})
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
