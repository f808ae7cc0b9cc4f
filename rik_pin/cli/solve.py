r"""Solve a repeatable-IK loop from many entry configurations and rank them by Q-loop length.

Any URDF arm (--urdf) or robot by name (--robot: pend3, pend5, arm22, or an
example-robot-data robot) works. Without --loop, a bundled arm runs its default task (pend3
the paper's Task 1 line from (2, 0.1) to (2, 0.6); pend5 a Task 3 line from (3.5, 0.1) to
(3.5, 1.1); arm22 the Task 4 line from (1, 0, 0.5) shifted by (0.5, 0.5, 0.5)) and any other
arm a 10 cm square in the tool's x-y plane at its ready posture.

Examples:
    rik-pin solve --robot pend5
    rik-pin solve --urdf urdf/pend3.urdf --loop rectangle --x0 1.5 0.1 \\
        --width 0.5 --height 1.0 --samples 50 --seed 3 --out results.npz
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

from ..errors import InvalidOptionError
from ..job import (
    Choice,
    EntrySource,
    GivenEntries,
    GridEntries,
    JobResult,
    RankBy,
    SampledEntries,
    SolveJob,
    prepare_job,
    run_job,
)
from ..kinematics import TaskMapKind
from ..scores import Score, Variant
from ..solver import StopReason
from .arguments import INTERRUPTED, NOT_CONVERGED, arm_spec, run_guarded
from .checks import check_outputs, refuse_unused
from .codes import stopped_by
from .collisions import (
    clearance_column,
    collision_playback,
    collision_spec,
    print_collision_model,
    print_collision_summary,
    print_precheck,
)
from .report import print_choice, print_notes, print_setup
from .solve_options import SAMPLES, SEED, TOP, VARIANT, band_options, check_arguments, loop_spec
from .solve_options import build_parser as _build_parser
from .table import print_table
from .trajectory import (
    playback_of,
    print_timing_summary,
    report_timing,
    timing_options,
    wants_timing,
    write_outputs,
)

#: How the job's errors name its inputs on this command line.
OPTION_NAMES = {
    "entries": "--q0",
    "q_start": "--q-start",
    "allow_unreachable": "--allow-unreachable",
    "ignore_limits": "--ignore-limits",
}


def build_parser() -> argparse.ArgumentParser:
    """Command-line options, each with its unit."""
    return _build_parser(__doc__)


def job_of(args: argparse.Namespace) -> SolveJob:
    """The job the arguments describe (every check that needs no arm is made here).

    Raises:
        RikError: an option with no effect, a bad value or a missing input file.
    """
    check_arguments(args)
    if args.out is not None and Path(args.out).suffix != ".npz":
        raise InvalidOptionError(
            f"--out {args.out}: the results file is a .npz archive (numpy arrays with a JSON "
            "summary inside); give a name ending in .npz"
        )
    entries: EntrySource
    if args.q0 is not None:
        entries = GivenEntries(args.q0)
    elif args.grid is not None:
        entries = GridEntries(args.grid)
    else:
        entries = SampledEntries(
            SAMPLES if args.samples is None else args.samples,
            SEED if args.seed is None else args.seed,
        )
    choice = Choice(
        select=None if args.select is None else Score(args.select),
        top=(args.top or TOP) if args.select is not None else 0,
        optimize=None if args.optimize is None else Score(args.optimize),
        variant=Variant(args.variant) if args.variant else VARIANT,
    )
    timing = timing_options(args)
    job = SolveJob(
        arm=arm_spec(args),
        loop=loop_spec(args),
        q_start=None if args.q_start is None else tuple(args.q_start),
        allow_unreachable=args.allow_unreachable,
        entries=entries,
        choice=choice if choice.scores else Choice(),
        band=band_options(args),
        collisions=collision_spec(args),
        timing=timing,
        require_timing=wants_timing(args),
        rank_by=RankBy(args.rank_by),
    )
    job.check_files()
    return job


def run(args: argparse.Namespace) -> int:
    """The solve job: exit code 0, or 1 when no loop converged or an output was not written.

    Every check of the options comes before the arm is loaded; on Ctrl-C the loops solved so
    far are written to --out and the exit code is 130, as it is when Ctrl-C ends --view
    (128 + the signal for SIGTERM and SIGHUP).
    """
    outputs = {"--out": args.out, "--html": args.html, "--trajectory": args.trajectory}
    inputs = {"--csv": args.csv, "--obstacles": args.obstacles, "--srdf": args.srdf}
    check_outputs(
        {**outputs, "--plot": args.plot},
        {"--urdf": None if args.urdf is None else Path(args.urdf), **inputs},
    )
    job = job_of(args)
    setup = prepare_job(job, progress=not args.quiet, names=OPTION_NAMES)
    if setup.arm.kind is not TaskMapKind.POSE:
        kind = setup.arm.kind.value
        refuse_unused(args, ["orientation_weight"], f"with the {kind} task map (pose only)")
    print_setup(setup)
    result = run_job(setup, progress=not args.quiet)
    print_collision_model(result)
    print_precheck(result)
    print_choice(result)
    print_notes(result, setup)
    report_timing(result)
    checked = job.collisions is not None
    columns = [clearance_column(result)] if checked else []
    label = "converged and collision-free" if checked else "converged"
    print_table(result, args.show, columns, converged=label)
    if checked:
        print_collision_summary(result)
    print_timing_summary(result)
    saved = args.out is None or save(args.out, "--out", result.write)
    if result.interrupted:
        return INTERRUPTED
    if result.shortest is None:
        print(
            f"error: none of the {len(result.candidates)} loops converged"
            f"{' collision-free' if checked else ''} (statuses above); {hint(result)}",
            file=sys.stderr,
        )
        return NOT_CONVERGED
    code = write_outputs(args, setup.arm, result)
    if code:
        return code
    if args.html is not None or args.view:
        from ..viz import PlaybackOptions, play_live, write_html  # meshcat only when playing

        played, timed = playback_of(result)  # real time along the timed cycles, if any
        playback = collision_playback(result, played, PlaybackOptions())
        arm, loop = setup.arm, setup.loop
        if args.html is not None:
            write = lambda p: write_html(p, arm, loop, played, playback, timed=timed)  # noqa: E731
            saved = save(args.html, "--html", write) and saved
        if args.view:  # the results are written by now; Ctrl-C ends the viewer with 130
            stopped = play_live(arm, loop, played, playback, timed=timed)
            if stopped is not None:
                return stopped_by(stopped)
    return 0 if saved else NOT_CONVERGED


def hint(result: JobResult) -> str:
    """What to try when no loop converged, from why the loops stopped."""
    stops = {c.status for c in result.candidates}
    if stops == {StopReason.JOINT_LIMITS}:
        return (
            "every loop stopped at the joint limits: pass --ignore-limits to let the loops "
            "leave them (as the paper does), or choose a smaller loop"
        )
    if stops == {StopReason.COLLISION}:
        return "every loop collides: choose other entries, another loop or fewer obstacles"
    return "try other entries, a larger --max-nodes or a looser --tolerance"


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
