"""Time the elastic-band solver per loop on the paper's arms.

Cases: pend3 lines from (2, 0.1) along +y with R = 0.5 and 1.5; pend5 lines of length 2 from
(2.5, 0.1); arm22 lines from (1, 0, 0.5) shifted by (0.5, 0.5, 0.5); ur5 (xyz) a 10 cm square
and panda (pose, fingers locked) a 10 cm line, both in the tool frame at the ready posture.
Each case solves the loop from ``--entries`` sampled entry configurations (seed 0) at a
1e-3 m tolerance, one loop at a time on one core, on the Python reference and the native
core interleaved, and reports the median time per loop of each, their ratio, the native
sweep's time per loop on every core (``solve_all``), nodes and Newton iterations. The main
job's pend5 line ((3.5, 0.1) to (3.5, 1.1) and back) is the first case.

Example:
    python benchmarks/bench_solve.py --entries 100

"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from machine import machine  # noqa: E402

import rik_pin as rk  # noqa: E402
from rik_pin import reference  # noqa: E402
from rik_pin._io import write_json_atomic  # noqa: E402
from rik_pin.kinematics import robot_name  # noqa: E402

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


def run_case(arm: rk.Arm, loop: rk.XLoop, entries: int, repeats: int) -> dict:
    """Solve every entry natively and with the Python reference; per loop, best of repeats.

    Also the native sweep (``solve_all`` on every core) per loop. The paper's pendula
    ignore joint limits (as the paper does); the real arms keep them.
    """
    options = rk.BandOptions(tolerance=1e-3)
    if robot_name(arm) in rk.kinematics.BUNDLED_ARMS:
        options = options.without_limits()
    configurations = rk.sample_entry_configurations(
        arm, loop.start, entries, np.random.default_rng(0)
    ).configurations
    times: dict[str, list[float]] = {"python": [], "native": []}
    nodes, iterations, lengths, converged = [], [], [], 0
    for q0 in configurations:
        for name, solve in (("python", reference.solve), ("native", rk.solve)):
            best = np.inf
            for _ in range(repeats):
                start = time.perf_counter()
                result = solve(arm, loop, q0, options)
                best = min(best, time.perf_counter() - start)
            times[name].append(best)
        nodes.append(result.node_count)
        iterations.append(result.newton_iterations)
        lengths.append(result.length_deg)
        converged += result.converged
    start = time.perf_counter()
    rk.solve_all(arm, loop, configurations, options)
    sweep_ms = (time.perf_counter() - start) / len(configurations) * 1e3
    python_ms, native_ms = (np.array(times[b]) * 1e3 for b in ("python", "native"))
    return {
        "loops": len(configurations),
        "converged": converged,
        "python_median_ms": float(np.median(python_ms)),
        "native_median_ms": float(np.median(native_ms)),
        "native_p90_ms": float(np.percentile(native_ms, 90)),
        "ratio_python_over_native": float(np.median(python_ms / native_ms)),
        "native_sweep_ms_per_loop": sweep_ms,
        "median_nodes": float(np.median(nodes)),
        "median_newton_iterations": float(np.median(iterations)),
        "median_length_deg": float(np.median(lengths)),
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
        f"{'case':<40} {'python ms':>10} {'native ms':>10} {'ratio':>6} {'sweep ms':>9} "
        f"{'nodes':>6} {'Newton it':>10} {'conv':>6}"
    )
    for name, spec, make_loop in cases():
        arm = spec.build()
        row = run_case(arm, make_loop(arm), args.entries, args.repeats)
        results[name] = row
        print(
            f"{name:<40} {row['python_median_ms']:>10.2f} {row['native_median_ms']:>10.3f} "
            f"{row['ratio_python_over_native']:>6.1f} {row['native_sweep_ms_per_loop']:>9.3f} "
            f"{row['median_nodes']:>6.0f} "
            f"{row['median_newton_iterations']:>10.0f} {row['converged']:>3}/{row['loops']}"
        )
    write_json_atomic(
        args.out,
        {
            "benchmark": "bench_solve",
            "tolerance_m": 1e-3,
            "machine": machine(),
            "cases": results,
        },
    )
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
