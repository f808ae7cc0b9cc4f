"""Time the collision check of one Q-loop, and the pre-check of one entry configuration.

Cases: ur5 (xyz) and panda (xyz, fingers locked) on their default loop (the 10 cm square in
the tool frame at the ready posture), self-collision alone and, for the panda, in the work
cell of ``examples/table.yaml``. Each case solves the loop from ``--entries`` sampled entry
configurations (seed 0) and times the check along every converged loop at the default step
(1 cm of link motion between checks, convex hulls), best of ``--repeats`` per loop, then
reports the median and 90th percentile per loop, the checks per loop and the time per
check. The pre-check (q0 and q_m of every entry) is timed per entry, without and with the
batched first band steps that give q_m. ``--meshes N`` also times N loops on the
triangle meshes instead of their convex hulls, for comparison.

Example:
    python benchmarks/bench_collisions.py --entries 50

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
from rik_pin._io import write_json_atomic  # noqa: E402
from rik_pin.collision import (  # noqa: E402
    CollisionOptions,
    Verdict,
    check_loop,
    collision_model,
)
from rik_pin.job import default_loop_checked  # noqa: E402
from rik_pin.scores import first_band_steps  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
TABLE = ROOT / "examples" / "table.yaml"

#: (case name, robot, scene file or None)
CASES = (
    ("ur5 square, self", "ur5", None),
    ("panda square, self", "panda", None),
    ("panda square, table.yaml", "panda", TABLE),
)

#: robots of the false-alarm count over random configurations
ALARM_ROBOTS = ("ur5", "panda", "xarm7", "talos_arm")

#: the three geometries: (name, collision_model keywords)
GEOMETRIES = (
    ("hulls then meshes", {}),
    ("hulls alone", {"verdict": Verdict.HULL}),
    ("meshes alone", {"convex_hulls": False}),
)


def time_loops(model, loops, options, repeats: int) -> tuple[list[float], list[int], int]:
    """Best-of-``repeats`` time [s] and checks of each loop's check; how many collide."""
    times, checks, colliding = [], [], 0
    for loop in loops:
        best = np.inf
        for _ in range(repeats):
            start = time.perf_counter()
            result = check_loop(model, loop, options)
            best = min(best, time.perf_counter() - start)
        times.append(best)
        checks.append(result.checks)
        colliding += result.collides
    return times, checks, colliding


def compare_geometries(models: dict, loops, options, repeats: int, meshes: int) -> dict:
    """Each loop checked on each geometry, interleaved (meshes alone: the first loops only).

    Returns the median ms per loop over every loop and over the first ``meshes`` loops, the
    loops found colliding, and the ratios to hulls then meshes on the same loops.
    """
    times: dict[str, list[float]] = {name: [] for name in models}
    colliding = dict.fromkeys(models, 0)
    slow = GEOMETRIES[2][0]
    for k, loop in enumerate(loops):
        names = [n for n in models if n != slow or k < meshes]
        best = dict.fromkeys(names, np.inf)
        for r in range(repeats):
            for name in names[r % len(names) :] + names[: r % len(names)]:  # rotated order
                start = time.perf_counter()
                result = check_loop(models[name], loop, options)
                best[name] = min(best[name], time.perf_counter() - start)
                if r == 0:
                    colliding[name] += result.collides
        for name in names:
            times[name].append(best[name])
    first = GEOMETRIES[0][0]
    every = {n: 1e3 * float(np.median(t)) for n, t in times.items() if n != slow}
    subset = {n: 1e3 * float(np.median(t[:meshes])) for n, t in times.items()}
    return {
        "loops": len(loops),
        "mesh_loops": min(meshes, len(loops)),
        "median_ms_per_loop": every,
        "median_ms_per_loop_first_loops": subset,
        "colliding_loops": colliding,
        "ratio_to_hulls_then_meshes": {
            **{n: every[n] / every[first] for n in every},
            slow: subset[slow] / subset[first],
        },
        "total_ms": {n: 1e3 * float(np.sum(t)) for n, t in times.items()},
    }


def false_alarms(robot: str, configurations: int) -> dict:
    """Configurations called colliding by each geometry, out of ``configurations`` random."""
    arm = rk.load_robot(robot)
    models = {name: collision_model(arm, **kw) for name, kw in GEOMETRIES}
    rng = np.random.default_rng(0)
    counts = dict.fromkeys(models, 0)
    start = time.perf_counter()
    seconds = dict.fromkeys(models, 0.0)
    for _ in range(configurations):
        q = arm.random_configuration(rng)
        for name, model in models.items():
            begin = time.perf_counter()
            counts[name] += model.distance(q)[0] <= 0.0
            seconds[name] += time.perf_counter() - begin
    return {
        "configurations": configurations,
        "colliding": counts,
        "hull_false_alarms": counts["hulls alone"] - counts["meshes alone"],
        "us_per_configuration": {n: 1e6 * t / configurations for n, t in seconds.items()},
        "seconds": time.perf_counter() - start,
    }


def run_case(robot: str, scene_file: Path | None, entries: int, repeats: int, meshes: int) -> dict:
    """Solve the default loop from ``entries`` entries, then time the checks."""
    arm = rk.load_robot(robot)
    loop, _, _ = default_loop_checked(arm, None)
    Q = rk.sample_entry_configurations(arm, loop.start, entries, np.random.default_rng(0))
    loops = [c for c in rk.solve_all(arm, loop, Q.configurations, progress=False) if c.converged]
    scene = rk.load_scene(scene_file) if scene_file is not None else None
    start = time.perf_counter()
    model = collision_model(arm, scene)
    build = time.perf_counter() - start
    options = CollisionOptions()
    check_loop(model, loops[0], options)  # warm-up
    times, checks, colliding = time_loops(model, loops, options, repeats)
    # the pre-check of every entry, with and without computing q_m first
    E = Q.configurations
    pre, pre_qm = np.inf, np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        q_m = first_band_steps(arm, loop, E)
        middle = time.perf_counter()
        rejected = rk.precheck_entries(model, E, q_m, options).rejected
        end = time.perf_counter()
        pre, pre_qm = min(pre, end - middle), min(pre_qm, end - start)
    row = {
        "robot": robot,
        "scene": None if scene_file is None else str(scene_file.relative_to(ROOT)),
        "self_pairs": model.self_pairs,
        "obstacle_pairs": model.obstacle_pairs,
        "model_build_s": build,
        "step_m": options.step,
        "loops": len(loops),
        "colliding_loops": colliding,
        "median_ms_per_loop": 1e3 * float(np.median(times)),
        "p90_ms_per_loop": 1e3 * float(np.percentile(times, 90)),
        "median_checks_per_loop": float(np.median(checks)),
        "us_per_check": 1e6 * float(np.sum(times) / np.sum(checks)),
        "entries": len(E),
        "precheck_rejected": rejected,
        "precheck_ms_per_entry": 1e3 * pre / len(E),
        "precheck_with_q_m_ms_per_entry": 1e3 * pre_qm / len(E),
    }
    if meshes > 0:
        models = {name: collision_model(arm, scene, **kw) for name, kw in GEOMETRIES}
        row["geometries"] = compare_geometries(models, loops, options, repeats, meshes)
        row["hull_contacts_confirmed_on_meshes"] = model.mesh_queries
    return row


def main(argv: list[str] | None = None) -> None:
    """Run every case, print a table and write ``benchmarks/results/collisions.json``."""
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--entries", type=int, default=50, help="entry configurations per case")
    parser.add_argument("--repeats", type=int, default=3, help="timed repeats per loop (best kept)")
    parser.add_argument("--meshes", type=int, default=5, help="loops timed on all three geometries")
    parser.add_argument(
        "--configurations", type=int, default=150, help="random configurations of the alarms"
    )
    parser.add_argument(
        "--out", type=Path, default=ROOT / "benchmarks" / "results" / "collisions.json"
    )
    args = parser.parse_args(argv)
    results = {}
    print(
        f"{'case':<26} {'pairs':>9} {'loops':>5} {'coll':>4} {'ms/loop':>8} {'p90':>6} "
        f"{'checks':>6} {'us/chk':>6} {'pre ms/entry':>12} {'+q_m':>6}"
    )
    for name, robot, scene in CASES:
        row = run_case(robot, scene, args.entries, args.repeats, args.meshes)
        results[name] = row
        pairs = f"{row['self_pairs']}+{row['obstacle_pairs']}"
        print(
            f"{name:<26} {pairs:>9} {row['loops']:>5} {row['colliding_loops']:>4} "
            f"{row['median_ms_per_loop']:>8.2f} {row['p90_ms_per_loop']:>6.2f} "
            f"{row['median_checks_per_loop']:>6.0f} {row['us_per_check']:>6.1f} "
            f"{row['precheck_ms_per_entry']:>12.3f} {row['precheck_with_q_m_ms_per_entry']:>6.3f}"
        )
    print(
        f"\nthe loops on each geometry (interleaved, best of {args.repeats}), median ms per loop "
        "(meshes alone: on the first loops only, ratio on those)"
    )
    print(f"{'case':<26} {'loops':>7} " + " ".join(f"{name:>18}" for name, _ in GEOMETRIES))
    for name, row in results.items():
        compared = row.get("geometries")
        if compared is None:
            continue
        median = {**compared["median_ms_per_loop_first_loops"], **compared["median_ms_per_loop"]}
        ratio = compared["ratio_to_hulls_then_meshes"]
        cells = [f"{median[g]:>9.2f} (x{ratio[g]:.2f})" for g, _ in GEOMETRIES]
        loops = f"{compared['loops']}/{compared['mesh_loops']}"
        print(f"{name:<26} {loops:>7} " + " ".join(f"{c:>18}" for c in cells))
    alarms = {}
    if args.configurations > 0:
        print(f"\nconfigurations called colliding, of {args.configurations} random ones (seed 0)")
        print(f"{'robot':<10} " + " ".join(f"{name:>18}" for name, _ in GEOMETRIES))
        for robot in ALARM_ROBOTS:
            alarms[robot] = false_alarms(robot, args.configurations)
            counts = alarms[robot]["colliding"]
            print(f"{robot:<10} " + " ".join(f"{counts[name]:>18}" for name, _ in GEOMETRIES))
    write_json_atomic(
        args.out,
        {
            "benchmark": "bench_collisions",
            "step_m": CollisionOptions().step,
            "machine": machine(),
            "cases": results,
            "false_alarms": alarms,
        },
    )
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
