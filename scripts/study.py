"""Run the paper's correlation study (Tasks 1 to 5, Table 1) and write its report.

Outputs under --out: candidates.csv, summary.json, figures/*.png and report.md (schema in
rik_pin/report.py); finished units are kept in <out>/units/, so an interrupted run resumes.

Examples:
    python scripts/study.py --task 1 --out study
    python scripts/study.py --table1 --jobs 2
    python scripts/study.py --all --out study
    python scripts/study.py --all --scheduler tcp://127.0.0.1:8786
    python scripts/study.py --robot ur5 --loop rectangle --R 0.05 0.1 0.2 --out study-ur5

"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path

from rik_pin.robots import ArmSpec
from rik_pin.study import CustomTask, StudyOptions, all_tasks, resolve_task, run_sweep, study_units


def build_parser() -> argparse.ArgumentParser:
    """Command-line options."""
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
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
        choices=["pose", "xy", "xyz"],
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
        choices=["circle", "line", "parallelogram", "rectangle"],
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
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the sweep and write the outputs; returns the exit code."""
    args = build_parser().parse_args(argv)
    custom_tasks = {}
    if args.robot or args.urdf:
        lock = None if args.lock is None else tuple((name, None) for name in args.lock)
        spec = ArmSpec(
            robot=args.robot,
            urdf=args.urdf,
            frame=args.frame,
            task=args.task_space,
            lock=lock if args.robot else (lock or ()),
        )
        task = CustomTask(
            spec,
            kind=args.loop,
            r_values=tuple(args.R or (0.05, 0.1, 0.2)),
            samples=args.samples,
            seed=args.seed,
        )
        custom_tasks = {task.number: task}
        tasks = [task]
        args.R = None
    else:
        tasks = all_tasks() if args.all else [0] if args.table1 else args.task
    units = study_units(tasks)
    if args.R is not None:
        wanted = {round(r, 6) for r in args.R}
        units = [(t, R) for t, R in units if round(R, 6) in wanted]
        if not units:
            valid = sorted({R for t in tasks for R in resolve_task(t).r_values})
            print(f"error: no unit has R in {sorted(wanted)}; valid R: {valid}", file=sys.stderr)
            return 2
    options = StudyOptions(
        pend3_grid_deg=args.pend3_grid,
        pend5_grid_deg=args.pend5_grid,
        arm22_samples=args.arm22_samples,
        seed=args.seed,
    )
    executor = None
    if args.scheduler:
        try:
            from distributed import Client
        except ImportError:
            print("error: --scheduler needs dask: pip install -e '.[dask]'", file=sys.stderr)
            return 2
        client = Client(args.scheduler)
        executor = client.get_executor()
    start = time.perf_counter()
    results = run_sweep(
        units, args.out, executor=executor, jobs=args.jobs, options=options, progress=not args.quiet
    )
    from rik_pin.report import write_outputs

    command = "python scripts/study.py " + " ".join(shlex.quote(a) for a in (argv or sys.argv[1:]))
    report = write_outputs(
        results, args.out, command=command, top_k=options.top_k, tasks=custom_tasks
    )
    missing = len(units) - len(results)
    print(f"{len(results)} units in {time.perf_counter() - start:.1f} s; report: {report}")
    if missing:
        print(
            f"{missing} units failed; see {args.out / 'units'}/*.error.txt and re-run to retry",
            file=sys.stderr,
        )
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
