"""Time the elastic-band solver per loop on the paper's arms: bound, grid and reference.

Cases: pend3 lines from (2, 0.1) along +y with R = 0.5 and 1.5; pend5 lines of length 2 from
(2.5, 0.1); arm22 lines from (1, 0, 0.5) shifted by (0.5, 0.5, 0.5); ur5 (xyz) a 10 cm square
and panda (pose, fingers locked) a 10 cm line, both in the tool frame at the ready posture.
The main job's pend5 line ((3.5, 0.1) to (3.5, 1.1) and back) is the first case.

Each case solves the loop from ``--entries`` sampled entry configurations (seed 0) at a
1e-3 m tolerance, with the same options but the tracking check: ``bound`` (the default,
``Tracking.BOUND``: coarse samples refined where the certified bound needs it), ``grid``
(``Tracking.GRID``, the dense grid that ``BandOptions.faithful()`` keeps) and the Python
reference of the bound rule (``rik_pin.reference.solve``), one loop per call on one core,
interleaved, best of ``--repeats``. It reports the median time per loop of each, the
ratio bound / grid, the sweeps (``solve_all`` on one thread and on every core) per loop,
the tip placements (FK calls) per loop of each rule's tracking check (Newton's not
counted), nodes and Newton iterations, the loop lengths of bound against grid (entries
converged on both: max and median relative difference) and the dense re-check: every
converged bound loop evaluated on each segment at ten times the grid rule's points, its
largest error against the tolerance. The pose task (panda) has no bound: its band uses the
grid under both settings.

Example:
    python benchmarks/bench_solve.py --entries 100

"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import time  # noqa: E402
from dataclasses import replace  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from machine import machine  # noqa: E402

import rik_pin as rk  # noqa: E402
from rik_pin import reference  # noqa: E402
from rik_pin._io import write_json_atomic  # noqa: E402
from rik_pin.kinematics import robot_name  # noqa: E402
from rik_pin.solver import Tracking, solve_native, tracking_error  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def _tool_loop(kind: str, **parameters):
    return lambda arm: rk.tool_loop(arm, kind, **parameters)


def cases() -> list[tuple[str, rk.ArmSpec, object]]:
    """(name, arm, loop builder) of every benchmark case."""
    return [
        (
            "pend5 main job line (3.5, 0.1) +1 y",
            rk.ArmSpec(robot="pend5"),
            lambda arm: rk.line([3.5, 0.1], [0.0, 1.0]),
        ),
        (
            "pend3 line R=0.5",
            rk.ArmSpec(robot="pend3"),
            lambda arm: rk.line([2.0, 0.1], [0.0, 0.5]),
        ),
        (
            "pend3 line R=1.5",
            rk.ArmSpec(robot="pend3"),
            lambda arm: rk.line([2.0, 0.1], [0.0, 1.5]),
        ),
        (
            "pend5 line length 2 from (2.5, 0.1)",
            rk.ArmSpec(robot="pend5"),
            lambda arm: rk.line([2.5, 0.1], [0.0, 2.0]),
        ),
        (
            "arm22 line R=0.5",
            rk.ArmSpec(robot="arm22"),
            lambda arm: rk.line([1.0, 0.0, 0.5], [0.5, 0.5, 0.5]),
        ),
        (
            "ur5 xyz 10 cm square (tool frame)",
            rk.ArmSpec(robot="ur5"),
            _tool_loop("rectangle", width=0.1, height=0.1),
        ),
        (
            "panda pose 10 cm line (tool frame)",
            rk.ArmSpec(robot="panda", task_map=rk.TaskMapKind.POSE),
            _tool_loop("line", delta=[0.1, 0.0, 0.0]),
        ),
    ]


def dense_recheck(arm: rk.Arm, loop: rk.XLoop, result: rk.QLoop, options: rk.BandOptions) -> float:
    """Largest error [m] on each segment at ten times the grid rule's points."""
    worst = 0.0
    for k in range(result.node_count - 1):
        ds = result.s[k + 1] - result.s[k]
        grid = max(options.points_per_segment, int(np.ceil(options.resolution * ds / loop.s_max)))
        part = tracking_error(arm, loop, result.s[k : k + 2], result.q[k : k + 2], 10 * grid)
        worst = max(worst, part.max_error)
    return worst


def _sweep_ms(arm, loop, configurations, options, threads: int | None, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        rk.solve_all(arm, loop, configurations, options, threads=threads)
        best = min(best, time.perf_counter() - start)
    return best / len(configurations) * 1e3


def run_case(arm: rk.Arm, loop: rk.XLoop, entries: int, repeats: int) -> dict:
    """Solve every entry by the bound and grid rules natively and by the reference.

    The paper's pendula ignore joint limits (as the paper does); the real arms keep them.
    """
    bound = rk.BandOptions(tolerance=1e-3)
    if robot_name(arm) in rk.kinematics.BUNDLED_ARMS:
        bound = bound.without_limits()
    grid = replace(bound, tracking=Tracking.GRID)
    configurations = rk.sample_entry_configurations(
        arm, loop.start, entries, np.random.default_rng(0)
    ).configurations
    solvers = {
        "bound": (rk.solve, bound),
        "grid": (rk.solve, grid),
        "reference": (reference.solve, bound),
    }
    times: dict[str, list[float]] = {name: [] for name in solvers}
    loops: dict[str, list[rk.QLoop]] = {name: [] for name in solvers}
    for q0 in configurations:
        for name, (solve, options) in solvers.items():
            best = np.inf
            for _ in range(repeats):
                start = time.perf_counter()
                result = solve(arm, loop, q0, options)
                best = min(best, time.perf_counter() - start)
            times[name].append(best)
            loops[name].append(result)
    fk: dict[str, list[int]] = {"bound": [], "grid": []}
    for name, options in (("bound", bound), ("grid", grid)):
        solve_native(arm, loop, configurations, options, threads=1, fk_calls=fk[name])
    ms = {name: np.array(values) * 1e3 for name, values in times.items()}
    both = [
        (b, g)
        for b, g in zip(loops["bound"], loops["grid"], strict=True)
        if b.converged and g.converged
    ]
    relative = np.array([abs(b.length_rad - g.length_rad) / g.length_rad for b, g in both])
    dense = [dense_recheck(arm, loop, r, bound) for r in loops["bound"] if r.converged]
    return {
        "loops": len(configurations),
        "uses_bound": reference.bound.uses_bound(arm, loop, bound),
        "converged": {name: sum(r.converged for r in out) for name, out in loops.items()},
        "median_ms": {name: float(np.median(values)) for name, values in ms.items()},
        "ratio_bound_over_grid": float(np.median(ms["bound"] / ms["grid"])),
        "ratio_reference_over_bound": float(np.median(ms["reference"] / ms["bound"])),
        "sweep_ms_per_loop_one_thread": {
            "bound": _sweep_ms(arm, loop, configurations, bound, 1, repeats),
            "grid": _sweep_ms(arm, loop, configurations, grid, 1, repeats),
        },
        "sweep_ms_per_loop_all_cores": {
            "bound": _sweep_ms(arm, loop, configurations, bound, None, repeats),
            "grid": _sweep_ms(arm, loop, configurations, grid, None, repeats),
        },
        "median_fk_calls": {name: float(np.median(values)) for name, values in fk.items()},
        "median_nodes": {
            name: float(np.median([r.node_count for r in out])) for name, out in loops.items()
        },
        "median_newton_iterations": {
            name: float(np.median([r.newton_iterations for r in out]))
            for name, out in loops.items()
        },
        "median_length_deg": float(np.median([r.length_deg for r in loops["bound"]])),
        "length_relative_difference": {
            "compared": len(both),
            "max": float(relative.max()) if len(relative) else float("nan"),
            "median": float(np.median(relative)) if len(relative) else float("nan"),
        },
        "dense_recheck": {
            "loops": len(dense),
            "max_error_m": float(max(dense, default=float("nan"))),
            "over_tolerance": sum(e > bound.tolerance for e in dense),
        },
    }


def main(argv: list[str] | None = None) -> None:
    """Run every case, print a table and write ``benchmarks/results/solve.json``."""
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--entries", type=int, default=100, help="entry configurations per case")
    parser.add_argument("--repeats", type=int, default=3, help="timed repeats per loop (best kept)")
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "solve.json")
    args = parser.parse_args(argv)
    results = {}
    print(
        f"{'case':<38} {'bound':>6} {'grid':>6} {'ratio':>5} {'ref':>6} {'sweep b/g 1t':>13} "
        f"{'sweep b/g all':>13} {'FK b/g':>10} {'nodes':>7} {'dL max/med %':>13} {'dense':>8}"
    )
    for name, spec, make_loop in cases():
        arm = spec.build()
        row = run_case(arm, make_loop(arm), args.entries, args.repeats)
        results[name] = row
        ms, one, every = (
            row["median_ms"],
            row["sweep_ms_per_loop_one_thread"],
            row["sweep_ms_per_loop_all_cores"],
        )
        fk, nodes, dL = (
            row["median_fk_calls"],
            row["median_nodes"],
            row["length_relative_difference"],
        )
        dense = row["dense_recheck"]
        print(
            f"{name:<38} {ms['bound']:>6.3f} {ms['grid']:>6.3f} "
            f"{row['ratio_bound_over_grid']:>5.2f} "
            f"{ms['reference']:>6.2f} {one['bound']:>6.3f}/{one['grid']:<6.3f} "
            f"{every['bound']:>6.3f}/{every['grid']:<6.3f} {fk['bound']:>4.0f}/{fk['grid']:<5.0f} "
            f"{nodes['bound']:>3.0f}/{nodes['grid']:<3.0f} "
            f"{100 * dL['max']:>6.3f}/{100 * dL['median']:<6.3f} "
            f"{dense['max_error_m'] / 1e-3:>5.3f}tol"
        )
    write_json_atomic(
        args.out,
        {
            "benchmark": "bench_solve",
            "tolerance_m": 1e-3,
            "columns": "median_ms: one loop per call on one core (bound, grid, reference); "
            "sweeps: solve_all per loop; FK calls: tip placements of the tracking check",
            "machine": machine(),
            "cases": results,
        },
    )
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
