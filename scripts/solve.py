r"""Solve a repeatable-IK loop from many entry configurations and rank them by Q-loop length.

Any URDF arm (--urdf) or example-robot-data robot (--robot) works; for a robot the default
loop is a 10 cm square in the tool's x-y plane at its ready posture (--relative).

With only ``--urdf``, a bundled arm runs its default task: pend3 the paper's Task 1 line
from (2, 0.1) to (2, 0.6); pend5 a Task 3 line from (3.5, 0.1) to (3.5, 1.1); arm22 the
Task 4 line from (1, 0, 0.5) shifted by (0.5, 0.5, 0.5). Any other URDF gets a 0.2 m
out-and-back line along the second task axis from the tip position at mid-range joints.

Examples:
    python scripts/solve.py --urdf urdf/pend5.urdf
    python scripts/solve.py --urdf urdf/pend3.urdf --loop rectangle --x0 1.5 0.1 \\
        --width 0.5 --height 1.0 --samples 50 --seed 3 --out results.json
    python scripts/solve.py --urdf urdf/pend5.urdf --select lhat --top 3
    python scripts/solve.py --urdf urdf/pend5.urdf --optimize lhat
    python scripts/solve.py --urdf urdf/pend5.urdf --view --html playback.html
    python scripts/solve.py --robot ur5 --loop circle --radius 0.05
    python scripts/solve.py --robot panda --task-space pose --loop line --delta 0.1 0 0

"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import rik_pin as rk
from rik_pin.metrics import SCORES, VARIANTS
from rik_pin.playback import play_live, playback_entries, write_html
from rik_pin.select import optimize_entry, rank_candidates

LOOP_PARAMETERS = {
    "line": ("--delta",),
    "rectangle": ("--width", "--height"),
    "parallelogram": ("--side1", "--side2"),
    "circle": ("--radius",),
    "csv": ("--csv",),
}


def build_parser() -> argparse.ArgumentParser:
    """Command-line options, each with its unit."""
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    arm = parser.add_argument_group("arm")
    source = arm.add_mutually_exclusive_group()
    source.add_argument(
        "--urdf", default=None, help="URDF file of the arm (default: urdf/pend5.urdf)"
    )
    source.add_argument(
        "--robot",
        default=None,
        metavar="NAME",
        help="an example-robot-data robot by name (ur5, panda, kinova, z1, ...)",
    )
    arm.add_argument(
        "--package-dir",
        action="append",
        default=[],
        metavar="DIR",
        help="folder that package:// mesh paths of --urdf are relative to (repeatable)",
    )
    arm.add_argument(
        "--lock",
        nargs="+",
        default=None,
        metavar="JOINT[=VALUE]",
        help="joints to lock out of the arm, at VALUE [rad or m] or neutral "
        "(default: none; panda's fingers, z1's gripper)",
    )
    arm.add_argument(
        "--frame",
        default=None,
        help="tip frame name (default: the robot's tool frame, else the last frame)",
    )
    arm.add_argument(
        "--task-space",
        default=None,
        choices=sorted(rk.TASK_MAPS),
        help="task map: xy = planar position [m], xyz = 3-D position [m], pose = position and "
        "orientation (default: the bundled arm's, else xyz)",
    )
    arm.add_argument(
        "--orientation-weight",
        type=float,
        default=rk.ORIENTATION_WEIGHT,
        help="pose task map: metres one radian of orientation error counts for "
        "(default: %(default)s m/rad)",
    )
    loop = parser.add_argument_group("X-loop (default: the arm's default task)")
    loop.add_argument("--loop", choices=rk.LOOP_KINDS, default=None, help="loop kind")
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
        choices=SCORES,
        default=None,
        metavar="SCORE",
        help=f"rank the entries by this score ({', '.join(SCORES)}) and solve only the best --top",
    )
    choose.add_argument(
        "--top", type=int, default=5, help="entries solved with --select (default: %(default)s)"
    )
    choose.add_argument(
        "--optimize",
        choices=SCORES,
        default=None,
        metavar="SCORE",
        help="minimise this score over the self-motion manifold from the 3 "
        "best-scored entries and solve the loop from the optimum",
    )
    choose.add_argument(
        "--variant",
        choices=VARIANTS,
        default="band",
        help="score at q0 alone (q0), the mean with q_m, the first band step (0m, the paper's), "
        "or the mean over a coarse three-step band (band) (default: %(default)s)",
    )
    solver = parser.add_argument_group("solver")
    solver.add_argument(
        "--tolerance",
        type=float,
        default=rk.BandOptions().tolerance,
        help="largest tracking error [m] (default: %(default)s)",
    )
    solver.add_argument(
        "--entry-tolerance",
        type=float,
        default=rk.BandOptions().entry_tolerance,
        help="largest ||k(q0) - x(0)|| [m] accepted for --q0 (default: %(default)s)",
    )
    solver.add_argument(
        "--max-nodes",
        type=int,
        default=rk.BandOptions().max_nodes,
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
    return parser


def _default_task_space(urdf: Path) -> str:
    stem = urdf.stem
    if stem in rk.DEFAULT_TASKS:
        return rk.paper_task(rk.DEFAULT_TASKS[stem][0]).task_map
    return "xyz"


def build_arm(args: argparse.Namespace) -> rk.Arm:
    """The arm from --urdf / --robot, --frame, --task-space, --lock and --package-dir."""
    lock = None
    if args.lock is not None:
        lock = []
        for item in args.lock:
            name, _, value = item.partition("=")
            lock.append((name, float(value) if value else None))
        lock = tuple(lock)
    if args.robot is not None:
        spec = rk.ArmSpec(
            robot=args.robot,
            frame=args.frame,
            task=args.task_space or "xyz",
            lock=lock,
            orientation_weight=args.orientation_weight,
        )
    else:
        urdf = args.urdf or "urdf/pend5.urdf"
        spec = rk.ArmSpec(
            urdf=urdf,
            frame=args.frame,
            task=args.task_space or _default_task_space(Path(urdf)),
            package_dirs=tuple(args.package_dir),
            lock=lock or (),
            orientation_weight=args.orientation_weight,
        )
    return spec.build()


def build_loop(args: argparse.Namespace, arm: rk.Arm) -> rk.XLoop:
    """The X-loop from the options (or the arm's default task)."""
    urdf = Path(args.urdf or "urdf/pend5.urdf")
    stem = urdf.stem
    default_paper = (
        args.robot is None and stem in rk.DEFAULT_TASKS and arm.task == _default_task_space(urdf)
    )
    if args.loop is None and default_paper and not args.relative:
        number, R = rk.DEFAULT_TASKS[stem]
        return rk.paper_task(number).loop(R)
    if (
        args.relative
        or args.loop is None
        or arm.task == "pose"
        or (args.x0 is None and args.loop != "csv")
    ):
        return relative_loop(args, arm)
    missing = [flag for flag in LOOP_PARAMETERS[args.loop] if getattr(args, flag[2:]) is None]
    if missing:
        raise rk.InvalidLoopError(f"--loop {args.loop} needs {' '.join(missing)}")
    if args.loop == "line":
        return rk.line(args.x0, args.delta)
    if args.loop == "rectangle":
        return rk.rectangle(args.x0, args.width, args.height)
    if args.loop == "parallelogram":
        return rk.parallelogram(args.x0, args.side1, args.side2)
    if args.loop == "circle":
        return rk.circle(args.x0, args.radius)
    return rk.waypoints_csv(args.csv)


def relative_loop(args: argparse.Namespace, arm: rk.Arm) -> rk.XLoop:
    """A loop in the tool frame at the start posture (default: a 10 cm square)."""
    kind = args.loop or "rectangle"
    if kind == "csv":
        raise rk.InvalidLoopError(
            "--relative takes line, rectangle, parallelogram or circle, not csv"
        )
    if args.loop is None:
        args.width = args.width or 0.1
        args.height = args.height or 0.1
    missing = [flag for flag in LOOP_PARAMETERS[kind] if getattr(args, flag[2:]) is None]
    if missing:
        raise rk.InvalidLoopError(f"--loop {kind} --relative needs {' '.join(missing)}")
    q_start = None
    if args.q_start is not None:
        q_start = arm.configuration_from_angles(np.array(args.q_start))
    parameters = {flag[2:]: getattr(args, flag[2:]) for flag in LOOP_PARAMETERS[kind]}
    return rk.tool_loop(arm, kind, q_start, **parameters)


def entry_configurations(args: argparse.Namespace, arm: rk.Arm, loop: rk.XLoop) -> np.ndarray:
    """Entry configurations from --q0, --grid or random sampling."""
    if args.q0 is not None:
        return np.array([arm.configuration_from_angles(np.array(args.q0))])
    if args.grid is not None:
        return rk.pendulum_grid(arm, loop.start, args.grid)
    rng = np.random.default_rng(args.seed)
    return rk.sample_entry_configurations(arm, loop.start, args.samples, rng).configurations


def choose_entries(
    args: argparse.Namespace, arm: rk.Arm, loop: rk.XLoop, entries: np.ndarray, options
) -> np.ndarray:
    """Apply --select and --optimize to the entries.

    --select keeps the --top best-scored entries; --optimize puts the optimised entry first
    (alone, or in front of the selected ones).
    """
    if args.select is None and args.optimize is None:
        return entries
    score = args.select or args.optimize
    start = time.perf_counter()
    order, scores = rank_candidates(arm, loop, entries, score, args.variant, options)
    print(
        f"scored {len(entries)} entries by {score} ({args.variant}) in "
        f"{time.perf_counter() - start:.3f} s"
    )
    if args.select is not None:
        kept = order[: args.top]
        for rank, index in enumerate(kept):
            print(f"  #{rank + 1}: entry {index}, {score} = {scores[index]:.6g}")
        entries = entries[kept]
    if args.optimize is not None:
        starts = entries[:3] if args.select is not None else entries[order[:3]]
        optimum = optimize_entry(arm, loop, starts, args.optimize, args.variant, options)
        print(
            f"optimised over the self-motion manifold in {optimum.seconds:.3f} s: {optimum.message}"
        )
        kept = entries if args.select is not None else np.zeros((0, arm.nq))
        entries = np.vstack([optimum.q0[None], kept])
        print("candidate 0 is the optimised entry")
    return entries


def print_table(run: rk.SolveRun, show: int) -> None:
    """Ranked table of the converged loops, then the others."""
    order = run.ranking()
    print(f"\n{'rank':>4} {'cand':>5} {'L [deg]':>9} {'max err [m]':>12} {'nodes':>6}  status")
    rows = list(enumerate(order))
    if len(rows) > 2 * show:
        rows = rows[:show] + [None] + rows[-show:]
    for row in rows:
        if row is None:
            print(f"{'...':>4}")
            continue
        rank, index = row
        c = run.candidates[index]
        mark = (
            "  <- shortest"
            if index == run.shortest
            else "  <- longest"
            if index == run.longest
            else ""
        )
        print(
            f"{rank + 1:>4} {index:>5} {c.length_deg:>9.2f} {c.max_error:>12.2e} "
            f"{c.node_count:>6}  "
            f"{c.status.value}{mark}"
        )
    others = [i for i, c in enumerate(run.candidates) if not c.converged]
    for index in others:
        c = run.candidates[index]
        print(
            f"{'-':>4} {index:>5} {'-':>9} {'-':>12} {c.node_count:>6}  "
            f"{c.status.value}: {c.message}"
        )
    print(f"\n{len(order)} of {len(run.candidates)} loops converged")


def main(argv: list[str] | None = None) -> int:
    """Run the solve job; returns the process exit code."""
    args = build_parser().parse_args(argv)
    try:
        arm = build_arm(args)
        loop = build_loop(args, arm)
        options = (rk.BandOptions.faithful if args.faithful else rk.BandOptions)(
            tolerance=args.tolerance, max_nodes=args.max_nodes, entry_tolerance=args.entry_tolerance
        )
        if args.ignore_limits:
            options = options.without_limits()
        entries = entry_configurations(args, arm, loop)
        if args.q0 is not None:
            entries = np.array([rk.check_entry(arm, loop, entries[0], options)])
        print(f"{arm}\nloop: {loop.kind} {loop.parameters()} (s_max = {loop.s_max:.4g} m)")
        print(f"{len(entries)} entry configurations; tolerance {options.tolerance:g} m")
        entries = choose_entries(args, arm, loop, entries, options)
        loops = rk.solve_all(arm, loop, entries, options, progress=not args.quiet)
    except rk.RikError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    run = rk.SolveRun(
        robot=arm.describe(),
        loop=loop.describe(),
        options=options.to_dict(),
        candidates=tuple(loops),
        seed=None if args.q0 is not None or args.grid is not None else args.seed,
    )
    print_table(run, args.show)
    if args.out is not None:
        run.write(args.out)
        print(f"wrote {args.out}")
    if (args.view or args.html) and run.shortest is not None:
        entries = playback_entries(run.candidates)
        if args.html is not None:
            write_html(args.html, arm, loop, entries)
            print(f"wrote {args.html}")
        if args.view:
            play_live(arm, loop, entries)
    elif args.view or args.html:
        print("error: no loop converged, nothing to play back", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
