"""Scores per second for batches of configurations, and the time of the full study.

For pend5 (xy) and arm22 (xyz), batches of 10^3, 10^4 and 10^5 random configurations are
scored: the Jacobians from Pinocchio, one batched SVD, then e4 alone and all five scores.
With ``--study`` it also times ``python scripts/study.py --all`` into a scratch folder.

Example:
    python benchmarks/bench_scores.py
    python benchmarks/bench_scores.py --study --study-out docs/study

"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from machine import machine

import rik_pin as rk
from rik_pin._io import write_json_atomic
from rik_pin.scores import directional_score, jacobian_svd, score_matrix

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
    if size == 10**4:  # the band variant: scores at q0, q_m and two more band nodes
        entries = rk.sample_entry_configurations(
            arm, loop.start, size, np.random.default_rng(1)
        ).configurations
        start = time.perf_counter()
        rk.entry_scores(arm, loop, entries, rk.Variant.BAND)
        best["band_variant_native_s"] = time.perf_counter() - start
    return best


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
    results: dict = {"batches": {}}
    header = f"{'arm':<6} {'batch':>7} {'Jacobians s':>12} {'e4 svd s':>9} {'e4 gram s':>10}"
    print(header + f" {'all 5 s':>8} {'native s':>9} {'ratio':>6} {'band native s':>14}")
    for name, (arm, loop) in arms.items():
        for size in (10**3, 10**4, 10**5):
            row = time_batch(arm, loop, size, args.repeats)
            results["batches"][f"{name} {size}"] = row
            band = f"{row['band_variant_native_s']:.3f}" if "band_variant_native_s" in row else ""
            print(
                f"{name:<6} {size:>7} {row['jacobians_s']:>12.4f} {row['e4_svd_s']:>9.4f} "
                f"{row['e4_gram_s']:>10.4f} {row['all_scores_s']:>8.4f} "
                f"{row['native_all_scores_s']:>9.4f} {row['ratio_python_over_native']:>6.1f} "
                f"{band:>14}"
            )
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
