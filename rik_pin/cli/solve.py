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
import os
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..errors import InvalidOptionError, UnreachableLoopError
from ..kinematics import Arm, TaskMapKind
from ..loops import LoopFrame, LoopKind, LoopSpec, XLoop
from ..loops.spec import REQUIRED
from ..scores import EntryChoice, Score, Variant, choose_entries
from ..solver import (
    BandOptions,
    Problem,
    ReachReport,
    SolveRun,
    SweepInterrupted,
    check_loop_reach,
    pendulum_grid,
    sample_entry_configurations,
    solve_all,
)
from ..study import DEFAULT_TOOL_LOOP, default_loop_checked
from .arguments import (
    INTERRUPTED,
    NOT_CONVERGED,
    add_arm_arguments,
    add_backend_argument,
    arm_spec,
    run_guarded,
)
from .checks import (
    FINITE,
    MAX_NODES,
    MAX_SAMPLES,
    POSITIVE,
    Range,
    check_outputs,
    integer,
    joint_values,
    number,
    output_path,
    refuse_unused,
)
from .collisions import CollisionHook, add_collision_arguments, collision_spec
from .table import print_table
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

#: Defaults of the options whose absence matters (an option given with no effect is refused).
SAMPLES, SEED, TOP, VARIANT = 100, 0, 5, Variant.BAND
#: Loop options, and which loop kinds use them (x0: every kind in the world frame but csv).
LOOP_OPTIONS = ("x0", "delta", "width", "height", "side1", "side2", "radius", "csv", "close")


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
        type=FINITE,
        nargs="+",
        metavar="X",
        help="loop start x(0) [m]: line start, rectangle lower-left corner, "
        "parallelogram corner, point of the circle (csv: ignored)",
    )
    loop.add_argument(
        "--delta",
        type=FINITE,
        nargs="+",
        metavar="D",
        help="line: displacement to the far end [m]; the loop goes out and back",
    )
    loop.add_argument("--width", type=POSITIVE, help="rectangle: side along x [m]")
    loop.add_argument("--height", type=POSITIVE, help="rectangle: side along y [m]")
    loop.add_argument(
        "--side1", type=FINITE, nargs="+", metavar="D", help="parallelogram: first side [m]"
    )
    loop.add_argument(
        "--side2", type=FINITE, nargs="+", metavar="D", help="parallelogram: second side [m]"
    )
    loop.add_argument(
        "--radius", type=POSITIVE, help="circle: radius [m] (center at x0 - radius e_x)"
    )
    loop.add_argument(
        "--csv",
        type=Path,
        help="csv: waypoint file, one point [m] per row, the last row repeating the first",
    )
    loop.add_argument(
        "--close",
        action="store_true",
        help="csv: close an open waypoint path back to its first point (else an open path "
        "is an error)",
    )
    loop.add_argument(
        "--relative",
        action="store_true",
        help="give the loop in the tool frame at --q-start: it starts at the tool "
        "and --delta, --width/--height, --side1/--side2, --radius are along the "
        "tool's axes (pose: orientation held); default for --robot",
    )
    loop.add_argument(
        "--q-start",
        type=FINITE,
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
        type=FINITE,
        nargs="+",
        metavar="Q",
        help="solve from this one entry configuration [rad] only; it must "
        "satisfy k(q0) = x(0) within --entry-tolerance",
    )
    entries.add_argument(
        "--samples",
        type=integer(1, MAX_SAMPLES),
        default=None,
        help=f"random entry configurations on the self-motion manifold, 1 to {MAX_SAMPLES} "
        f"(default: {SAMPLES})",
    )
    entries.add_argument(
        "--grid",
        type=number(Range(0.0, 360.0, low_open=True)),
        default=None,
        metavar="DEG",
        help="planar pendula: use the grid of this step [deg] instead of random samples",
    )
    entries.add_argument(
        "--seed",
        type=integer(0),
        default=None,
        help=f"seed of the random sampling, >= 0 (default: {SEED})",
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
        "--top",
        type=integer(1),
        default=None,
        help=f"entries solved with --select (default: {TOP})",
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
        default=None,
        help="with --select or --optimize: score at q0 alone (q0), the mean with q_m, the first "
        "band step (0m, the paper's), or the mean over a coarse three-step band (band) "
        f"(default: {VARIANT.value})",
    )
    solver = parser.add_argument_group("solver")
    add_backend_argument(solver)
    solver.add_argument(
        "--tolerance",
        type=number(Range(0.0, 1.0, low_open=True)),
        default=BandOptions().tolerance,
        help="largest tracking error [m], in (0, 1] (default: %(default)s)",
    )
    solver.add_argument(
        "--entry-tolerance",
        type=number(Range(0.0, 1.0, low_open=True)),
        default=BandOptions().entry_tolerance,
        help="largest ||k(q0) - x(0)|| [m] accepted for --q0, in (0, 1] (default: %(default)s)",
    )
    solver.add_argument(
        "--max-nodes",
        type=integer(3, MAX_NODES),
        default=BandOptions().max_nodes,
        help=f"node cap of one loop, 3 to {MAX_NODES} (default: %(default)s)",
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
    add_collision_arguments(parser)
    output = parser.add_argument_group("output")
    output.add_argument(
        "--out", type=output_path, default=None, help="write every loop to this JSON file"
    )
    output.add_argument(
        "--show",
        type=integer(0),
        default=10,
        help="rows of the ranked table at each end, >= 0 (default: %(default)s)",
    )
    output.add_argument("--quiet", action="store_true", help="no progress bar")
    output.add_argument(
        "--view",
        action="store_true",
        help="play the shortest and longest Q-loops in a meshcat viewer on 127.0.0.1 until Ctrl-C",
    )
    output.add_argument(
        "--html",
        type=output_path,
        default=None,
        help="write the same playback as one self-contained HTML file",
    )
    add_trajectory_arguments(parser)
    return parser


def check_arguments(args: argparse.Namespace) -> None:
    """Refuse options that have no effect with the others given, before any work.

    Raises:
        InvalidOptionError: naming the option and the one it needs (or conflicts with).
    """
    kinds = ", ".join(k.value for k in REQUIRED)
    if args.loop is None:
        if args.relative:
            unused = [n for n in LOOP_OPTIONS if n not in ("width", "height")]
            refuse_unused(args, unused, "with --relative alone (a --width x --height rectangle)")
        else:
            refuse_unused(args, LOOP_OPTIONS, f"without --loop ({kinds})")
            refuse_unused(
                args, ["allow_unreachable"], "without --loop (the default loop is shrunk)"
            )
    else:
        kind = LoopKind(args.loop)
        uses = set(REQUIRED[kind])
        if kind is LoopKind.CSV:
            uses.add("close")
        elif not args.relative:
            uses.add("x0")
        refuse_unused(args, [n for n in LOOP_OPTIONS if n not in uses], f"with --loop {kind.value}")
    if args.q0 is not None:
        refuse_unused(args, ["samples", "grid", "seed"], "with --q0 (it is the one entry)")
    elif args.grid is not None:
        refuse_unused(args, ["samples", "seed"], "with --grid (the grid is not random)")
    if args.select is None:
        refuse_unused(args, ["top"], "without --select")
        if args.optimize is None:
            refuse_unused(args, ["variant"], "without --select or --optimize")
    if args.faithful:
        refuse_unused(args, ["ignore_limits"], "with --faithful (it ignores the limits already)")
    if args.robot is not None:
        refuse_unused(args, ["package_dir"], "with --robot (its meshes are found by name)")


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
        close=args.close,
        **sizes,
    )


def limits_on(args: argparse.Namespace) -> bool:
    """Whether the solver keeps the joint limits, as the band options built from args say."""
    return band_options(args).newton.joint_limits


def start_configuration(args: argparse.Namespace, arm: Arm) -> np.ndarray | None:
    """--q-start as a configuration (checked against the limits), or None for the default."""
    if args.q_start is None:
        return None
    return joint_values(arm, "--q-start", args.q_start, limits_on(args))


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
        return joint_values(arm, "--q0", args.q0, limits_on(args))[None]
    if args.grid is not None:
        return pendulum_grid(arm, loop.start, args.grid)
    rng = np.random.default_rng(SEED if args.seed is None else args.seed)
    count = SAMPLES if args.samples is None else args.samples
    progress = not args.quiet and count >= 1000  # a few seconds or more
    return sample_entry_configurations(
        arm, loop.start, count, rng, progress=progress
    ).configurations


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


def band_options(args: argparse.Namespace) -> BandOptions:
    """Solver options from --tolerance, --max-nodes, --entry-tolerance, --faithful, ..."""
    make = BandOptions.faithful if args.faithful else BandOptions
    options = make(
        tolerance=args.tolerance, max_nodes=args.max_nodes, entry_tolerance=args.entry_tolerance
    )
    return options.without_limits() if args.ignore_limits else options


def run(args: argparse.Namespace) -> int:
    """The solve job: exit code 0, or 1 when no loop converged or an output was not written.

    Every check of the options comes before the arm is loaded; on Ctrl-C the loops solved so
    far are written to --out and the exit code is 130.
    """
    check_arguments(args)
    check_outputs(
        {
            "--out": args.out,
            "--html": args.html,
            "--trajectory": args.trajectory,
            "--plot": args.plot,
        },  # fmt: skip
        {
            "--urdf": None if args.urdf is None else Path(args.urdf),
            "--csv": args.csv,
            "--obstacles": args.obstacles,
            "--srdf": args.srdf,
        },
    )
    collisions = collision_spec(args)  # bad collision options fail before any solving
    arm = arm_spec(args).build()
    check_arm_options(args, arm)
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
    hook = CollisionHook(collisions, arm, loop, options, args.backend) if collisions else None
    if hook:
        entries = hook.filter_entries(entries)
    choice = choose_entries(
        arm, loop, entries, args.select, args.top or TOP, args.optimize, args.variant or VARIANT,
        options, backend=args.backend,
    )  # fmt: skip
    report_choice(choice)
    interrupted = False
    try:
        loops = solve_all(
            arm, loop, choice.entries, options, progress=not args.quiet, backend=args.backend
        )
    except SweepInterrupted as stop:
        loops, interrupted = stop.finished, True
        print(
            f"\ninterrupted: {len(loops)} of {len(choice.entries)} loops were solved",
            file=sys.stderr,
        )
    run = SolveRun(
        robot=arm.describe(),
        loop=loop.describe(),
        options=options.to_dict(),
        candidates=hook.check(loops) if hook else tuple(loops),
        seed=None if args.q0 is not None or args.grid is not None else (args.seed or SEED),
        collisions=hook.record() if hook else None,
    )
    times = time_run(arm, loop, run, timing, options, args.backend)
    order = table_order(run, times, args.rank_by)
    if hook:
        label = "converged and collision-free"
        print_table(run, args.show, times, order, [hook.column()], converged=label)
    else:
        print_table(run, args.show, times, order)
    if hook:
        hook.print_summary(run)
    print_timing_summary(run, times)
    saved = args.out is None or save(args.out, "--out", lambda p: write_results(run, p, times))
    if interrupted:
        return INTERRUPTED
    if run.shortest is None:
        print(
            f"error: none of the {len(run.candidates)} loops converged"
            f"{' collision-free' if hook else ''} (statuses above); try other entries, a "
            "larger --max-nodes or a looser --tolerance",
            file=sys.stderr,
        )
        return NOT_CONVERGED
    code = write_outputs(args, arm, loop, run, times)
    if code:
        return code
    if args.html is not None or args.view:
        from ..viz import PlaybackOptions, play_live, write_html  # meshcat only when playing

        played, timed = playback_of(run, times)  # real time along the timed cycles, if any
        playback = hook.playback_options(played, run) if hook else PlaybackOptions()
        if args.html is not None:
            saved = (
                save(
                    args.html,
                    "--html",
                    lambda p: write_html(p, arm, loop, played, playback, timed=timed),
                )
                and saved
            )
        if args.view:
            play_live(arm, loop, played, playback, timed=timed)
    return 0 if saved else NOT_CONVERGED


def check_arm_options(args: argparse.Namespace, arm: Arm) -> None:
    """Options that need the arm: --orientation-weight only for a pose task map."""
    if arm.kind is not TaskMapKind.POSE:
        refuse_unused(
            args, ["orientation_weight"], f"with the {arm.kind.value} task map (pose only)"
        )


def save(path: Path, option: str, write: Callable[[Path], object]) -> bool:
    """Write an output; if that fails, write it to the temporary folder instead and say where.

    Returns:
        Whether ``path`` was written.
    """
    try:
        write(path)
    except OSError as exc:
        fallback = Path(tempfile.gettempdir()) / f"rik-pin-{os.getpid()}-{Path(path).name}"
        try:
            write(fallback)
            kept = f"written to {fallback} instead"
        except OSError:
            kept = "nothing could be saved"
        print(f"error: cannot write {option} {path} ({exc.strerror or exc}); {kept}",
              file=sys.stderr)  # fmt: skip
        return False
    print(f"wrote {path}")
    return True


def main(argv: list[str] | None = None) -> int:
    """Run the solve job; returns the process exit code."""
    args = build_parser().parse_args(argv)
    return run_guarded(lambda: run(args))
