"""Command-line arguments shared by the ``rik-pin`` commands: the arm, and error handling.

The exit codes are in :mod:`.codes` (re-exported here).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable, Sequence
from typing import NoReturn

from ..errors import InvalidOptionError, RikError
from ..kinematics import ORIENTATION_WEIGHT, ArmSpec, TaskMapKind
from .checks import POSITIVE
from .codes import BAD_INPUT, INTERRUPTED, NOT_CONVERGED


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line: the error, then where the help is.

    argparse prints the whole usage block before its ``error:`` line; a user of a command
    with forty options reads the one line that says what is wrong.
    """

    def error(self, message: str) -> NoReturn:
        """Print ``PROG: error: MESSAGE (see PROG --help)`` and exit with 2."""
        self.exit(BAD_INPUT, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def add_arm_arguments(parser: argparse.ArgumentParser, lock_values: bool = True) -> None:
    """--urdf / --robot, --package-dir, --lock, --frame, --task-space, --orientation-weight."""
    arm = parser.add_argument_group("arm")
    source = arm.add_mutually_exclusive_group()
    source.add_argument("--urdf", default=None, help="URDF file of the arm")
    source.add_argument(
        "--robot",
        default=None,
        metavar="NAME",
        help="a bundled arm (pend3, pend5, arm22) or an example-robot-data robot by name "
        "(ur5, panda, kinova, z1, ...) (default: pend5)",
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
        metavar="JOINT[=VALUE]" if lock_values else "JOINT",
        help="joints to lock out of the arm"
        + (", at VALUE [rad or m] or neutral" if lock_values else ", at neutral")
        + " (default: the robot's, e.g. panda's fingers, z1's gripper)",
    )
    arm.add_argument(
        "--frame",
        default=None,
        help="tip frame name (default: the robot's tool frame, else the last frame)",
    )
    arm.add_argument(
        "--task-space",
        default=None,
        choices=[k.value for k in TaskMapKind],
        help="task map: xy = planar position [m], xyz = 3-D position [m], pose = position and "
        "orientation (default: the bundled arm's, else xyz)",
    )
    arm.add_argument(
        "--orientation-weight",
        type=POSITIVE,
        default=None,
        help="pose task map: metres one radian of orientation error counts for, > 0 "
        f"(default: {ORIENTATION_WEIGHT} m/rad)",
    )


def parse_lock(items: Sequence[str] | None) -> tuple[tuple[str, float | None], ...] | None:
    """``JOINT`` and ``JOINT=VALUE`` items as (name, value or None) pairs.

    Raises:
        InvalidOptionError: a value is not a finite number.
    """
    if items is None:
        return None
    pairs: list[tuple[str, float | None]] = []
    for item in items:
        name, _, text = item.partition("=")
        if not text:
            pairs.append((name, None))
            continue
        try:
            value = float(text)
        except ValueError:
            raise InvalidOptionError(f"--lock {item}: {text!r} is not a number") from None
        if value != value or value in (float("inf"), float("-inf")):
            raise InvalidOptionError(f"--lock {item}: the value must be finite")
        pairs.append((name, value))
    return tuple(pairs)


def arm_spec(args: argparse.Namespace) -> ArmSpec:
    """The arm the arguments name (default: the bundled pend5)."""
    lock = parse_lock(args.lock)
    task_map = TaskMapKind(args.task_space) if args.task_space else None
    weight = ORIENTATION_WEIGHT if args.orientation_weight is None else args.orientation_weight
    if args.urdf is not None:
        return ArmSpec(
            urdf=args.urdf,
            frame=args.frame,
            task_map=task_map,
            package_dirs=tuple(args.package_dir),
            lock=lock or (),
            orientation_weight=weight,
        )
    return ArmSpec(
        robot="pend5" if args.robot is None else args.robot,
        frame=args.frame,
        task_map=task_map,
        lock=lock,
        orientation_weight=weight,
    )


def run_guarded(job: Callable[[], int]) -> int:
    """Run ``job`` and turn its ends into exit codes, with no traceback.

    A :class:`RikError` prints ``error: ...`` and gives 2; Ctrl-C gives 130 (the job saves
    what it finished first); a closed pipe on stdout (``| head``) ends the run quietly.
    """
    try:
        code = job()
        sys.stdout.flush()
        return code
    except RikError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return BAD_INPUT
    except KeyboardInterrupt:
        print("\ninterrupted", file=sys.stderr)
        return INTERRUPTED
    except BrokenPipeError:
        # the reader has gone: send what is still buffered nowhere, and stop quietly
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return NOT_CONVERGED
