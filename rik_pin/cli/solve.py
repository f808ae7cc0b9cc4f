r"""Solve a repeatable-IK loop from many entry configurations and rank them by Q-loop length.

Any URDF arm (--urdf) or robot by name (--robot: pend3, pend5, arm22, or an
example-robot-data robot) works. Without --loop, a bundled arm runs its default task (pend3
the paper's Task 1 line from (2, 0.1) to (2, 0.6); pend5 a Task 3 line from (3.5, 0.1) to
(3.5, 1.1); arm22 the Task 4 line from (1, 0, 0.5) shifted by (0.5, 0.5, 0.5)) and any other
arm a 10 cm square in the tool's x-y plane at its ready posture.

Examples:
    rik-pin solve --robot pend5
    rik-pin solve --urdf urdf/pend3.urdf --loop rectangle --x0 1.5 0.1 \\
        --width 0.5 --height 1.0 --samples 50 --seed 3 --out results.json
    rik-pin solve --robot pend5 --select lhat --top 3
    rik-pin solve --robot pend5 --optimize lhat
    rik-pin solve --robot pend5 --view --html playback.html
    rik-pin solve --robot ur5 --loop circle --radius 0.05
    rik-pin solve --robot panda --task-space pose --loop line --delta 0.1 0 0
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from ..errors import InvalidOptionError, UnreachableLoopError
from ..kinematics import Arm
from ..loops import LoopFrame, LoopKind, LoopSpec, XLoop
from ..loops.spec import REQUIRED
from ..scores import EntryChoice, Score, Variant, choose_entries
from ..solver import (
    BandOptions,
    Problem,
    ReachReport,
    SolveRun,
    check_loop_reach,
    pendulum_grid,
    sample_entry_configurations,
    solve_all,
)
from ..study import DEFAULT_TOOL_LOOP, default_loop_checked
from .arguments import add_arm_arguments, add_backend_argument, arm_spec, run_guarded
from .trajectory import (
    add_trajectory_arguments,
    playback_of,
    print_timing_summary,
    table_order,
    time_run,
    timing_options,
    write_outputs,
    write_results,
)


def build_parser() -> argparse.ArgumentParser:
    """Command-line options, each with its unit."""
    parser = argparse.ArgumentParser(
        prog="rik-pin solve",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_arm_arguments(parser)
    loop = parser.add_argument_group("X-loop (default: the arm's default task)")
    loop.add_argument("--loop", choices=[k.value for k in REQUIRED], default=None, help="loop kind")
    loop.add_argument(
        "--x0",
        type=float,
        nargs="+",
        metavar="X",
        help="loop start x(0) [m]: line start, rectangle lower-left corner, "
        "parallelogram corner, point of the circle (csv: ignored)",
    )
    loop.add_argument(
        "--delta",
        type=float,
        nargs="+",
        metavar="D",
        help="line: displacement to the far end [m]; the loop goes out and back",
    )
    loop.add_argument("--width", type=float, help="rectangle: side along x [m]")
    loop.add_argument("--height", type=float, help="rectangle: side along y [m]")
    loop.add_argument(
        "--side1", type=float, nargs="+", metavar="D", help="parallelogram: first side [m]"
    )
    loop.add_argument(
        "--side2", type=float, nargs="+", metavar="D", help="parallelogram: second side [m]"
    )
    loop.add_argument("--radius", type=float, help="circle: radius [m] (center at x0 - radius e_x)")
    loop.add_argument("--csv", type=Path, help="csv: waypoint file, one point [m] per row")
    loop.add_argument(
        "--relative",
        action="store_true",
        help="give the loop in the tool frame at --q-start: it starts at the tool "
        "and --delta, --width/--height, --side1/--side2, --radius are along the "
        "tool's axes (pose: orientation held); default for --robot",
    )
    loop.add_argument(
        "--q-start",
        type=float,
        nargs="+",
        default=None,
        metavar="Q",
        help="start posture for --relative [rad per joint] (default: the robot's "
        "ready posture, else mid-range joints)",
    )
    loop.add_argument(
        "--allow-unreachable",
        action="store_true",
        help="solve a given loop even if the reach check finds part of it out of reach "
        "(IK residual above 1e-4 m inside the joint limits)",
    )
    entries = parser.add_argument_group("entry configurations")
    entries.add_argument(
        "--q0",
        type=float,
        nargs="+",
        metavar="Q",
        help="solve from this one entry configuration [rad] only; it must "
        "satisfy k(q0) = x(0) within --entry-tolerance",
    )
    entries.add_argument(
        "--samples",
        type=int,
        default=100,
        help="random entry configurations on the self-motion manifold (default: %(default)s)",
    )
    entries.add_argument(
        "--grid",
        type=float,
        default=None,
        metavar="DEG",
        help="planar pendula: use the grid of this step [deg] instead of random samples",
    )
    entries.add_argument(
        "--seed", type=int, default=0, help="seed of the sampling (default: %(default)s)"
    )
    choose = parser.add_argument_group("choosing the entry by score (before solving)")
    choose.add_argument(
        "--select",
        choices=[s.value for s in Score],
        default=None,
        metavar="SCORE",
        help=f"rank the entries by this score ({', '.join(s.value for s in Score)}) and "
        "solve only the best --top",
    )
    choose.add_argument(
        "--top", type=int, default=5, help="entries solved with --select (default: %(default)s)"
    )
    choose.add_argument(
        "--optimize",
        choices=[s.value for s in Score],
        default=None,
        metavar="SCORE",
        help="minimise this score over the self-motion manifold from the 3 "
        "best-scored entries and solve the loop from the optimum",
    )
    choose.add_argument(
        "--variant",
        choices=[v.value for v in Variant],
        default="band",
        help="score at q0 alone (q0), the mean with q_m, the first band step (0m, the paper's), "
        "or the mean over a coarse three-step band (band) (default: %(default)s)",
    )
    solver = parser.add_argument_group("solver")
    add_backend_argument(solver)
    solver.add_argument(
        "--tolerance",
        type=float,
        default=BandOptions().tolerance,
        help="largest tracking error [m] (default: %(default)s)",
    )
    solver.add_argument(
        "--entry-tolerance",
        type=float,
        default=BandOptions().entry_tolerance,
        help="largest ||k(q0) - x(0)|| [m] accepted for --q0 (default: %(default)s)",
    )
    solver.add_argument(
        "--max-nodes",
        type=int,
        default=BandOptions().max_nodes,
        help="node cap of one loop (default: %(default)s)",
    )
    solver.add_argument(
        "--faithful",
        action="store_true",
        help="the paper's plain Newton step (no cap on the step norm, joint limits ignored)",
    )
    solver.add_argument(
        "--ignore-limits",
        action="store_true",
        help="let the loop leave the joint limits, as the paper does",
    )
    output = parser.add_argument_group("output")
    output.add_argument("--out", type=Path, default=None, help="write every loop to this JSON file")
    output.add_argument(
        "--show",
        type=int,
        default=10,
        help="rows of the ranked table at each end (default: %(default)s)",
    )
    output.add_argument("--quiet", action="store_true", help="no progress bar")
    output.add_argument(
        "--view",
        action="store_true",
        help="play the shortest and longest Q-loops in a meshcat viewer on 127.0.0.1 until Ctrl-C",
    )
    output.add_argument(
        "--html",
        type=Path,
        default=None,
        help="write the same playback as one self-contained HTML file",
    )
    add_trajectory_arguments(parser)
    return parser


def _vector(values: list[float] | None) -> tuple[float, ...] | None:
    return None if values is None else tuple(values)


def loop_spec(args: argparse.Namespace, arm: Arm) -> LoopSpec | None:
    """The loop the options describe; None for the arm's default loop."""
    if args.loop is None and not args.relative:
        return None
    kind = LoopKind(args.loop or "rectangle")
    tool = args.relative or (args.x0 is None and kind is not LoopKind.CSV)
    sizes = {"width": args.width, "height": args.height}
    if args.loop is None:  # --relative alone: the 10 cm square
        sizes = {"width": args.width or 0.1, "height": args.height or 0.1}
    missing = [f"--{n}" for n in REQUIRED[kind] if sizes.get(n, getattr(args, n)) is None]
    if missing:  # name the options, not the spec's fields
        raise InvalidOptionError(f"--loop {kind.value} needs {' '.join(missing)}")
    return LoopSpec(
        kind,
        LoopFrame.TOOL if tool else LoopFrame.WORLD,
        start=None if tool else _vector(args.x0),
        delta=_vector(args.delta),
        side1=_vector(args.side1),
        side2=_vector(args.side2),
        radius=args.radius,
        csv=None if args.csv is None else str(args.csv),
        **sizes,
    )


def start_configuration(args: argparse.Namespace, arm: Arm) -> np.ndarray | None:
    """--q-start as a configuration, or None for the arm's start posture."""
    return None if args.q_start is None else arm.configuration_from_angles(args.q_start)


def build_checked_loop(
    args: argparse.Namespace, arm: Arm, joint_limits: bool = True
) -> tuple[XLoop, ReachReport | None, int]:
    """The X-loop from the options, the default loop's reach report and its halvings.

    The default loop is checked (and its tool-frame square halved until reachable) here;
    a given loop is checked by :func:`check_user_loop` once :class:`Problem` has validated
    its size, so its report is None.
    """
    q_start = start_configuration(args, arm)
    spec = loop_spec(args, arm)
    if spec is None:
        return default_loop_checked(arm, q_start, joint_limits=joint_limits)
    return spec.build(arm, q_start), None, 0


def report_default_reach(arm: Arm, report: ReachReport, halvings: int) -> None:
    """Print that the default square was shrunk (and why), or that it is still out of reach."""
    if halvings == 0 and report.reachable:
        return
    first = 100 * float(DEFAULT_TOOL_LOOP.width or 0.0)
    size = first * 0.5**halvings
    if report.reachable:
        print(
            f"default loop: the {first:g} cm square is out of reach of {arm.source or 'the arm'} "
            f"at its start posture; shrunk to a {size:g} cm square ({halvings} halving"
            f"{'s' if halvings != 1 else ''})"
        )
    else:
        print(
            f"warning: the default loop is out of reach even as a {size:g} cm square: "
            f"{report.message()}; solving it anyway",
            file=sys.stderr,
        )


def check_user_loop(
    args: argparse.Namespace, arm: Arm, loop: XLoop, joint_limits: bool = True
) -> ReachReport:
    """The reach report of a given loop.

    Raises:
        UnreachableLoopError: part of the loop is out of reach and --allow-unreachable
            is not given.
    """
    q_start = start_configuration(args, arm)
    report = check_loop_reach(arm, loop, q_start=q_start, joint_limits=joint_limits)
    if not report.reachable:
        if not args.allow_unreachable:
            raise UnreachableLoopError(
                f"{report.message()} (reach check in {report.seconds:.3f} s); choose a "
                "smaller or closer loop, or pass --allow-unreachable to solve it anyway"
            )
        print(
            f"warning: {report.message()}; solving it anyway (--allow-unreachable)",
            file=sys.stderr,
        )
    return report


def entry_configurations(args: argparse.Namespace, arm: Arm, loop: XLoop) -> np.ndarray:
    """Entry configurations from --q0, --grid or random sampling."""
    if args.q0 is not None:
        return arm.configuration_from_angles(args.q0)[None]
    if args.grid is not None:
        return pendulum_grid(arm, loop.start, args.grid)
    rng = np.random.default_rng(args.seed)
    return sample_entry_configurations(arm, loop.start, args.samples, rng).configurations


def report_choice(choice: EntryChoice) -> None:
    """What --select / --optimize chose."""
    ranking = choice.ranking
    if ranking is None:
        return
    print(
        f"scored {len(ranking.order)} entries by {ranking.score.value} "
        f"({ranking.variant.value}) in {choice.seconds:.3f} s"
    )
    for rank, index in enumerate(choice.kept if choice.kept is not None else []):
        print(f"  #{rank + 1}: entry {index}, {ranking.score.value} = {ranking.values[index]:.6g}")
    if choice.optimum is not None:
        print(
            f"optimised over the self-motion manifold in {choice.optimum.seconds:.3f} s: "
            f"{choice.optimum.message}"
        )
        print("candidate 0 is the optimised entry")


def print_table(
    run: SolveRun, show: int, times: np.ndarray | None = None, order: list[int] | None = None
) -> None:
    """Ranked table of the converged loops (by L, or ``order``), then the others.

    ``times`` adds the cycle time T [s] of each candidate (NaN where untimed).
    """
    order = run.ranking() if order is None else order
    t_head = f" {'T [s]':>8}" if times is not None else ""
    print(
        f"\n{'rank':>4} {'cand':>5} {'L [deg]':>9}{t_head} {'max err [m]':>12} {'nodes':>6}  status"
    )
    fastest = slowest = None
    if times is not None and np.isfinite(times).any():
        fastest, slowest = int(np.nanargmin(times)), int(np.nanargmax(times))
    rows: list[tuple[int, int] | None] = list(enumerate(order))
    if len(rows) > 2 * show:
        rows = rows[:show] + [None] + rows[-show:]
    for row in rows:
        if row is None:
            print(f"{'...':>4}")
            continue
        rank, index = row
        c = run.candidates[index]
        marks = [n for n, i in (("shortest", run.shortest), ("longest", run.longest)) if i == index]
        marks += [n for n, i in (("fastest", fastest), ("slowest", slowest)) if i == index]
        mark = f"  <- {', '.join(marks)}" if marks else ""
        t_cell = "" if times is None else f" {times[index]:>8.3f}"
        print(
            f"{rank + 1:>4} {index:>5} {c.length_deg:>9.2f}{t_cell} {c.max_error:>12.2e} "
            f"{c.node_count:>6}  {c.status.value}{mark}"
        )
    t_dash = "" if times is None else f" {'-':>8}"
    for index, c in enumerate(run.candidates):
        if not c.converged:
            print(
                f"{'-':>4} {index:>5} {'-':>9}{t_dash} {'-':>12} {c.node_count:>6}  "
                f"{c.status.value}: {c.message}"
            )
    print(f"\n{len(order)} of {len(run.candidates)} loops converged")


def band_options(args: argparse.Namespace) -> BandOptions:
    """Solver options from --tolerance, --max-nodes, --entry-tolerance, --faithful, ..."""
    make = BandOptions.faithful if args.faithful else BandOptions
    options = make(
        tolerance=args.tolerance, max_nodes=args.max_nodes, entry_tolerance=args.entry_tolerance
    )
    return options.without_limits() if args.ignore_limits else options


def run(args: argparse.Namespace) -> int:
    """The solve job."""
    arm = arm_spec(args).build()
    for note in arm.notes:
        print(f"note: {note}")
    options = band_options(args)
    timing = timing_options(args, arm)  # checked before any solving
    limits = options.newton.joint_limits
    loop, reach, halvings = build_checked_loop(args, arm, limits)
    problem = Problem(arm, loop, options)  # the loop's size and the crude reach bound
    if reach is None:
        reach = check_user_loop(args, arm, loop, limits)
    else:
        report_default_reach(arm, reach, halvings)
    entries = entry_configurations(args, arm, loop)
    if args.q0 is not None:
        entries = problem.entry(entries[0])[None]
    print(f"{arm}\nloop: {loop.record_kind} {loop.parameters()} (s_max = {loop.s_max:.4g} m)")
    print(
        f"reach check: {'within reach' if reach.reachable else 'out of reach'} at "
        f"{len(reach.s)} samples (largest IK residual {reach.worst:.2g} m) in "
        f"{reach.seconds:.3f} s"
    )
    print(f"{len(entries)} entry configurations; tolerance {options.tolerance:g} m")
    choice = choose_entries(
        arm, loop, entries, args.select, args.top, args.optimize, args.variant, options,
        backend=args.backend,
    )  # fmt: skip
    report_choice(choice)
    loops = solve_all(
        arm, loop, choice.entries, options, progress=not args.quiet, backend=args.backend
    )
    run = SolveRun(
        robot=arm.describe(),
        loop=loop.describe(),
        options=options.to_dict(),
        candidates=tuple(loops),
        seed=None if args.q0 is not None or args.grid is not None else args.seed,
    )
    times = time_run(arm, loop, run, timing, options, args.backend)
    durations = None if times is None else times.durations
    print_table(run, args.show, durations, table_order(run, times, args.rank_by))
    print_timing_summary(run, times)
    if args.out is not None:
        write_results(run, args.out, times)
        print(f"wrote {args.out}")
    code = write_outputs(args, arm, loop, run, times)
    if code or not (args.view or args.html):
        return code
    if run.shortest is None:
        print("error: no loop converged, nothing to play back", file=sys.stderr)
        return 1
    from ..viz import play_live, write_html  # meshcat only when playing

    played, timed = playback_of(run, times)  # real time along the timed cycles, if any
    if args.html is not None:
        write_html(args.html, arm, loop, played, timed=timed)
        print(f"wrote {args.html}")
    if args.view:
        play_live(arm, loop, played, timed=timed)
    return 0


def main(argv: list[str] | None = None) -> int:
    """Run the solve job; returns the process exit code."""
    args = build_parser().parse_args(argv)
    return run_guarded(lambda: run(args))
