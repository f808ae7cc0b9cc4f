"""The options of ``rik-pin solve``: the parser, the checks across options, and the job's parts.

:func:`build_parser` declares every option with its unit and range; :func:`check_arguments`
refuses options that have no effect with the others given; :func:`loop_spec` and
:func:`band_options` read the loop and the band's options (the command's ``job_of`` reads
the rest).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import InvalidOptionError
from ..loops import LoopFrame, LoopKind, LoopSpec
from ..loops.spec import REQUIRED
from ..scores import Score, Variant
from ..solver import BandOptions
from .arguments import Parser, add_arm_arguments
from .checks import (
    FINITE,
    MAX_NODES,
    MAX_SAMPLES,
    POSITIVE,
    Range,
    integer,
    number,
    output_path,
    refuse_unused,
)
from .collisions import add_collision_arguments
from .trajectory import add_trajectory_arguments

#: Defaults of the options whose absence matters (an option given with no effect is refused).
SAMPLES, SEED, TOP, VARIANT = 100, 0, 5, Variant.BAND
#: Loop options, and which loop kinds use them (x0: every kind in the world frame but csv).
LOOP_OPTIONS = ("x0", "delta", "width", "height", "side1", "side2", "radius", "csv", "close")


def build_parser(description: str | None = None) -> argparse.ArgumentParser:
    """Command-line options, each with its unit (``description``: the help's text)."""
    parser = Parser(
        prog="rik-pin solve",
        description=description,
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
        help="the paper's band: plain Newton step (no cap on the step norm, joint limits "
        "ignored), no continuation, the dense tracking grid",
    )
    solver.add_argument(
        "--ignore-limits",
        action="store_true",
        help="let the loop leave the joint limits, as the paper does",
    )
    add_collision_arguments(parser)
    output = parser.add_argument_group("output")
    output.add_argument(
        "--out",
        type=output_path,
        default=None,
        help="write the result to this .npz file (every candidate's arrays, a JSON summary "
        "inside; rik_pin.JobResult.read loads it, numpy.load opens it)",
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
        refuse_unused(
            args, ["samples", "grid", "seed", "select", "top"], "with --q0 (it is the one entry)"
        )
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


def loop_spec(args: argparse.Namespace) -> LoopSpec | None:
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


def band_options(args: argparse.Namespace) -> BandOptions:
    """Solver options from --tolerance, --max-nodes, --entry-tolerance, --faithful, ..."""
    make = BandOptions.faithful if args.faithful else BandOptions
    options = make(
        tolerance=args.tolerance, max_nodes=args.max_nodes, entry_tolerance=args.entry_tolerance
    )
    return options.without_limits() if args.ignore_limits else options
