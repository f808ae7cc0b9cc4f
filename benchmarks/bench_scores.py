"""Scores per second for batches of configurations, every variant of N entries, the study.

For pend5 (xy) and arm22 (xyz):

* batches of 10^3, 10^4 and 10^5 random configurations are scored: the Jacobians from
  Pinocchio, one batched SVD, then e4 alone and all five scores (numpy), and the native
  scores;
* the variants of entries on the self-motion manifold of x(0): ``q0`` and ``0+m`` of 10^5
  entries, ``band`` of 10^4, by the old per-variant path (:func:`rik_pin.reference.
  entry_scores` with the library's native scores: batched Newton for q_m, the band's
  half-way starts interpolated in Python, one scoring call per set of nodes) and by the
  single native call (:func:`rik_pin.entry_scores`), interleaved in the same run on the
  default threads (one per core), best of ``--repeats`` of wall and of process CPU time,
  with their ratios and the issue's targets (q0 and 0+m of 10^5 at most 30 ms, band of
  10^4 at most 60 ms, wall). The 10^5 entries are 10^4 sampled ones repeated ten times
  (each entry is computed on its own, so the time is that of 10^5 distinct ones).

With ``--study`` it also times ``python scripts/study.py --all`` into a scratch folder.

Example:
    python benchmarks/bench_scores.py
    python benchmarks/bench_scores.py --study --study-out docs/study

"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from machine import machine

import rik_pin as rk
from rik_pin import reference
from rik_pin._io import write_json_atomic
from rik_pin.scores import directional_score, jacobian_svd, score_matrix, scores_at

ROOT = Path(__file__).resolve().parent.parent


def time_batch(arm: rk.Arm, loop: rk.XLoop, size: int, repeats: int) -> dict:
    """Best-of-``repeats`` times [s] for ``size`` random configurations.

    Jacobians alone; e4 with Jacobians through LAPACK's SVD and through the Gram matrix
    J J^T (``jacobian_svd(..., method="gram")``); all five scores with Jacobians (SVD).
    """
    configurations = np.random.default_rng(0).uniform(-np.pi, np.pi, (size, arm.nq))
    direction = loop.directions[0]
    names = ("jacobians_s", "e4_svd_s", "e4_gram_s", "all_scores_s")
    best = dict.fromkeys(names, np.inf)
    for _ in range(repeats):
        start = time.perf_counter()
        J = arm.jacobian_batch(configurations)
        jacobians = time.perf_counter() - start
        svd = jacobian_svd(J)
        directional_score(svd, direction)
        e4_svd = time.perf_counter() - start
        score_matrix(svd, loop)
        total = time.perf_counter() - start
        middle = time.perf_counter()
        directional_score(jacobian_svd(J, method="gram"), direction)
        e4_gram = jacobians + time.perf_counter() - middle
        for name, value in zip(names, (jacobians, e4_svd, e4_gram, total), strict=True):
            best[name] = min(best[name], value)
    native = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        rk.scores.scores_at(arm, loop, configurations)
        native = min(native, time.perf_counter() - start)
    best["native_all_scores_s"] = native
    best["ratio_python_over_native"] = best["all_scores_s"] / native
    best["e4_per_second"] = size / min(best["e4_svd_s"], best["e4_gram_s"], native)
    return best


#: The issue's targets [s]: (variant, entries) -> at most this wall time.
TARGETS = {("q0", 10**5): 0.030, ("0m", 10**5): 0.030, ("band", 10**4): 0.060}


def _timed(call) -> tuple[float, float]:
    """Wall and process CPU seconds of one call."""
    wall, cpu = time.perf_counter(), time.process_time()
    call()
    return time.perf_counter() - wall, time.process_time() - cpu


def time_variants(arm: rk.Arm, loop: rk.XLoop, repeats: int) -> dict:
    """Old per-variant path against the single native call, every variant, interleaved.

    Returns one record per (variant, entries): best wall and CPU seconds of each path,
    old / new ratios, the target and whether the new path meets it; and the scores at q0
    and at a given q_m of 10^5 entries (no Newton run), the two SVD-score passes of 0+m.
    """
    sampled = rk.sample_entry_configurations(arm, loop.start, 10**4, np.random.default_rng(1))
    entries = {10**4: sampled.configurations, 10**5: np.tile(sampled.configurations, (10, 1))}
    rk.entry_scores(arm, loop, entries[10**4][:10], rk.Variant.BAND)  # warm-up
    out: dict = {}
    for variant, size in (("q0", 10**5), ("0m", 10**5), ("band", 10**4), ("band", 10**5)):
        Q = entries[size]
        new_wall = new_cpu = old_wall = old_cpu = np.inf
        for _ in range(repeats):
            wall, cpu = _timed(lambda Q=Q, v=variant: rk.entry_scores(arm, loop, Q, v))
            new_wall, new_cpu = min(new_wall, wall), min(new_cpu, cpu)
            wall, cpu = _timed(
                lambda Q=Q, v=variant: reference.entry_scores(arm, loop, Q, v, scores=scores_at)
            )
            old_wall, old_cpu = min(old_wall, wall), min(old_cpu, cpu)
        target = TARGETS.get((variant, size))
        out[f"{variant} {size}"] = {
            "old_wall_s": old_wall,
            "new_wall_s": new_wall,
            "old_cpu_s": old_cpu,
            "new_cpu_s": new_cpu,
            "ratio_wall": old_wall / new_wall,
            "ratio_cpu": old_cpu / new_cpu,
            "target_s": target,
            "meets_target": None if target is None else bool(new_wall <= target),
        }
    Q = entries[10**5]
    q_m = rk.entry_scores(arm, loop, Q, rk.Variant.ZERO_M).q_m
    given = np.inf
    for _ in range(repeats):
        wall, _cpu = _timed(lambda: rk.entry_scores(arm, loop, Q, rk.Variant.ZERO_M, q_m=q_m))
        given = min(given, wall)
    out["0m 100000 q_m given"] = {"new_wall_s": given}
    return out


def main(argv: list[str] | None = None) -> None:
    """Run the benchmark, print a table and write ``benchmarks/results/scores.json``."""
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--study", action="store_true", help="also time scripts/study.py --all")
    parser.add_argument(
        "--study-out",
        type=Path,
        default=None,
        help="keep the study's outputs in this folder (default: a scratch folder)",
    )
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "scores.json")
    args = parser.parse_args(argv)
    arms = {
        "pend5": (rk.load_robot("pend5"), rk.line([3.5, 0.1], [0.0, 1.0])),
        "arm22": (
            rk.load_robot("arm22"),
            rk.line([1.0, 0.0, 0.5], [0.5] * 3),
        ),
    }
    results: dict = {"batches": {}, "variants": {}, "load_before": os.getloadavg()}
    header = f"{'arm':<6} {'batch':>7} {'Jacobians s':>12} {'e4 svd s':>9} {'e4 gram s':>10}"
    print(header + f" {'all 5 s':>8} {'native s':>9} {'ratio':>6}")
    for name, (arm, loop) in arms.items():
        for size in (10**3, 10**4, 10**5):
            row = time_batch(arm, loop, size, args.repeats)
            results["batches"][f"{name} {size}"] = row
            print(
                f"{name:<6} {size:>7} {row['jacobians_s']:>12.4f} {row['e4_svd_s']:>9.4f} "
                f"{row['e4_gram_s']:>10.4f} {row['all_scores_s']:>8.4f} "
                f"{row['native_all_scores_s']:>9.4f} {row['ratio_python_over_native']:>6.1f}"
            )
    print(
        "\nvariants: old per-variant path against the single native call "
        f"(best of {args.repeats}, {rk.solver.native.default_threads(10**6)} threads) [ms]"
    )
    print(
        f"{'arm':<6} {'variant':<14} {'old wall':>9} {'new wall':>9} {'ratio':>6} "
        f"{'old cpu':>9} {'new cpu':>9} {'ratio':>6} {'target':>7}"
    )
    for name, (arm, loop) in arms.items():
        rows = time_variants(arm, loop, args.repeats)
        results["variants"][name] = rows
        for key, row in rows.items():
            if "old_wall_s" not in row:
                print(f"{name:<6} {key:<14} {'':>9} {1e3 * row['new_wall_s']:>9.1f}")
                continue
            target = row["target_s"]
            verdict = ""
            if target is not None:
                verdict = f"{1e3 * target:.0f} " + ("ok" if row["meets_target"] else "MISSED")
            print(
                f"{name:<6} {key:<14} {1e3 * row['old_wall_s']:>9.1f} "
                f"{1e3 * row['new_wall_s']:>9.1f} {row['ratio_wall']:>6.2f} "
                f"{1e3 * row['old_cpu_s']:>9.1f} {1e3 * row['new_cpu_s']:>9.1f} "
                f"{row['ratio_cpu']:>6.2f} {verdict:>7}"
            )
    results["load_after"] = os.getloadavg()
    if args.study:
        with tempfile.TemporaryDirectory() as scratch:
            target = args.study_out or Path(scratch)
            shutil.rmtree(target / "units", ignore_errors=True)  # time a full run, not a resume
            start = time.perf_counter()
            script = str(ROOT / "scripts/study.py")
            subprocess.run(
                [sys.executable, script, "--all", "--out", str(target), "--quiet"], check=True
            )
            results["study_all_seconds"] = time.perf_counter() - start
        print(f"study.py --all: {results['study_all_seconds']:.1f} s")
    results["machine"] = machine()
    write_json_atomic(args.out, results)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
