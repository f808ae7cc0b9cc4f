"""``rik-pin solve`` options for timed trajectories: cycle times, ranking, export and plots.

:func:`add_trajectory_arguments` adds the option group; :func:`timing_options` reads it
(before any solving) into the job's timing options; :func:`print_timing_summary`,
:func:`write_outputs` and :func:`playback_of` read a job's result.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from ..errors import InvalidOptionError
from ..job import JobResult, RankBy
from ..kinematics import Arm
from ..solver import QLoop
from ..timing import (
    DEFAULT_RATE,
    CycleMode,
    TimedLoop,
    TimingOptions,
)
from ..timing.trajectory import check_trajectory_suffix, meta_path
from .checks import POSITIVE, Range, number, output_path, refuse_unused

#: Largest --rate [Hz].
MAX_RATE = 10_000.0


def add_trajectory_arguments(parser: argparse.ArgumentParser) -> None:
    """The "timed trajectory" option group of ``rik-pin solve``."""
    group = parser.add_argument_group(
        "timed trajectory (cycle time T of every converged loop: time-optimal within the limits, "
        "by the native TOPP-RA)"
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
        "--jerk-limits",
        action="store_true",
        help="time within joint jerk limits too: the arm's defaults (panda: Franka's "
        "datasheet), or --jerk-limit",
    )
    group.add_argument(
        "--jerk-limit",
        type=POSITIVE,
        nargs="+",
        default=None,
        metavar="J",
        help="joint jerk limit [rad/s^3], one value or one per joint (implies --jerk-limits)",
    )
    group.add_argument(
        "--torque-limits",
        action="store_true",
        help="time within the joint torque limits too (the URDF's effort limits; inverse "
        "dynamics by Pinocchio's RNEA)",
    )
    group.add_argument(
        "--effort-limit",
        type=effort_pair,
        nargs="+",
        default=None,
        metavar="J=V",
        help="torque limit [N m, N for a prismatic joint] of joint J instead of the URDF's; "
        "repeatable pairs (needs --torque-limits)",
    )
    group.add_argument(
        "--payload",
        type=POSITIVE,
        default=None,
        metavar="KG",
        help="a point mass [kg] at the tool frame for the torques (needs --torque-limits)",
    )
    group.add_argument(
        "--torque-margin",
        type=float,
        default=None,
        metavar="F",
        help="fraction in [0, 1) of each effort limit kept free for the controller's feedback "
        "(the cycle is timed within (1 - F) of the effort; needs --torque-limits)",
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


def effort_pair(text: str) -> tuple[str, float]:
    """An argparse ``type`` for ``J=V``: a joint name and a positive finite torque [N m]."""
    name, sep, value = text.partition("=")
    if not sep or not name.strip():
        raise argparse.ArgumentTypeError(f"{text!r} is not JOINT=VALUE (e.g. joint2=40)")
    try:
        return name.strip(), float(POSITIVE(value))
    except argparse.ArgumentTypeError as exc:
        raise argparse.ArgumentTypeError(f"{name.strip()}: {exc}") from None


def wants_timing(args: argparse.Namespace) -> bool:
    """Whether an output needs the cycle times (then a missing limit is an error)."""
    return args.trajectory is not None or args.plot is not None or args.rank_by == RankBy.TIME


def timing_options(args: argparse.Namespace) -> TimingOptions | None:
    """The timing options of the arguments; None with --no-timing.

    Whether the arm has the limits is the job's check (a missing velocity limit is an error
    when an output needs the times, :func:`wants_timing`, else the loops go untimed).

    Raises:
        InvalidOptionError: an option with no effect, a negative --trajectory-candidate, a
            file suffix is wrong, or --no-timing is given with an output that needs the times
            (the ranges of --rate, the limits and --velocity-scale are argparse's).
    """
    if args.trajectory is None:
        refuse_unused(args, ["rate", "trajectory_candidate"], "without --trajectory")
    if args.no_timing:
        unused = ["cycle", "accel_limit", "velocity_limit", "velocity_scale"]
        unused += ["torque_limits", "effort_limit", "payload", "torque_margin"]
        unused += ["jerk_limits", "jerk_limit"]
        refuse_unused(args, unused, "with --no-timing")
    if not args.torque_limits:
        refuse_unused(args, ["effort_limit", "payload", "torque_margin"], "without --torque-limits")
    if args.trajectory is not None:
        check_trajectory_suffix(args.trajectory)
    if args.plot is not None:
        check_trajectory_suffix(args.plot, (".png",))
    index = args.trajectory_candidate
    if index is not None and index < 0:
        raise InvalidOptionError(f"--trajectory-candidate must be an index >= 0, got {index}")
    if args.no_timing:
        if wants_timing(args):
            raise InvalidOptionError(
                "--no-timing cannot be combined with --trajectory, --plot or --rank-by time"
            )
        return None
    return TimingOptions(
        mode=CycleMode(args.cycle or CycleMode.STOP.value),
        acceleration=None if args.accel_limit is None else tuple(args.accel_limit),
        velocity=None if args.velocity_limit is None else tuple(args.velocity_limit),
        velocity_scale=1.0 if args.velocity_scale is None else args.velocity_scale,
        torque_limits=bool(args.torque_limits),
        effort=None if args.effort_limit is None else tuple(args.effort_limit),
        payload=0.0 if args.payload is None else args.payload,
        torque_margin=0.0 if args.torque_margin is None else args.torque_margin,
        jerk_limits=bool(args.jerk_limits),
        jerk=None if args.jerk_limit is None else tuple(args.jerk_limit),
    )


def report_timing(result: JobResult) -> None:
    """Warnings: candidates that could not be timed, splines outside the position limits.

    A reason shared by several candidates (``interrupted (Ctrl-C)`` after a Ctrl-C while
    timing) is one line with their count, not one line per candidate.
    """
    untimed: dict[str, list[int]] = {}
    for index, message in enumerate(result.timing_messages):
        if message:
            untimed.setdefault(message.removeprefix("not timed: "), []).append(index)
    for message, indices in untimed.items():
        which = f"candidate {indices[0]}" if len(indices) == 1 else f"{len(indices)} candidates"
        print(f"warning: {which} not timed: {message}", file=sys.stderr)
    excess = [c.smooth.limit_excess for c in result.cycles if c is not None]
    outside = [e for e in excess if e > 0]
    if result.job.band.newton.joint_limits and outside:
        print(
            f"warning: the periodic splines of {len(outside)} of {len(excess)} timed loops "
            f"leave the joint position limits between nodes, by up to {max(outside):.2g} rad",
            file=sys.stderr,
        )


def print_timing_summary(result: JobResult) -> None:
    """Fastest and slowest cycles, and whether the shortest loop is the fastest."""
    fast, slow, shortest = result.fastest, result.slowest, result.shortest
    if result.job.timing is None or fast is None or slow is None:
        return
    T = result.cycle_times
    print(
        f"cycle time ({result.job.timing.mode.value}): fastest T = {T[fast]:.3f} s (candidate "
        f"{fast}), slowest T = {T[slow]:.3f} s (candidate {slow}), "
        f"{100 * (1 - T[fast] / T[slow]):.1f}% faster"
    )
    cycle = result.cycles[fast] if len(result.cycles) > fast else None
    free = None if cycle is None else cycle.timed.jerk_free_duration
    if free is not None:
        print(
            f"the fastest cycle is jerk-limited: T = {T[fast]:.3f} s against {free:.3f} s "
            f"without jerk limits ({T[fast] / free:.3f}x)"
        )
    if len(result.bindings) == len(T):
        for name, index in (("fastest", fast), ("slowest", slow)):
            binding = result.bindings[index]
            if binding is not None:
                print(f"the {name} cycle is bound by {binding.describe()}")
    if shortest is not None and np.isfinite(T[shortest]):
        same = "is also" if shortest == fast else "is not"
        print(
            f"the shortest loop (candidate {shortest}, T = {T[shortest]:.3f} s) {same} the "
            "fastest cycle"
        )


def write_outputs(args: argparse.Namespace, arm: Arm, result: JobResult) -> int:
    """--trajectory and --plot; returns the exit code (1 if nothing could be timed)."""
    times = result.candidate_times()
    if times is None or (args.trajectory is None and args.plot is None):
        return 0
    if result.fastest is None or result.slowest is None:
        print("error: no loop was timed, no trajectory to write", file=sys.stderr)
        return 1
    if args.trajectory is not None:
        index = result.fastest if args.trajectory_candidate is None else args.trajectory_candidate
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
        if args.trajectory.suffix.lower() == ".csv":
            print(f"wrote {meta_path(args.trajectory)}: its metadata")
    if args.plot is not None:
        from ..timing.plots import plot_cycles  # matplotlib only when plotting

        plot_cycles(args.plot, arm, result.loop, times, result.candidates)
        print(f"wrote {args.plot}")
    return 0


def playback_of(result: JobResult) -> tuple[list[tuple[str, QLoop]], list[TimedLoop] | None]:
    """What --view / --html play, and their timed cycles.

    The fastest and slowest cycles in real time, labelled with L and T; untimed, the
    shortest and longest loops evenly in s.
    """
    from ..viz import playback_entries, timed_playback_entries  # meshcat only when playing

    times = result.candidate_times()
    if times is not None and result.fastest is not None:
        entries, cycles = timed_playback_entries(result.candidates, times)
        return entries, cycles
    return playback_entries(result.candidates), None
