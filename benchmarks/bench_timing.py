"""Time the timing of one candidate: its periodic spline and the native time-optimal cycle.

Cases: the main job's pend5 line ((3.5, 0.1) to (3.5, 1.1) and back), pend3's Task 1 line
(R = 0.5), ur5 (xyz) a 10 cm square and panda (pose, fingers locked) a 10 cm square in the
tool frame at the ready posture, kinova (continuous joints) the same square. Each case solves
the loop from ``--entries`` sampled entry configurations (seed 0) at a 1e-3 m tolerance, then
times every converged loop in both cycle modes on one core (best of ``--repeats``), split into
the spline with its refinement and the native TOPP-RA with its limit check, and reports the
medians, the 90th percentile, the inserted nodes, the grid size and the cycle times. First
(alone with ``--compare-only``) the native TOPP-RA against toppra, the tests' oracle
(``rik_pin.reference.timing``; needs the test extra), on the same splines.

Example:
    python benchmarks/bench_timing.py --entries 20

"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from machine import machine  # noqa: E402

import rik_pin as rk  # noqa: E402
from rik_pin._io import write_json_atomic  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def _square(arm: rk.Arm) -> rk.XLoop:
    return rk.tool_loop(arm, "rectangle", rk.start_posture(arm), width=0.1, height=0.1)


def cases() -> list[tuple[str, rk.ArmSpec, object]]:
    """(name, arm, loop builder) of every benchmark case."""
    return [
        (
            "pend5 main job line",
            rk.ArmSpec(robot="pend5"),
            lambda arm: rk.line([3.5, 0.1], [0.0, 1.0]),
        ),
        (
            "pend3 Task 1 R=0.5",
            rk.ArmSpec(robot="pend3"),
            lambda arm: rk.line([2.0, 0.1], [0, 0.5]),
        ),
        ("ur5 10 cm square (xyz)", rk.ArmSpec(robot="ur5"), _square),
        (
            "panda 10 cm square (pose)",
            rk.ArmSpec(robot="panda", task_map=rk.TaskMapKind.POSE),
            _square,
        ),
        ("kinova 10 cm square (xyz)", rk.ArmSpec(robot="kinova"), _square),
    ]


def run_case(arm: rk.Arm, loop: rk.XLoop, entries: int, repeats: int) -> dict[str, object]:
    """Median times [ms] of timing one converged loop, per mode, and what was timed."""
    rng = np.random.default_rng(0)
    configurations = rk.sample_entry_configurations(arm, loop.start, entries, rng).configurations
    loops = [q for q in rk.solve_all(arm, loop, configurations) if q.converged]
    out: dict[str, object] = {"loops": len(loops)}
    for mode in rk.CycleMode:
        options = rk.TimingOptions(mode=mode)
        rk.time_loop(arm, loop, loops[0], options)  # warm-up
        spline, timing, total, inserted, grid, durations = [], [], [], [], [], []
        for qloop in loops:
            best = None
            for _ in range(repeats):
                timed = rk.time_loop(arm, loop, qloop, options)
                seconds = timed.spline_seconds + timed.timing_seconds
                if best is None or seconds < best.spline_seconds + best.timing_seconds:
                    best = timed
            assert best is not None
            spline.append(best.spline_seconds * 1e3)
            timing.append(best.timing_seconds * 1e3)
            total.append((best.spline_seconds + best.timing_seconds) * 1e3)
            inserted.append(best.smooth.inserted)
            grid.append(len(best.timed.grid))
            durations.append(best.duration)
        out[mode.value] = {
            "median_ms": float(np.median(total)),
            "p90_ms": float(np.percentile(total, 90)),
            "spline_median_ms": float(np.median(spline)),
            "toppra_median_ms": float(np.median(timing)),
            "median_inserted_nodes": float(np.median(inserted)),
            "median_nodes": float(np.median([q.node_count for q in loops])),
            "median_grid_points": float(np.median(grid)),
            "cycle_time_min_s": float(np.min(durations)),
            "cycle_time_max_s": float(np.max(durations)),
        }
    return out


def compare_native(
    arm: rk.Arm, loop: rk.XLoop, entries: int, repeats: int, mode: rk.CycleMode = rk.CycleMode.STOP
) -> dict[str, object]:
    """Native TOPP-RA against toppra on the same splines (one cycle mode), interleaved."""
    import time

    from rik_pin.reference.timing import time_path_toppra
    from rik_pin.timing.topp import time_path_native

    rng = np.random.default_rng(0)
    configurations = rk.sample_entry_configurations(arm, loop.start, entries, rng).configurations
    loops = [q for q in rk.solve_all(arm, loop, configurations) if q.converged]
    splines = [rk.timing.smooth_loop(arm, loop, q).spline for q in loops]
    options = rk.TimingOptions(mode=mode)
    limits = rk.TimingLimits.for_arm(arm, options)
    time_path_native(splines[0], limits, options), time_path_toppra(splines[0], limits, options)
    native, toppra, agreement, binds = [], [], [], []
    for spline in splines:
        best = [np.inf, np.inf]
        for _ in range(repeats):
            for k, f in enumerate((time_path_native, time_path_toppra)):
                start = time.perf_counter()
                path = f(spline, limits, options)
                best[k] = min(best[k], time.perf_counter() - start)
                if k == 0:
                    ours = path
                else:
                    theirs = path
        native.append(best[0] * 1e3)
        toppra.append(best[1] * 1e3)
        agreement.append(ours.duration / theirs.duration - 1)
        binds.append(f"{ours.active[0].kind} {ours.active[0].joint}" if ours.active else "")
    return {
        "splines": len(splines),
        "native_median_ms": float(np.median(native)),
        "toppra_median_ms": float(np.median(toppra)),
        "ratio_median": float(np.median(np.array(toppra) / np.array(native))),
        "T_rel_diff_max": float(np.max(np.abs(agreement))),
        "T_rel_diff_median": float(np.median(agreement)),
        "binding": sorted(set(binds)),
    }


def main(argv: list[str] | None = None) -> None:
    """Run every case, print a table and write ``benchmarks/results/timing.json``."""
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--entries", type=int, default=20, help="entry configurations per case")
    parser.add_argument("--repeats", type=int, default=3, help="timed repeats per loop (best kept)")
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "timing.json")
    parser.add_argument("--compare-only", action="store_true", help="only native vs toppra")
    args = parser.parse_args(argv)
    results: dict[str, object] = {}
    for mode in rk.CycleMode:
        comparison = {}
        for name, spec, make_loop in cases():
            if name.split()[0] not in ("pend5", "ur5", "panda"):
                continue
            arm = spec.build()
            c = compare_native(arm, make_loop(arm), args.entries, args.repeats, mode)
            comparison[name] = c
            print(
                f"{name:<28} {mode.value:<10} native {c['native_median_ms']:.3f} ms  toppra "
                f"{c['toppra_median_ms']:.2f} ms  x{c['ratio_median']:.1f}  "
                f"|T/T_toppra - 1| <= {c['T_rel_diff_max']:.2e}  binds {c['binding']}"
            )
        results[f"native_vs_toppra_{mode.value}"] = comparison
    if args.compare_only:
        write_json_atomic(
            args.out,
            {"benchmark": "bench_timing", "machine": machine(), "cases": results},
        )
        print(f"wrote {args.out}")
        return
    print(
        f"{'case':<28} {'mode':<10} {'median ms':>9} {'p90 ms':>7} {'spline':>7} {'toppra':>7} "
        f"{'nodes+':>9} {'grid':>5} {'T min..max [s]':>15} {'loops':>5}"
    )
    for name, spec, make_loop in cases():
        arm = spec.build()
        row = run_case(arm, make_loop(arm), args.entries, args.repeats)
        results[name] = row
        for mode in rk.CycleMode:
            r = row[mode.value]
            assert isinstance(r, dict)
            print(
                f"{name:<28} {mode.value:<10} {r['median_ms']:>9.2f} {r['p90_ms']:>7.2f} "
                f"{r['spline_median_ms']:>7.2f} {r['toppra_median_ms']:>7.2f} "
                f"{r['median_nodes']:>4.0f}+{r['median_inserted_nodes']:<4.0f} "
                f"{r['median_grid_points']:>5.0f} "
                f"{r['cycle_time_min_s']:>7.3f}..{r['cycle_time_max_s']:<6.3f} {row['loops']:>5}"
            )
    write_json_atomic(
        args.out,
        {
            "benchmark": "bench_timing",
            "tolerance_m": 1e-3,
            "timing_options": rk.TimingOptions().to_dict(),
            "machine": machine(),
            "cases": results,
        },
    )
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
