"""Compare rik_pin's Q-loops with pink's differential IK tracking the same loops.

The question: "why not just track the loop with pink (differential IK) and a posture task?".
Cases: the main job's pend5 line ((3.5, 0.1) to (3.5, 1.1) and back, xy), a pend3 rectangle
(corner (1.5, 0.1), 0.5 x 1.0, xy) and a 10 cm ur5 square in the tool frame (xyz). Entry
configurations are ``--entries`` samples at the loop start (seed 0).

rik_pin solves each loop once from each entry (native backend, best of ``--repeats``; joint
limits ignored on the pendula as in the paper, kept on ur5). Pink tracks it: a ``FrameTask``
on the tip (position only: cost (1, 1, 0) on the planar pendula, whose loops are x-y), alone
or with a ``PostureTask`` (gain 1, cost ``--posture-cost``) toward the entry configuration
q0. Its target is set to x(s_k) at s_k = k s_max / M, k = 1..M per cycle; each sample takes
one ``solve_ik`` step (quadprog, dt = 1: with gain 1 the step is the whole damped
least-squares step) and up to ``--iterations`` in all while the tip is farther than
``--settle`` x 1e-3 m and each step still cuts the error by 10%. Pink's limits match
rik_pin's: none on the pendula, ur5's configuration limits (no velocity limits).

For each variant, the coarsest M in 12, 24, 48, ... (``--first-samples`` doubled, at most
``--max-samples``; 12 puts samples on every corner and turning point of these loops) for
which every entry stays within 1e-3 m at every sample of the first cycle is kept (``!``
when none does: then the M tracking the most entries). Beside it, the coarsest M whose
midpoints between samples (q interpolated linearly, as rik_pin's loop is between its
nodes) also stay within 1e-3 m: M_mid. At M: entries within 1e-3 m at every sample of
every cycle; closure drift ||q_c - q0|| [rad] after 1, 10 and 100 cycles (100 on the first
``--long-entries``); the change over the last cycle ||q_c - q_(c-1)|| (zero: pink is
periodic, offset by the drift); the largest error at the midpoints; the joint path length
of the first cycle (sum of ||dq|| over the steps) and its ratio to rik_pin's L; the largest
||q_pink(s) - q_rik(s)|| at rik_pin's nodes; the time of one pink cycle (median over
cycles) and its ratio to one rik_pin solve. At M_mid, 10 cycles of the same on the long
entries. One entry per variant is also run with daqp to compare its steps with quadprog's.
Medians over entries throughout.

Example:
    python benchmarks/bench_peers.py --entries 10

"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from dataclasses import dataclass, field  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402
from machine import machine  # noqa: E402

import rik_pin as rk  # noqa: E402
from rik_pin._io import write_json_atomic  # noqa: E402

try:
    import pink
    import qpsolvers
    from pink.tasks import FrameTask, PostureTask
except ImportError as _error:  # reported in main()
    PINK_ERROR: ImportError | None = _error
else:
    PINK_ERROR = None

ROOT = Path(__file__).resolve().parent.parent
TOLERANCE = 1e-3
DT = 1.0


@dataclass(frozen=True)
class Case:
    """One benchmark case: an arm, its loop, rik_pin's options and whether limits apply."""

    name: str
    robot: str
    make_loop: Callable[[rk.Arm], rk.XLoop]
    limits: bool


def cases() -> list[Case]:
    """Every benchmark case, the main job first."""
    return [
        Case(
            "pend5 main job line (3.5, 0.1) +1 y",
            "pend5",
            lambda arm: rk.line([3.5, 0.1], [0.0, 1.0]),
            limits=False,
        ),
        Case(
            "pend3 rectangle (1.5, 0.1) 0.5 x 1.0",
            "pend3",
            lambda arm: rk.rectangle([1.5, 0.1], 0.5, 1.0),
            limits=False,
        ),
        Case(
            "ur5 xyz 10 cm square (tool frame)",
            "ur5",
            lambda arm: rk.tool_loop(arm, "rectangle", width=0.1, height=0.1),
            limits=True,
        ),
    ]


@dataclass
class Cycles:
    """What pink did over some cycles from one entry."""

    q_after: list[np.ndarray] = field(default_factory=list)  # q after each cycle
    seconds: list[float] = field(default_factory=list)  # time of each cycle
    lengths: list[float] = field(default_factory=list)  # sum ||dq|| of each cycle [rad]
    max_sample_error: float = 0.0  # [m], over every cycle
    max_midpoint_error: float = 0.0  # [m], first cycle
    sample_q: np.ndarray | None = None  # q at s_0..s_M of the first cycle
    steps: int = 0  # solve_ik calls
    failure: str | None = None  # why tracking stopped, if it did


class PinkTracker:
    """Pink's differential IK tracking one loop from one entry configuration."""

    def __init__(
        self,
        arm: rk.Arm,
        loop: rk.XLoop,
        q0: np.ndarray,
        posture_cost: float | None,
        limits: bool,
        solver: str,
        iterations: int,
        settle: float,
    ):
        model = pin.Model(arm.model)  # pink hangs its limits on the model: keep the arm's clean
        if not limits:
            model.lowerPositionLimit = np.full(model.nq, -np.inf)
            model.upperPositionLimit = np.full(model.nq, np.inf)
        self.arm, self.loop, self.q0 = arm, loop, np.array(q0, dtype=float)
        self.solver, self.iterations, self.settle = solver, iterations, settle
        self.configuration = pink.Configuration(model, model.createData(), self.q0)
        self.limits = [model.configuration_limit] if limits else []
        planar = arm.m == 2
        self.frame_task = FrameTask(
            arm.frame_name,
            position_cost=[1.0, 1.0, 0.0] if planar else 1.0,
            orientation_cost=0.0,
        )
        self.tasks: list[Any] = [self.frame_task]
        if posture_cost is not None:
            posture = PostureTask(cost=posture_cost, gain=1.0)
            posture.set_target(self.q0)
            self.tasks.append(posture)
        placement = self.configuration.get_transform_frame_to_world(arm.frame_name)
        self.rotation = placement.rotation.copy()
        self.z = float(placement.translation[2])

    def _target(self, x: np.ndarray) -> pin.SE3:
        point = np.array([x[0], x[1], self.z]) if len(x) == 2 else np.asarray(x, dtype=float)
        return pin.SE3(self.rotation, point)

    def _error(self, x: np.ndarray) -> float:
        tip = self.configuration.get_transform_frame_to_world(self.arm.frame_name).translation
        return float(np.linalg.norm(tip[: len(x)] - x))

    def run(self, samples: int, cycles: int, stop_above: float | None = None) -> Cycles:
        """Track ``cycles`` cycles of ``samples`` samples; stop early past ``stop_above`` [m]."""
        out = Cycles()
        s = np.arange(1, samples + 1) * self.loop.s_max / samples
        targets = self.loop.point(s)
        midpoints = self.loop.point(s - 0.5 * self.loop.s_max / samples)
        for cycle in range(cycles):
            sample_q = [self.configuration.q.copy()] if cycle == 0 else []
            length = 0.0
            start = time.perf_counter()
            for x in targets:
                self.frame_task.set_target(self._target(x))
                previous = np.inf
                for _ in range(self.iterations):
                    try:
                        v = pink.solve_ik(
                            self.configuration,
                            self.tasks,
                            DT,
                            solver=self.solver,
                            limits=self.limits,
                        )
                    except Exception as exc:  # NoSolutionFound, NotWithinConfigurationLimits
                        out.failure = f"{type(exc).__name__}: {exc}"
                        return out
                    self.configuration.integrate_inplace(v, DT)
                    length += float(np.linalg.norm(v)) * DT
                    out.steps += 1
                    error = self._error(x)
                    if error <= self.settle or error > 0.9 * previous:  # tracked, or stalled
                        break
                    previous = error
                out.max_sample_error = max(out.max_sample_error, error)
                if stop_above is not None and error > stop_above:
                    out.failure = f"error {error:.3g} m at a sample"
                    return out
                if cycle == 0:
                    sample_q.append(self.configuration.q.copy())
            out.seconds.append(time.perf_counter() - start)
            out.lengths.append(length)
            out.q_after.append(self.configuration.q.copy())
            if cycle == 0:
                q = out.sample_q = np.array(sample_q)
                middle = 0.5 * (q[:-1] + q[1:])  # all joints here have nq = nv
                errors = self.arm.tracking_errors(middle, midpoints)
                out.max_midpoint_error = float(np.max(errors))
        return out


def _tracker(
    arm: rk.Arm,
    loop: rk.XLoop,
    q0: np.ndarray,
    posture_cost: float | None,
    limits: bool,
    args: argparse.Namespace,
    solver: str | None = None,
) -> PinkTracker:
    return PinkTracker(
        arm,
        loop,
        q0,
        posture_cost,
        limits,
        solver or args.solver,
        args.iterations,
        args.settle * TOLERANCE,
    )


def _distance_to_rik(arm: rk.Arm, loop: rk.XLoop, sample_q: np.ndarray, rik: rk.QLoop) -> float:
    """Largest ||q_pink(s) - q_rik(s)|| [rad] at rik_pin's nodes (pink's q interpolated)."""
    s = np.linspace(0.0, loop.s_max, len(sample_q))
    q = np.column_stack([np.interp(rik.s, s, sample_q[:, j]) for j in range(arm.nq)])
    return float(max(arm.distance(a, b) for a, b in zip(q, rik.q, strict=True)))


def coarsest_samples(
    arm: rk.Arm,
    loop: rk.XLoop,
    entries: np.ndarray,
    posture_cost: float | None,
    limits: bool,
    args: argparse.Namespace,
    ladder: list[int],
) -> tuple[int, int | None, dict[int, int]]:
    """Coarsest M tracking every entry at the samples, the same at midpoints, pass counts.

    If no M tracks every entry at the samples, the one tracking the most is returned.
    """
    kept: int | None = None
    midpoint_m: int | None = None
    passed: dict[int, int] = {}
    for samples in ladder:
        count, all_midpoints = 0, True
        for q0 in entries:
            tracker = _tracker(arm, loop, q0, posture_cost, limits, args)
            result = tracker.run(samples, 1, stop_above=TOLERANCE)
            ok = result.failure is None
            count += ok
            all_midpoints &= ok and result.max_midpoint_error <= TOLERANCE
        passed[samples] = count
        if kept is None and count == len(entries):
            kept = samples
        if midpoint_m is None and all_midpoints:
            midpoint_m = samples
        if kept is not None and midpoint_m is not None:
            break
    if kept is None:
        kept = max(passed, key=lambda m: (passed[m], -m))
    return kept, midpoint_m, passed


def _median(values: list[float]) -> float:
    finite = [v for v in values if np.isfinite(v)]
    return float(np.median(finite)) if finite else float("nan")


def run_variant(
    arm: rk.Arm,
    loop: rk.XLoop,
    entries: np.ndarray,
    rik: list[rk.QLoop],
    rik_seconds: list[float],
    posture_cost: float | None,
    limits: bool,
    args: argparse.Namespace,
) -> dict[str, Any]:
    """Pink with or without its posture task on every entry of one case."""
    ladder = [m for m in (args.first_samples * 2**j for j in range(20)) if m <= args.max_samples]
    samples, midpoint_m, passed = coarsest_samples(
        arm, loop, entries, posture_cost, limits, args, ladder
    )
    rows = []
    for index, q0 in enumerate(entries):
        cycles = 100 if index < args.long_entries else 10
        tracker = _tracker(arm, loop, q0, posture_cost, limits, args)
        result = tracker.run(samples, cycles)
        drift = [arm.distance(q, q0) for q in result.q_after]
        done = len(result.q_after)

        def after(c: int, drift: list[float] = drift, done: int = done) -> float:
            return drift[c - 1] if done >= c else float("nan")

        row: dict[str, Any] = {
            "cycles": done,
            "failure": result.failure,
            "drift_rad": {"1": after(1), "10": after(10), "100": after(100)},
            "last_cycle_change_rad": (
                arm.distance(result.q_after[-1], result.q_after[-2]) if done >= 2 else None
            ),
            "max_sample_error_m": result.max_sample_error,
            "max_midpoint_error_m": result.max_midpoint_error,
            "max_distance_to_rik_rad": (
                _distance_to_rik(arm, loop, result.sample_q, rik[index])
                if done and result.sample_q is not None
                else float("nan")
            ),
            "length_rad_first_cycle": result.lengths[0] if done else float("nan"),
            "length_rad_last_cycle": result.lengths[-1] if done else float("nan"),
            "steps_per_cycle": result.steps / max(done, 1),
            "cycle_ms": float(np.median(result.seconds)) * 1e3 if done else float("nan"),
            "rik_length_rad": rik[index].length_rad,
            "rik_converged": rik[index].converged,
            "rik_ms": rik_seconds[index] * 1e3,
        }
        row["length_ratio_pink_over_rik"] = (
            row["length_rad_first_cycle"] / row["rik_length_rad"]
            if row["rik_converged"]
            else float("nan")
        )
        row["time_ratio_pink_cycle_over_rik"] = row["cycle_ms"] / row["rik_ms"]
        rows.append(row)
    check = _solver_check(arm, loop, entries[0], posture_cost, limits, samples, args)
    dense = _dense_run(arm, loop, entries, rik, rik_seconds, posture_cost, limits, midpoint_m, args)
    tracked = [r for r in rows if r["failure"] is None]

    def median(key: str, sub: str | None = None, among: list[dict[str, Any]] = tracked) -> float:
        return _median([r[key][sub] if sub else r[key] for r in among])

    return {
        "posture_cost": posture_cost,
        "samples_per_cycle": samples,
        "every_entry_tracked_at_samples": passed[samples] == len(entries),
        "samples_per_cycle_midpoints": midpoint_m,
        "entries_tracked_at_samples": passed,
        "entries_within_tolerance_all_cycles": sum(
            r["max_sample_error_m"] <= TOLERANCE for r in tracked
        ),
        "entries_failed": len(rows) - len(tracked),
        "median_drift_rad": {c: median("drift_rad", c) for c in ("1", "10", "100")},
        "max_drift_rad": {
            c: float(np.nanmax([r["drift_rad"][c] for r in tracked] or [np.nan]))
            for c in ("1", "10", "100")
        },
        "median_last_cycle_change_rad": median("last_cycle_change_rad"),
        "max_sample_error_m": max((r["max_sample_error_m"] for r in tracked), default=None),
        "max_midpoint_error_m": max((r["max_midpoint_error_m"] for r in tracked), default=None),
        "median_distance_to_rik_rad": median("max_distance_to_rik_rad"),
        "median_length_rad": median("length_rad_first_cycle"),
        "median_length_ratio_pink_over_rik": median("length_ratio_pink_over_rik"),
        "median_steps_per_cycle": median("steps_per_cycle"),
        "median_cycle_ms": median("cycle_ms"),
        "median_time_ratio_pink_cycle_over_rik": median("time_ratio_pink_cycle_over_rik"),
        "daqp_check": check,
        "at_midpoint_samples": dense,
        "entries": rows,
    }


def _dense_run(
    arm: rk.Arm,
    loop: rk.XLoop,
    entries: np.ndarray,
    rik: list[rk.QLoop],
    rik_seconds: list[float],
    posture_cost: float | None,
    limits: bool,
    samples: int | None,
    args: argparse.Namespace,
) -> dict[str, Any] | None:
    """Ten cycles at the M whose midpoints are tracked too, on the first long entries."""
    if samples is None:
        return None
    drift1, drift10, change, ms, ratio, length = [], [], [], [], [], []
    for index, q0 in enumerate(entries[: args.long_entries]):
        tracker = _tracker(arm, loop, q0, posture_cost, limits, args)
        result = tracker.run(samples, 10)
        if result.failure is not None:
            continue
        drift1.append(arm.distance(result.q_after[0], q0))
        drift10.append(arm.distance(result.q_after[-1], q0))
        change.append(arm.distance(result.q_after[-1], result.q_after[-2]))
        ms.append(float(np.median(result.seconds)) * 1e3)
        ratio.append(ms[-1] / (rik_seconds[index] * 1e3))
        if rik[index].converged:
            length.append(result.lengths[0] / rik[index].length_rad)
    return {
        "samples_per_cycle": samples,
        "entries": len(drift1),
        "median_drift_rad": {"1": _median(drift1), "10": _median(drift10)},
        "median_last_cycle_change_rad": _median(change),
        "median_length_ratio_pink_over_rik": _median(length),
        "median_cycle_ms": _median(ms),
        "median_time_ratio_pink_cycle_over_rik": _median(ratio),
    }


def _solver_check(
    arm: rk.Arm,
    loop: rk.XLoop,
    q0: np.ndarray,
    posture_cost: float | None,
    limits: bool,
    samples: int,
    args: argparse.Namespace,
) -> dict[str, Any]:
    """One cycle from one entry with quadprog and with daqp, to see whether their steps agree."""
    out: dict[str, Any] = {}
    for solver in ("quadprog", "daqp"):
        if solver not in qpsolvers.available_solvers:
            out[solver] = {"failure": "not installed"}
            continue
        tracker = _tracker(arm, loop, q0, posture_cost, limits, args, solver)
        result = tracker.run(samples, 1)
        out[solver] = {
            "failure": result.failure,
            "q_after": result.q_after[0] if result.q_after else None,
            "cycle_ms": result.seconds[0] * 1e3 if result.seconds else None,
            "max_sample_error_m": result.max_sample_error,
        }
    if all(out[s].get("q_after") is not None for s in ("quadprog", "daqp")):
        out["q_after_difference_rad"] = arm.distance(
            out["quadprog"]["q_after"], out["daqp"]["q_after"]
        )
    return out


def run_case(case: Case, args: argparse.Namespace) -> dict[str, Any]:
    """RIK_pin once per entry, then pink without and with its posture task."""
    arm = rk.load_robot(case.robot)
    loop = case.make_loop(arm)
    options = rk.BandOptions(tolerance=TOLERANCE)
    if not case.limits:
        options = options.without_limits()
    entries = rk.sample_entry_configurations(
        arm, loop.start, args.entries, np.random.default_rng(0)
    ).configurations
    rik, rik_seconds = [], []
    for q0 in entries:
        best = np.inf
        for _ in range(args.repeats):
            start = time.perf_counter()
            result = rk.solve(arm, loop, q0, options)
            best = min(best, time.perf_counter() - start)
        rik.append(result)
        rik_seconds.append(best)
        assert np.array_equal(result.q[0], result.q[-1])  # closed by construction
    variants = {"pink": run_variant(arm, loop, entries, rik, rik_seconds, None, case.limits, args)}
    for cost in args.posture_cost:
        variants[f"pink+posture {cost:g}"] = run_variant(
            arm, loop, entries, rik, rik_seconds, cost, case.limits, args
        )
    converged = [r for r in rik if r.converged]
    return {
        "robot": case.robot,
        "task_map": arm.kind.value,
        "loop": loop.describe(count=0) | {"sampled": None},
        "joint_limits": case.limits,
        "entries": len(entries),
        "rik": {
            "converged": len(converged),
            "drift_rad": 0.0,
            "median_length_rad": _median([r.length_rad for r in converged]),
            "median_nodes": _median([float(r.node_count) for r in rik]),
            "median_ms": _median([t * 1e3 for t in rik_seconds]),
            "max_error_m": max((r.max_error for r in converged), default=None),
        },
        "variants": variants,
    }


def _print_header() -> None:
    print(
        f"{'case':<38} {'method':<13} {'M':>5} {'M_mid':>5} {'ok':>5} {'drift 1':>9} "
        f"{'drift 10':>9} {'drift 100':>9} {'last dq':>9} {'err mid':>8} {'L rad':>7} "
        f"{'L/L_rik':>7} {'d rik':>7} {'ms/cyc':>7} {'x rik':>6}"
    )


def _print_case(name: str, row: dict[str, Any]) -> None:
    rik = row["rik"]
    print(
        f"{name:<38} {'rik_pin':<13} {'':>5} {'':>5} {rik['converged']:>2}/{row['entries']:<2} "
        f"{0.0:>9.1e} {0.0:>9.1e} {0.0:>9.1e} {0.0:>9.1e} {rik['max_error_m'] or 0.0:>8.1e} "
        f"{rik['median_length_rad']:>7.3f} {1.0:>7.3f} {0.0:>7.1e} {rik['median_ms']:>7.2f} "
        f"{1.0:>6.1f}"
    )
    for method, v in row["variants"].items():
        drift = v["median_drift_rad"]
        mid = v["samples_per_cycle_midpoints"]
        samples = f"{v['samples_per_cycle']}{'' if v['every_entry_tracked_at_samples'] else '!'}"
        print(
            f"{'':<38} {method:<13} {samples:>5} {mid or '>max':>5} "
            f"{v['entries_within_tolerance_all_cycles']:>2}/{row['entries']:<2} "
            f"{drift['1']:>9.1e} {drift['10']:>9.1e} {drift['100']:>9.1e} "
            f"{v['median_last_cycle_change_rad']:>9.1e} {v['max_midpoint_error_m'] or 0.0:>8.1e} "
            f"{v['median_length_rad']:>7.3f} {v['median_length_ratio_pink_over_rik']:>7.3f} "
            f"{v['median_distance_to_rik_rad']:>7.1e} "
            f"{v['median_cycle_ms']:>7.2f} {v['median_time_ratio_pink_cycle_over_rik']:>6.1f}"
        )
        dense = v["at_midpoint_samples"]
        if dense is not None:
            drift = dense["median_drift_rad"]
            print(
                f"{'':<38} {'  at M_mid':<13} {dense['samples_per_cycle']:>5} {'':>5} "
                f"{dense['entries']:>2}/{row['entries']:<2} {drift['1']:>9.1e} {drift['10']:>9.1e} "
                f"{'':>9} {dense['median_last_cycle_change_rad']:>9.1e} {'':>8} {'':>7} "
                f"{dense['median_length_ratio_pink_over_rik']:>7.3f} {'':>7} "
                f"{dense['median_cycle_ms']:>7.2f} "
                f"{dense['median_time_ratio_pink_cycle_over_rik']:>6.1f}"
            )


def main(argv: list[str] | None = None) -> None:
    """Run every case, print a table and write ``benchmarks/results/peers.json``."""
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--entries", type=int, default=10, help="entry configurations per case")
    parser.add_argument(
        "--long-entries", type=int, default=10, help="entries run for 100 cycles (others: 10)"
    )
    parser.add_argument("--repeats", type=int, default=3, help="timed rik_pin solves (best kept)")
    parser.add_argument(
        "--posture-cost", type=float, nargs="+", default=[1e-2], help="PostureTask costs"
    )
    parser.add_argument("--iterations", type=int, default=3, help="solve_ik steps per sample")
    parser.add_argument(
        "--settle",
        type=float,
        default=1.0,
        help="more steps on a sample only while its error is above this fraction of 1e-3 m",
    )
    parser.add_argument(
        "--first-samples", type=int, default=12, help="smallest M tried (then doubled)"
    )
    parser.add_argument("--max-samples", type=int, default=10_000, help="largest M tried")
    parser.add_argument("--solver", default="quadprog", help="QP solver of solve_ik")
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "peers.json")
    args = parser.parse_args(argv)
    if PINK_ERROR is not None:
        print(
            f"bench_peers needs pink and its QP solvers ({PINK_ERROR}): "
            'pip install "rik_pin[peers]"'
        )
        sys.exit(2)
    results = {}
    _print_header()
    for case in cases():
        row = run_case(case, args)
        results[case.name] = row
        _print_case(case.name, row)
    write_json_atomic(
        args.out,
        {
            "benchmark": "bench_peers",
            "tolerance_m": TOLERANCE,
            "settings": {
                "iterations_per_sample": args.iterations,
                "settle_m": args.settle * TOLERANCE,
                "stall_ratio": 0.9,
                "first_samples": args.first_samples,
                "dt": DT,
                "solver": args.solver,
                "posture_cost": args.posture_cost,
                "long_entries": args.long_entries,
                "max_samples": args.max_samples,
            },
            "versions": {
                "pink": getattr(pink, "__version__", None),
                "qpsolvers": getattr(qpsolvers, "__version__", None),
                "pinocchio": pin.__version__,
                "rik_pin": rk.__version__,
            },
            "machine": machine(),
            "cases": results,
        },
    )
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
