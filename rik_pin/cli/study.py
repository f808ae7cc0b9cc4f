"""Run the paper's correlation study (Tasks 1 to 5, Table 1) or a study of any arm.

The report and its data are written under --out.

Outputs under --out: candidates.csv, summary.json, figures/*.png and report.md (schema in
rik_pin/study/report.py); finished units are kept in <out>/units/, so an interrupted run
resumes.

Examples:
    rik-pin study --task 1 --out study
    rik-pin study --table1 --jobs 2
    rik-pin study --all --out study
    rik-pin study --all --scheduler tcp://127.0.0.1:8786
    rik-pin study --robot ur5 --loop rectangle --R 0.05 0.1 0.2 --out study-ur5
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from concurrent.futures import Executor
from pathlib import Path

from ..errors import InvalidOptionError
from ..kinematics import ArmSpec, TaskMapKind
from ..loops import TOOL_KINDS, LoopKind
from ..study import (
    CustomTask,
    StudyOptions,
    StudyTask,
    all_tasks,
    failed_units,
    resolve_task,
    run_sweep,
    study_units,
    worker_pool,
    write_outputs,
)
from ..study.report import loop_counts
from ..timing import TimingOptions
from .arguments import NOT_CONVERGED, Parser, parse_lock, run_guarded
from .checks import (
    MAX_SAMPLES,
    Range,
    check_output_folder,
    integer,
    number,
    output_path,
    refuse_unused,
)
from .collisions import (
    add_collision_arguments,
    collision_spec,
    report_study_collisions,
    study_collisions,
)

#: Default worker processes.
JOBS = 2
#: Options of a study of any arm, and the paper's grid and sample options.
CUSTOM_OPTIONS = ("task_space", "frame", "lock", "loop", "samples")
PAPER_OPTIONS = ("pend3_grid", "pend5_grid", "arm22_samples")
#: The folders the study writes under --out (probed with it when they exist).
STUDY_SUBFOLDERS = ("units", "figures")


def build_parser() -> argparse.ArgumentParser:
    """Command-line options."""
    parser = Parser(
        prog="rik-pin study",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    which = parser.add_mutually_exclusive_group(required=True)
    which.add_argument(
        "--task",
        type=int,
        choices=[1, 2, 3, 4, 5],
        action="append",
        help="a paper task (repeatable)",
    )
    which.add_argument("--table1", action="store_true", help="the paper's Table 1")
    which.add_argument("--all", action="store_true", help="Tasks 1 to 5 and Table 1")
    which.add_argument(
        "--robot",
        default=None,
        metavar="NAME",
        help="study an example-robot-data arm instead (ur5, panda, ...)",
    )
    which.add_argument("--urdf", default=None, help="study the arm of this URDF file instead")
    custom = parser.add_argument_group("any arm (--robot or --urdf)")
    custom.add_argument(
        "--task-space",
        choices=[k.value for k in TaskMapKind],
        default=None,
        help="task map (default: xyz)",
    )
    custom.add_argument("--frame", default=None, help="tool frame (default: the robot's)")
    custom.add_argument(
        "--lock",
        nargs="+",
        default=None,
        metavar="JOINT",
        help="joints to lock at neutral (default: the robot's, e.g. panda's fingers)",
    )
    custom.add_argument(
        "--loop",
        choices=[k.value for k in TOOL_KINDS],
        default=None,
        help="loop in the tool frame at the ready posture, of size R (default: rectangle)",
    )
    custom.add_argument(
        "--samples",
        type=integer(1, MAX_SAMPLES),
        default=None,
        help=f"random entry configurations per R, 1 to {MAX_SAMPLES} (default: 200)",
    )
    parser.add_argument(
        "--R",
        type=number(Range(0.0, 100.0, low_open=True)),
        nargs="+",
        default=None,
        help="only these values of the task parameter R [m] (any arm: the loop sizes, "
        "default 0.05 0.1 0.2)",
    )
    parser.add_argument(
        "--out",
        type=output_path,
        default=Path("study"),
        help="output folder (default: %(default)s)",
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="run again (and replace) units that --out holds from other parameters, instead "
        "of refusing to mix them",
    )
    parser.add_argument(
        "--jobs",
        type=integer(1, 256),
        default=None,
        help=f"worker processes, 1 to 256 (default: {JOBS})",
    )
    parser.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on a Dask cluster at this address instead of local processes "
        "(needs the 'dask' extra)",
    )
    parser.add_argument(
        "--pend3-grid",
        type=number(Range(0.0, 360.0, low_open=True)),
        default=None,
        help=f"pend3 grid step [deg] (default: {StudyOptions().pend3_grid_deg})",
    )
    parser.add_argument(
        "--pend5-grid",
        type=number(Range(0.0, 360.0, low_open=True)),
        default=None,
        help=f"pend5 grid step [deg] (default: {StudyOptions().pend5_grid_deg})",
    )
    parser.add_argument(
        "--arm22-samples",
        type=integer(1, MAX_SAMPLES),
        default=None,
        help=f"arm22 random entries per R (default: {StudyOptions().arm22_samples})",
    )
    parser.add_argument(
        "--seed",
        type=integer(0),
        default=0,
        help="seed of the random sampling, >= 0 (default: %(default)s)",
    )
    parser.add_argument(
        "--timing",
        action="store_true",
        help="time every converged loop's cycle (the native TOPP-RA within the URDF velocity "
        "limits and the default acceleration limits; a few ms per loop): cycle_time in "
        "candidates.csv and T in the report",
    )
    add_collision_arguments(parser)
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    return parser


def _executor(address: str | None) -> Executor | None:
    if not address:
        return None
    try:
        from distributed import Client
    except ImportError:
        raise InvalidOptionError("--scheduler needs dask: pip install 'rik_pin[dask]'") from None
    try:
        return Client(address, timeout=SCHEDULER_TIMEOUT).get_executor()
    except (OSError, TimeoutError, ValueError) as exc:
        raise InvalidOptionError(
            f"--scheduler {address}: cannot reach a Dask scheduler there within "
            f"{SCHEDULER_TIMEOUT} ({type(exc).__name__}: {exc})"
        ) from None


#: How long to wait for a Dask scheduler.
SCHEDULER_TIMEOUT = "10s"


def check_arguments(args: argparse.Namespace) -> None:
    """Refuse options with no effect, and an --out that cannot be written, before any work."""
    custom = bool(args.robot or args.urdf)
    if custom:
        refuse_unused(args, PAPER_OPTIONS, "with --robot/--urdf")
    else:
        refuse_unused(args, CUSTOM_OPTIONS, "without --robot or --urdf (the paper's arms)")
    if args.scheduler:
        refuse_unused(args, ["jobs"], "with --scheduler (the cluster has its workers)")
    check_output_folder("--out", args.out, STUDY_SUBFOLDERS)


def run(args: argparse.Namespace, argv: list[str]) -> int:
    """The study job."""
    check_arguments(args)
    collisions = collision_spec(args)
    custom: dict[int, StudyTask] = {}
    R_filter = args.R
    if args.robot or args.urdf:
        lock = parse_lock(args.lock)
        spec = ArmSpec(
            robot=args.robot,
            urdf=args.urdf,
            frame=args.frame,
            task_map=TaskMapKind(args.task_space or TaskMapKind.XYZ.value),
            lock=lock if args.robot else (lock or ()),
        )
        arm = spec.build()  # a bad robot, URDF, frame or lock is an error here, not in every unit
        collisions = study_collisions(collisions, arm)
        task = CustomTask(
            spec,
            kind=LoopKind(args.loop or LoopKind.RECTANGLE.value),
            r_values=tuple(args.R or (0.05, 0.1, 0.2)),
            samples=args.samples or CustomTask.samples,
            seed=args.seed,
        )
        custom = {task.number: task}
        tasks: list[int | StudyTask] = [task]
        R_filter = None
    else:
        collisions = study_collisions(collisions, None)
        tasks = list(all_tasks() if args.all else [0] if args.table1 else args.task)
    units = study_units(tasks)
    if R_filter is not None:
        wanted = {round(r, 6) for r in R_filter}
        units = [(t, R) for t, R in units if round(R, 6) in wanted]
        if not units:
            valid = sorted({R for t in tasks for R in resolve_task(t).r_values})
            raise InvalidOptionError(f"no unit has R in {sorted(wanted)}; valid R: {valid}")
    paper = {"pend3_grid_deg": args.pend3_grid, "pend5_grid_deg": args.pend5_grid,
             "arm22_samples": args.arm22_samples}  # fmt: skip
    options = StudyOptions(
        **{name: value for name, value in paper.items() if value is not None},
        seed=args.seed,
        collisions=collisions,
        timing=TimingOptions() if args.timing else None,
    )
    executor = _executor(args.scheduler)
    jobs = args.jobs or JOBS
    # one local pool solves the units and then draws the figures, its workers warm
    pool = worker_pool(jobs) if executor is None and jobs > 1 else None
    start = time.perf_counter()
    try:
        results = run_sweep(
            units, args.out, executor=executor or pool, jobs=jobs, options=options,
            progress=not args.quiet, force=args.force,
        )  # fmt: skip
        failed = failed_units(units, args.out)
        command = "rik-pin study " + " ".join(shlex.quote(a) for a in argv)
        report = write_outputs(
            results, args.out, command=command, top_k=options.top_k, tasks=custom,
            failed=failed, processes=jobs, executor=pool,
        )  # fmt: skip
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)  # on Ctrl-C: the running units end, no others
    if collisions is not None:
        report_study_collisions(results)
    print(
        f"{len(results)} units ({loop_counts(results)}) in {time.perf_counter() - start:.1f} s; "
        f"report: {report}"
    )
    if failed:
        for key, error in sorted(failed.items()):
            print(f"error: unit {key} failed: {error}", file=sys.stderr)
        print(
            f"{len(failed)} of {len(units)} units failed (listed in the report); re-run to retry",
            file=sys.stderr,
        )
        return NOT_CONVERGED
    return 0


def main(argv: list[str] | None = None) -> int:
    """Run the sweep and write the outputs; returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    return run_guarded(lambda: run(args, argv))
