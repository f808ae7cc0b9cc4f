"""Collision checking on the command line: ``--check-collisions`` and its options.

``rik-pin solve`` and ``rik-pin study`` add these arguments with
:func:`add_collision_arguments`, read them with :func:`collision_spec` (before any solving,
so a bad file fails at once); the job does the collision work, and the functions here print
its pre-check, the clearance column and the summary of a :class:`~rik_pin.job.JobResult`.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..collision import CollisionOptions, CollisionSpec, Scene
from ..errors import InvalidOptionError
from ..job import JobResult
from ..kinematics import Arm
from ..solver import QLoop, StopReason
from .table import Column

_DEFAULTS = CollisionOptions()


def add_collision_arguments(parser: argparse.ArgumentParser) -> None:
    """--check-collisions, --obstacles, --srdf, --no-srdf, --collision-step, --collision-margin."""
    group = parser.add_argument_group("collisions")
    group.add_argument(
        "--check-collisions",
        action="store_true",
        help="check every loop for self-collision (and --obstacles) along its path; colliding "
        "loops get status 'collision' and are not ranked; entries colliding at q0 or q_m are "
        "rejected before solving",
    )
    group.add_argument(
        "--obstacles",
        type=Path,
        default=None,
        metavar="FILE",
        help="YAML or JSON scene of boxes, spheres and cylinders in the base frame [m, rad] "
        "(e.g. examples/table.yaml); needs --check-collisions",
    )
    group.add_argument(
        "--srdf",
        type=Path,
        default=None,
        metavar="FILE",
        help="SRDF whose disabled pairs are not tested (default: the robot's own, e.g. "
        "example-robot-data's); needs --check-collisions",
    )
    group.add_argument(
        "--no-srdf",
        action="store_true",
        help="test every pair of non-adjacent links, ignoring any SRDF",
    )
    group.add_argument(
        "--collision-step",
        type=float,
        default=None,
        metavar="M",
        help="most any link point moves between two checks along a loop "
        f"(default: {_DEFAULTS.step} m)",
    )
    group.add_argument(
        "--collision-margin",
        type=float,
        default=None,
        metavar="M",
        help=f"bodies closer than this count as colliding (default: {_DEFAULTS.margin} m)",
    )


def collision_spec(args: argparse.Namespace) -> CollisionSpec | None:
    """The collision spec the arguments give, validated; None without --check-collisions.

    Raises:
        InvalidOptionError: a collision option without --check-collisions, --srdf with
            --no-srdf, or a step or margin out of range.
        SceneFileError: the --obstacles file is missing or has a bad entry.
        CollisionModelError: the --srdf file is missing or not an SRDF.
    """
    given = [
        f"--{name.replace('_', '-')}"
        for name in ("obstacles", "srdf", "no_srdf", "collision_step", "collision_margin")
        if getattr(args, name) not in (None, False)
    ]
    if not args.check_collisions:
        if given:
            raise InvalidOptionError(f"{' and '.join(given)} need --check-collisions")
        return None
    if args.srdf is not None and args.no_srdf:
        raise InvalidOptionError("--srdf and --no-srdf exclude each other; give one")
    step = _DEFAULTS.step if args.collision_step is None else args.collision_step
    margin = _DEFAULTS.margin if args.collision_margin is None else args.collision_margin
    if not math.isfinite(step) or step <= 0:
        raise InvalidOptionError(f"--collision-step must be a finite positive [m], got {step}")
    if not math.isfinite(margin) or margin < 0:
        raise InvalidOptionError(f"--collision-margin must be finite and >= 0 [m], got {margin}")
    spec = CollisionSpec(
        obstacles=None if args.obstacles is None else str(args.obstacles),
        srdf=None if args.srdf is None else str(args.srdf),
        use_srdf=not args.no_srdf,
        options=CollisionOptions(step=step, margin=margin),
    )
    spec.validate()
    return spec


def print_collision_model(result: JobResult) -> None:
    """The collision model of a job: its pairs, obstacles and step."""
    record, spec = result.collision_model, result.job.collisions
    if record is None or spec is None:
        return
    srdf = record.get("srdf")
    print(
        f"collisions: {record['self_pairs']} self pairs"
        + (f" (SRDF {Path(srdf).name})" if srdf else " (no SRDF)")
        + f", {len(record.get('obstacles') or [])} obstacles ({record['obstacle_pairs']} "
        f"pairs), step {spec.options.step:g} m"
    )


def print_precheck(result: JobResult) -> None:
    """How many entries the pre-check at q0 and q_m rejected, and where."""
    check = result.precheck
    if check is None:
        return
    where = Counter(w for w in check.where if w)
    print(
        f"pre-check at q0 and q_m: {check.rejected} of {len(result.entries)} entries collide "
        f"({', '.join(f'{n} at {w}' for w, n in sorted(where.items())) or 'none'}); "
        f"{check.rejected} loop solves saved, model and pre-check in "
        f"{result.seconds.precheck:.3f} s"
    )


def clearance_column(result: JobResult) -> Column:
    """The table column of each candidate's clearance along its loop [m]."""

    def cell(index: int) -> str:
        check = result.checks[index] if index < len(result.checks) else None
        return f"{check.min_distance:.4f}" if check is not None else "-"

    return Column("clear [m]", 10, cell)


def print_collision_summary(result: JobResult) -> None:
    """How many loops were dropped for collisions, and why."""
    checks = result.checks
    along = [c for c, k in zip(result.candidates, checks, strict=False) if k is not None]
    colliding = [c for c in along if c.status is StopReason.COLLISION]
    pairs = Counter(k.contact_pair for k in checks if k is not None and k.contact_pair is not None)
    shown = ", ".join(f"{a}-{b} ({n})" for (a, b), n in pairs.most_common(4))
    rejected = 0 if result.precheck is None else result.precheck.rejected
    print(
        f"dropped for collisions: {len(colliding)} of {len(along)} converged loops "
        f"collide along the loop{': ' + shown if shown else ''} (checked in "
        f"{result.seconds.check:.3f} s), {rejected} entries rejected by the "
        "pre-check at q0 and q_m before solving"
    )


def collision_playback(result: JobResult, played: Sequence[tuple[str, QLoop]], options: Any) -> Any:
    """``options`` with the obstacles of a job and the first contact of each played loop."""
    from ..viz import PlaybackOptions

    assert isinstance(options, PlaybackOptions)
    if result.collision_model is None:
        return options
    scene = Scene.from_dict({"obstacles": result.collision_model.get("obstacles") or []})
    index = {id(c): i for i, c in enumerate(result.candidates)}
    contacts = []
    for _, loop in played:
        i = index[id(loop)]
        contacts.append(result.checks[i] if i < len(result.checks) else None)
    return dataclasses.replace(options, obstacles=scene.obstacles, contacts=tuple(contacts))


def study_collisions(spec: CollisionSpec | None, arm: Arm | None) -> CollisionSpec | None:
    """The spec for ``rik-pin study``, its files made absolute for the worker processes.

    The collision model is built once here, so a URDF without collision geometry fails
    before any unit runs.

    Raises:
        InvalidOptionError: --check-collisions on the paper's arms (``arm`` None), which
            have no collision geometry.
    """
    if spec is None:
        return None
    if arm is None:
        raise InvalidOptionError(
            "--check-collisions needs --robot or --urdf: the paper's planar arms have no "
            "collision geometry"
        )
    spec = dataclasses.replace(
        spec,
        obstacles=None if spec.obstacles is None else str(Path(spec.obstacles).resolve()),
        srdf=None if spec.srdf is None else str(Path(spec.srdf).resolve()),
    )
    model = spec.build(arm)
    print(
        f"collisions: {model.self_pairs} self pairs, {model.obstacle_pairs} obstacle pairs; "
        "colliding loops are left out of the statistics and the regret"
    )
    return spec


def report_study_collisions(units: Sequence[Any]) -> None:
    """The study's collisions: loops along the loop of those solved, entries at the pre-check.

    An entry the pre-check rejected was never solved: it is counted among the entries, not
    among the solved loops.
    """
    entries = sum(len(unit.status) for unit in units)
    solved = sum(int(unit.solved.sum()) for unit in units)
    early = sum(int(unit.prechecked.sum()) for unit in units)
    along = sum(int((unit.collided & unit.solved).sum()) for unit in units)
    print(
        f"collisions: {along} of {solved} solved loops collide along the loop; {early} of "
        f"{entries} entries were rejected by the pre-check at q0 and q_m (not solved); both "
        "are left out of the statistics and the regret"
    )
