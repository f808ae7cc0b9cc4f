"""Collision checking on the command line: ``--check-collisions`` and its options.

``rik-pin solve`` and ``rik-pin study`` add these arguments with
:func:`add_collision_arguments`, read them with :func:`collision_spec` (before any solving,
so a bad file fails at once), and ``solve`` runs its collision work through
:class:`CollisionHook`: the pre-check of the entries at q0 and q_m, the check of every
converged loop along its path, and the ranked table with each loop's clearance.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..collision import (
    CollisionModel,
    CollisionOptions,
    CollisionSpec,
    EntryPrecheck,
    LoopCollisions,
    Scene,
    check_loops,
    precheck_entries,
)
from ..errors import InvalidOptionError
from ..kinematics import Arm
from ..loops import XLoop
from ..scores import first_band_steps
from ..solver import Backend, BandOptions, QLoop, SolveRun, StopReason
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


class CollisionHook:
    """The collision work of one ``rik-pin solve`` run.

    Args:
        spec: what to check.
        arm, loop: the arm and X-loop being solved.
        options, backend: the band's options and backend (for q_m of the pre-check).
    """

    def __init__(
        self,
        spec: CollisionSpec,
        arm: Arm,
        loop: XLoop,
        options: BandOptions,
        backend: Backend | str,
    ):
        begin = time.perf_counter()
        self.spec = spec
        self.model: CollisionModel = spec.build(arm)
        self.arm, self.loop, self.options, self.backend = arm, loop, options, backend
        self.precheck: EntryPrecheck | None = None
        self.rejected: list[QLoop] = []
        self.checks: tuple[LoopCollisions | None, ...] = ()
        self.check_seconds = 0.0
        m = self.model
        print(
            f"collisions: {m.self_pairs} self pairs"
            + (f" (SRDF {Path(m.srdf).name})" if m.srdf else " (no SRDF)")
            + f", {len(m.scene.obstacles)} obstacles ({m.obstacle_pairs} pairs), step "
            f"{spec.options.step:g} m; model built in {time.perf_counter() - begin:.3f} s"
        )

    def filter_entries(self, entries: np.ndarray) -> np.ndarray:
        """The entries that pass the pre-check at q0 and q_m.

        The others become never-solved loops with status ``collision``, added to the run
        after the solved ones.
        """
        q_m = first_band_steps(self.arm, self.loop, entries, self.options, self.backend)
        check = precheck_entries(self.model, entries, q_m, self.spec.options)
        self.precheck = check
        self.rejected = [
            check.rejected_loop(self.loop, entries[i], int(i))
            for i in np.flatnonzero(check.colliding)
        ]
        where = Counter(w for w in check.where if w)
        print(
            f"pre-check at q0 and q_m: {check.rejected} of {len(entries)} entries collide "
            f"({', '.join(f'{n} at {w}' for w, n in sorted(where.items())) or 'none'}); "
            f"{check.rejected} loop solves saved, in {check.seconds:.3f} s"
        )
        return entries[check.free]

    def check(self, loops: list[QLoop] | tuple[QLoop, ...]) -> tuple[QLoop, ...]:
        """Every converged loop checked along its path (colliding ones marked).

        The loops of the entries the pre-check rejected follow.
        """
        begin = time.perf_counter()
        marked, self.checks = check_loops(self.model, loops, self.spec.options)
        self.check_seconds = time.perf_counter() - begin
        self.checks = self.checks + (None,) * len(self.rejected)
        return marked + tuple(self.rejected)

    def record(self) -> dict[str, Any]:
        """The results file's ``collisions`` entry: the model, options and every check."""
        check = self.precheck
        return {
            **self.model.describe(),
            "options": self.spec.to_dict(),
            "precheck_rejected": 0 if check is None else check.rejected,
            "checks": [None if c is None else c.to_dict() for c in self.checks],
        }

    def playback_options(self, played: Sequence[tuple[str, QLoop]], run: SolveRun) -> Any:
        """Playback options drawing the obstacles, and the first contact of a played loop."""
        from ..viz import PlaybackOptions

        index = {id(c): i for i, c in enumerate(run.candidates)}
        contacts = tuple(self.checks[index[id(loop)]] for _, loop in played)
        return PlaybackOptions(obstacles=self.model.scene.obstacles, contacts=contacts)

    def column(self) -> Column:
        """The table column of each candidate's clearance along its loop [m]."""

        def cell(index: int) -> str:
            check = self.checks[index] if index < len(self.checks) else None
            return f"{check.min_distance:.4f}" if check is not None else "-"

        return Column("clear [m]", 10, cell)

    def print_summary(self, run: SolveRun) -> None:
        """How many loops were dropped for collisions, and why."""
        along = [c for c, k in zip(run.candidates, self.checks, strict=False) if k is not None]
        colliding = [c for c in along if c.status is StopReason.COLLISION]
        pairs = Counter(
            k.contact_pair for k in self.checks if k is not None and k.contact_pair is not None
        )
        shown = ", ".join(f"{a}-{b} ({n})" for (a, b), n in pairs.most_common(4))
        print(
            f"dropped for collisions: {len(colliding)} of {len(along)} converged loops "
            f"collide along the loop{': ' + shown if shown else ''} (checked in "
            f"{self.check_seconds:.3f} s), {len(self.rejected)} entries rejected by the "
            "pre-check at q0 and q_m before solving"
        )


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
    """How many loops of the study's units collided (along the loop, or at the pre-check)."""
    statuses = [status for unit in units for status in unit.status]
    along = sum(1 for s in statuses if s.startswith("collision: collision between"))
    early = sum(1 for s in statuses if s.startswith("collision: pre-check"))
    print(
        f"collisions: {along} of {len(statuses)} loops collide along the loop and {early} "
        "entries were rejected by the pre-check at q0 and q_m (not solved); both are left "
        "out of the statistics and the regret"
    )


def collision_playback(run: SolveRun, played: Sequence[tuple[str, QLoop]], options: Any) -> Any:
    """``options`` with the obstacles and the checks of the played loops of a results file."""
    from ..viz import PlaybackOptions

    record = run.collisions or {}
    scene = Scene.from_dict({"obstacles": record.get("obstacles") or []})
    checks = record.get("checks") or []
    index = {id(c): i for i, c in enumerate(run.candidates)}
    contacts = []
    for _, loop in played:
        i = index[id(loop)]
        check = checks[i] if i < len(checks) else None
        contacts.append(None if check is None else LoopCollisions.from_dict(check))
    assert isinstance(options, PlaybackOptions)
    return dataclasses.replace(options, obstacles=scene.obstacles, contacts=tuple(contacts))
