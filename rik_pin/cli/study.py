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
from ..solver import Backend
from ..study import (
    CustomTask,
    StudyOptions,
    StudyTask,
    all_tasks,
    resolve_task,
    run_sweep,
    study_units,
    write_outputs,
)
from ..timing import TimingOptions
from .arguments import add_backend_argument, parse_lock, run_guarded


def build_parser() -> argparse.ArgumentParser:
    """Command-line options."""
    parser = argparse.ArgumentParser(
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
        default="xyz",
        help="task map (default: %(default)s)",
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
        default="rectangle",
        help="loop in the tool frame at the ready posture, of size R (default: %(default)s)",
    )
    custom.add_argument(
        "--samples",
        type=int,
        default=200,
        help="random entry configurations per R (default: %(default)s)",
    )
    parser.add_argument(
        "--R",
        type=float,
        nargs="+",
        default=None,
        help="only these values of the task parameter R [m] (any arm: the loop sizes, "
        "default 0.05 0.1 0.2)",
    )
    parser.add_argument(
        "--out", type=Path, default=Path("study"), help="output folder (default: %(default)s)"
    )
    parser.add_argument(
        "--jobs", type=int, default=2, help="worker processes (default: %(default)s)"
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
        type=float,
        default=StudyOptions().pend3_grid_deg,
        help="pend3 grid step [deg] (default: %(default)s)",
    )
    parser.add_argument(
        "--pend5-grid",
        type=float,
        default=StudyOptions().pend5_grid_deg,
        help="pend5 grid step [deg] (default: %(default)s)",
    )
    parser.add_argument(
        "--arm22-samples",
        type=int,
        default=StudyOptions().arm22_samples,
        help="arm22 random entries per R (default: %(default)s)",
    )
    parser.add_argument(
        "--seed", type=int, default=0, help="seed of the random sampling (default: %(default)s)"
    )
    parser.add_argument(
        "--timing",
        action="store_true",
        help="time every converged loop's cycle (toppra, URDF velocity limits, default "
        "acceleration limits; about 12 ms per loop): cycle_time in candidates.csv and T in "
        "the report",
    )
    add_backend_argument(parser)
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    return parser


def _executor(address: str | None) -> Executor | None:
    if not address:
        return None
    try:
        from distributed import Client
    except ImportError:
        raise InvalidOptionError("--scheduler needs dask: pip install 'rik_pin[dask]'") from None
    return Client(address).get_executor()


def run(args: argparse.Namespace, argv: list[str]) -> int:
    """The study job."""
    custom: dict[int, StudyTask] = {}
    R_filter = args.R
    if args.robot or args.urdf:
        lock = parse_lock(args.lock)
        spec = ArmSpec(
            robot=args.robot,
            urdf=args.urdf,
            frame=args.frame,
            task_map=TaskMapKind(args.task_space),
            lock=lock if args.robot else (lock or ()),
        )
        spec.build()  # a bad robot, URDF, frame or lock is an error here, not in every unit
        task = CustomTask(
            spec,
            kind=LoopKind(args.loop),
            r_values=tuple(args.R or (0.05, 0.1, 0.2)),
            samples=args.samples,
            seed=args.seed,
        )
        custom = {task.number: task}
        tasks: list[int | StudyTask] = [task]
        R_filter = None
    else:
        tasks = list(all_tasks() if args.all else [0] if args.table1 else args.task)
    units = study_units(tasks)
    if R_filter is not None:
        wanted = {round(r, 6) for r in R_filter}
        units = [(t, R) for t, R in units if round(R, 6) in wanted]
        if not units:
            valid = sorted({R for t in tasks for R in resolve_task(t).r_values})
            raise InvalidOptionError(f"no unit has R in {sorted(wanted)}; valid R: {valid}")
    options = StudyOptions(
        pend3_grid_deg=args.pend3_grid,
        pend5_grid_deg=args.pend5_grid,
        arm22_samples=args.arm22_samples,
        seed=args.seed,
        backend=Backend(args.backend),
        timing=TimingOptions() if args.timing else None,
    )
    executor = _executor(args.scheduler)
    start = time.perf_counter()
    results = run_sweep(
        units, args.out, executor=executor, jobs=args.jobs, options=options, progress=not args.quiet
    )
    command = "rik-pin study " + " ".join(shlex.quote(a) for a in argv)
    report = write_outputs(results, args.out, command=command, top_k=options.top_k, tasks=custom)
    missing = len(units) - len(results)
    print(f"{len(results)} units in {time.perf_counter() - start:.1f} s; report: {report}")
    if missing:
        print(
            f"{missing} units failed; see {Path(args.out) / 'units'}/*.error.txt and re-run "
            "to retry",
            file=sys.stderr,
        )
        return 1
    return 0


def main(argv: list[str] | None = None) -> int:
    """Run the sweep and write the outputs; returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    return run_guarded(lambda: run(args, argv))
