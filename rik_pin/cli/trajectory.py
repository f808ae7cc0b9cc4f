"""``rik-pin solve`` options for timed trajectories: cycle times, ranking, export and plots.

:func:`add_trajectory_arguments` adds the option group; :func:`timing_options` checks it
(before any solving); :func:`time_run` times every converged candidate; :func:`write_outputs`
writes the trajectory file and the figure.
"""

from __future__ import annotations

import argparse
import sys
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np

from .._io import write_json_atomic
from ..errors import InvalidOptionError, MissingLimitError
from ..kinematics import Arm
from ..loops import XLoop
from ..solver import BandOptions, QLoop, SolveRun
from ..timing import (
    DEFAULT_RATE,
    CandidateTimes,
    CycleMode,
    TimedLoop,
    TimingLimits,
    TimingOptions,
    time_candidates,
)
from ..timing.trajectory import check_trajectory_suffix
from .checks import POSITIVE, Range, number, output_path, refuse_unused


class RankBy(str, Enum):
    """What the ranked table sorts by."""

    LENGTH = "length"
    TIME = "time"


#: Largest --rate [Hz].
MAX_RATE = 10_000.0


def add_trajectory_arguments(parser: argparse.ArgumentParser) -> None:
    """The "timed trajectory" option group of ``rik-pin solve``."""
    group = parser.add_argument_group(
        "timed trajectory (cycle time T of every converged loop, toppra within the limits)"
    )
    group.add_argument(
        "--trajectory",
        type=output_path,
        default=None,
        metavar="FILE",
        help="write the timed trajectory of --trajectory-candidate (default: the shortest "
        "cycle) to FILE: .csv (t, positions, velocities, accelerations) or .json (shaped "
        "like ROS trajectory_msgs/JointTrajectory)",
    )
    group.add_argument(
        "--trajectory-candidate",
        type=int,
        default=None,
        metavar="INDEX",
        help="candidate index exported by --trajectory (default: the shortest cycle time)",
    )
    group.add_argument(
        "--rate",
        type=number(Range(0.0, MAX_RATE, low_open=True)),
        default=None,
        metavar="HZ",
        help=f"sampling rate of --trajectory [Hz], in (0, {MAX_RATE:g}] (default: {DEFAULT_RATE})",
    )
    group.add_argument(
        "--plot",
        type=output_path,
        default=None,
        metavar="FILE.png",
        help="plot q(t), qd(t), qdd(t) of the shortest- and longest-time cycles with the "
        "limits, and the tip's path against the X-loop",
    )
    group.add_argument(
        "--cycle",
        choices=[m.value for m in CycleMode],
        default=None,
        help="stop: at rest at the entry each cycle; continuous: the seam speed carried from "
        f"one cycle into the next (default: {CycleMode.STOP.value})",
    )
    group.add_argument(
        "--accel-limit",
        type=POSITIVE,
        nargs="+",
        default=None,
        metavar="A",
        help="joint acceleration limit [rad/s^2], one value or one per joint (default: "
        "20 for pend3, pend5, arm22; panda's datasheet values; else 10)",
    )
    group.add_argument(
        "--velocity-limit",
        type=POSITIVE,
        nargs="+",
        default=None,
        metavar="V",
        help="joint velocity limit [rad/s], one value or one per joint (default: the URDF's)",
    )
    group.add_argument(
        "--velocity-scale",
        type=number(Range(0.0, 1.0, low_open=True)),
        default=None,
        metavar="F",
        help="fraction of the velocity limits used, in (0, 1] (default: 1)",
    )
    group.add_argument(
        "--rank-by",
        choices=[r.value for r in RankBy],
        default=RankBy.LENGTH.value,
        help="rank the table by Q-loop length L or by cycle time T (default: %(default)s)",
    )
    group.add_argument(
        "--no-timing",
        action="store_true",
        help="do not time the loops (no T column; not with --trajectory, --plot, --rank-by time)",
    )


def wants_timing(args: argparse.Namespace) -> bool:
    """Whether an output needs the cycle times (then a missing limit is an error)."""
    return args.trajectory is not None or args.plot is not None or args.rank_by == RankBy.TIME


def timing_options(args: argparse.Namespace, arm: Arm) -> TimingOptions | None:
    """The timing options of the arguments, checked against the arm; None with --no-timing.

    Raises:
        InvalidOptionError: an option with no effect, a negative --trajectory-candidate, a
            file suffix is wrong, or --no-timing is given with an output that needs the times
            (the ranges of --rate, the limits and --velocity-scale are argparse's).
        DimensionError: a per-joint limit has the wrong length.
        MissingLimitError: a joint has no velocity limit and an output needs the times.
    """
    if args.trajectory is None:
        refuse_unused(args, ["rate", "trajectory_candidate"], "without --trajectory")
    if args.no_timing:
        unused = ["cycle", "accel_limit", "velocity_limit", "velocity_scale"]
        refuse_unused(args, unused, "with --no-timing")
    if args.trajectory is not None:
        check_trajectory_suffix(args.trajectory)
    if args.plot is not None:
        check_trajectory_suffix(args.plot, (".png",))
    # --rate, the limits and --velocity-scale are range-checked by argparse (and the limits
    # and scale again by TimingOptions)
    scale = 1.0 if args.velocity_scale is None else args.velocity_scale
    index = args.trajectory_candidate
    if index is not None and index < 0:
        raise InvalidOptionError(f"--trajectory-candidate must be an index >= 0, got {index}")
    if args.no_timing:
        if wants_timing(args):
            raise InvalidOptionError(
                "--no-timing cannot be combined with --trajectory, --plot or --rank-by time"
            )
        return None
    options = TimingOptions(
        mode=CycleMode(args.cycle or CycleMode.STOP.value),
        acceleration=None if args.accel_limit is None else tuple(args.accel_limit),
        velocity=None if args.velocity_limit is None else tuple(args.velocity_limit),
        velocity_scale=scale,
    )
    try:
        TimingLimits.for_arm(arm, options)
    except MissingLimitError as exc:
        if wants_timing(args):
            raise
        print(f"note: loops not timed: {exc}", file=sys.stderr)
        return None
    return options


def time_run(
    arm: Arm, loop: XLoop, run: SolveRun, options: TimingOptions | None, band: BandOptions,
    backend: str,
) -> CandidateTimes | None:  # fmt: skip
    """The cycle of every converged candidate (None without timing options)."""
    if options is None:
        return None
    times = time_candidates(arm, loop, run.candidates, options, band, backend)
    for index, message in enumerate(times.messages):
        if message:
            print(f"warning: candidate {index} not timed: {message}", file=sys.stderr)
    excess = [c.smooth.limit_excess for c in times.loops if c is not None]
    outside = [e for e in excess if e > 0]
    if band.newton.joint_limits and outside:
        print(
            f"warning: the periodic splines of {len(outside)} of {len(excess)} timed loops "
            f"leave the joint position limits between nodes, by up to {max(outside):.2g} rad",
            file=sys.stderr,
        )
    return times


def table_order(run: SolveRun, times: CandidateTimes | None, rank_by: str) -> list[int]:
    """Converged candidates in table order: by L, or by T (untimed ones last, by L)."""
    order = run.ranking()
    if times is None or RankBy(rank_by) is RankBy.LENGTH:
        return order
    durations = times.durations
    return sorted(order, key=lambda i: (not np.isfinite(durations[i]), durations[i], i))


def timing_record(times: CandidateTimes) -> dict[str, Any]:
    """The ``timing`` record of a results file."""
    return {
        "options": times.options.to_dict(),
        "limits": times.limits.to_dict(),
        "fastest": times.fastest,
        "slowest": times.slowest,
    }


def write_results(run: SolveRun, path: Path, times: CandidateTimes | None) -> Path:
    """The results file, each candidate with its ``cycle_time`` [s] (null if untimed)."""
    if times is None:
        return run.write(path)
    record = run.to_dict()
    for candidate, duration in zip(record["candidates"], times.durations, strict=True):
        candidate["cycle_time"] = float(duration)
    record["timing"] = timing_record(times)
    return write_json_atomic(path, record)


def print_timing_summary(run: SolveRun, times: CandidateTimes | None) -> None:
    """Fastest and slowest cycles, and whether the shortest loop is the fastest."""
    if times is None or times.fastest is None or times.slowest is None:
        return
    T = times.durations
    fast, slow, shortest = times.fastest, times.slowest, run.shortest
    print(
        f"cycle time ({times.options.mode.value}): fastest T = {T[fast]:.3f} s (candidate "
        f"{fast}), slowest T = {T[slow]:.3f} s (candidate {slow}), "
        f"{100 * (1 - T[fast] / T[slow]):.1f}% faster"
    )
    if shortest is not None and np.isfinite(T[shortest]):
        same = "is also" if shortest == fast else "is not"
        print(
            f"the shortest loop (candidate {shortest}, T = {T[shortest]:.3f} s) {same} the "
            "fastest cycle"
        )


def write_outputs(
    args: argparse.Namespace, arm: Arm, loop: XLoop, run: SolveRun, times: CandidateTimes | None
) -> int:
    """--trajectory and --plot; returns the exit code (1 if nothing could be timed)."""
    if times is None or (args.trajectory is None and args.plot is None):
        return 0
    if times.fastest is None or times.slowest is None:
        print("error: no loop was timed, no trajectory to write", file=sys.stderr)
        return 1
    if args.trajectory is not None:
        index = times.fastest if args.trajectory_candidate is None else args.trajectory_candidate
        if index >= len(times.loops) or times.loops[index] is None:
            timed = [i for i, c in enumerate(times.loops) if c is not None]
            raise InvalidOptionError(
                f"--trajectory-candidate {index}: that candidate has no timed cycle; timed "
                f"candidates: {', '.join(map(str, timed))}"
            )
        chosen = times.loops[index]
        assert chosen is not None
        rate = DEFAULT_RATE if args.rate is None else args.rate
        trajectory = chosen.sample(rate)
        trajectory.write(args.trajectory)
        print(
            f"wrote {args.trajectory}: candidate {index}, T = {trajectory.duration:.3f} s, "
            f"{len(trajectory.t)} samples at {rate:g} Hz ({trajectory.mode.value})"
        )
    if args.plot is not None:
        from ..timing.plots import plot_cycles  # matplotlib only when plotting

        plot_cycles(args.plot, arm, loop, times, run)
        print(f"wrote {args.plot}")
    return 0


def playback_of(
    run: SolveRun, times: CandidateTimes | None
) -> tuple[list[tuple[str, QLoop]], list[TimedLoop] | None]:
    """What --view / --html play, and their timed cycles.

    The fastest and slowest cycles in real time, labelled with L and T; untimed, the
    shortest and longest loops evenly in s.
    """
    from ..viz import playback_entries, timed_playback_entries  # meshcat only when playing

    if times is not None and times.fastest is not None:
        entries, cycles = timed_playback_entries(run.candidates, times)
        return entries, cycles
    return playback_entries(run.candidates), None
