"""A job made concrete: the arm loaded, the loop built and checked for reach, the entries drawn.

:func:`prepare_job` does everything of a job that can fail on bad input, so that
:func:`~rik_pin.job.run_job` starts only when the job is known to be runnable. A command
line prints what it is about to do from the :class:`JobSetup` before the long work.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from ..errors import (
    JointValueError,
    MissingJerkLimitError,
    MissingLimitError,
    RikError,
    UnreachableLoopError,
)
from ..kinematics import Arm
from ..loops import XLoop
from ..solver import (
    Problem,
    ReachReport,
    check_loop_reach,
    pendulum_grid,
    sample_entry_configurations,
)
from ..timing import TimingLimits
from .defaults import default_loop_checked
from .spec import GivenEntries, GridEntries, SampledEntries, SolveJob

#: How errors name the job's inputs; a command line passes its own option names.
INPUT_NAMES: dict[str, str] = {
    "entries": "entries",
    "q_start": "q_start",
    "allow_unreachable": "allow_unreachable=True",
    "ignore_limits": "BandOptions.without_limits()",
}


@dataclass(frozen=True, eq=False)
class JobSetup:
    """The concrete inputs of a job.

    Attributes:
        job: the job.
        arm: the loaded arm.
        loop: the X-loop.
        reach: the loop's reach report.
        halvings: how many times the default tool-frame square was halved (0 otherwise).
        entries: the entry configurations (N, nq).
        timing_limits: the limits the loops are timed within (None: not timed).
        notes: what the job decided for the user (a loop shrunk, loops left untimed, ...).
    """

    job: SolveJob
    arm: Arm
    loop: XLoop
    reach: ReachReport
    halvings: int
    entries: np.ndarray
    timing_limits: TimingLimits | None
    notes: tuple[str, ...] = field(default=())


def configuration(
    arm: Arm,
    values: np.ndarray,
    name: str,
    limits: bool,
    ignore_limits: str = INPUT_NAMES["ignore_limits"],
) -> np.ndarray:
    """A configuration from nq coordinates, or from nv joint values when nq != nv.

    Raises:
        DimensionError: neither nq nor nv values.
        JointValueError: outside the joint limits (with ``limits`` on); the message names
            ``name``, each joint with its range, and ``ignore_limits`` (how to lift them).
    """
    values = np.asarray(values, dtype=float)
    if arm.nq != arm.nv and values.shape == (arm.nv,):
        q = arm.configuration_from_angles(values)
    else:
        try:
            q = arm.check_configuration(values)
        except RikError as exc:
            raise type(exc)(f"{name}: {exc}") from None
    if limits:
        outside = arm.limits.outside(q)
        if outside:
            raise JointValueError(
                f"{name}: {'; '.join(outside)}; give values inside the limits or pass "
                f"{ignore_limits}"
            )
    return q


def prepare_job(
    job: SolveJob, progress: bool = False, names: Mapping[str, str] | None = None
) -> JobSetup:
    """Load the arm, build and check the loop, draw the entries: everything before solving.

    Args:
        job: the job.
        progress: a progress bar while sampling 1000 entries or more.
        names: how errors name the inputs (keys of :data:`INPUT_NAMES`), e.g. a command
            line's option names.

    Raises:
        RikError: any bad input, named (a missing file, an unknown robot or frame, a loop
            out of reach, an entry off the loop start or outside the limits, ...).
    """
    name = {**INPUT_NAMES, **(names or {})}
    job.check_files()
    arm = job.arm.build()
    limits = job.band.newton.joint_limits
    notes = list(arm.notes)
    q_start = None
    if job.q_start is not None:
        q_start = configuration(
            arm, np.asarray(job.q_start), name["q_start"], limits, name["ignore_limits"]
        )
    built = _loop(job, arm, q_start, name)
    loop, reach, halvings = built.loop, built.reach, built.halvings
    notes += built.notes
    timing_limits = None
    if job.timing is not None:
        try:
            timing_limits = TimingLimits.for_arm(arm, job.timing)
        except MissingLimitError as exc:
            # jerk limits are only ever asked for: their absence is the user's error
            if job.require_timing or isinstance(exc, MissingJerkLimitError):
                raise
            notes.append(f"loops not timed: {exc}")
    entries = _entries(job, arm, loop, progress, name)
    return JobSetup(job, arm, loop, reach, halvings, entries, timing_limits, tuple(notes))


@dataclass(frozen=True, eq=False)
class _BuiltLoop:
    """The job's X-loop, its reach report, the default square's halvings and the notes."""

    loop: XLoop
    reach: ReachReport
    halvings: int
    notes: tuple[str, ...]


def _loop(
    job: SolveJob, arm: Arm, q_start: np.ndarray | None, name: Mapping[str, str]
) -> _BuiltLoop:
    """The job's loop, built and checked for reach.

    Raises:
        UnreachableLoopError: a given loop is out of reach and the job does not allow it.
    """
    limits = job.band.newton.joint_limits
    notes: list[str] = []
    if job.loop is None:
        loop, reach, halvings = default_loop_checked(arm, q_start, joint_limits=limits)
        Problem(arm, loop, job.band)
        if halvings or not reach.reachable:
            first = 10.0
            size = first * 0.5**halvings
            notes.append(
                f"default loop: the {first:g} cm square is out of reach of "
                f"{arm.source or 'the arm'} at its start posture; shrunk to a {size:g} cm "
                f"square ({halvings} halving{'s' if halvings != 1 else ''})"
                if reach.reachable
                else f"the default loop is out of reach even as a {size:g} cm square: "
                f"{reach.message()}; solving it anyway"
            )
    else:
        loop, halvings = job.loop.build(arm, q_start), 0
        Problem(arm, loop, job.band)  # the loop's size and the crude reach bound
        reach = check_loop_reach(arm, loop, q_start=q_start, joint_limits=limits)
        if not reach.reachable:
            if not job.allow_unreachable:
                raise UnreachableLoopError(
                    f"{reach.message()} (reach check in {reach.seconds:.3f} s); choose a "
                    f"smaller or closer loop, or pass {name['allow_unreachable']} to solve it "
                    "anyway"
                )
            notes.append(f"{reach.message()}; solving it anyway ({name['allow_unreachable']})")
    return _BuiltLoop(loop, reach, halvings, tuple(notes))


def _entries(
    job: SolveJob, arm: Arm, loop: XLoop, progress: bool, name: Mapping[str, str]
) -> np.ndarray:
    source = job.entries
    if isinstance(source, GridEntries):
        return pendulum_grid(arm, loop.start, source.step_deg)
    if isinstance(source, SampledEntries):
        rng = np.random.default_rng(source.seed)
        return sample_entry_configurations(
            arm, loop.start, source.count, rng, progress=progress and source.count >= 1000
        ).configurations
    assert isinstance(source, GivenEntries)
    limits = job.band.newton.joint_limits
    problem = Problem(arm, loop, job.band)
    rows = source.configurations
    on_start = _already_on_start(arm, loop, rows, limits, job.band.newton.tolerance)
    out = []
    for i, row in enumerate(rows):
        if on_start[i]:  # what the checks below would return: the row itself
            out.append(np.asarray(row, dtype=float))
            continue
        label = name["entries"] if len(rows) == 1 else f"{name['entries']} row {i}"
        q = configuration(arm, row, label, limits, name["ignore_limits"])
        out.append(problem.entry(q))  # on the loop start within entry_tolerance, polished
    return np.array(out)


def _already_on_start(
    arm: Arm, loop: XLoop, rows: np.ndarray, limits: bool, tolerance: float
) -> np.ndarray:
    """(N,) rows that need neither a check nor a polish, found in one batched pass.

    A row is so when it has nq finite values inside the limits (if kept) and puts the tip
    within half Newton's tolerance [m] of x(0): ``Problem.entry`` returns such a row as it
    is (the half leaves room for the last bits in which a batched residual may differ).
    Every other row goes through the checks one at a time, with their messages.
    """
    Q = np.asarray(rows, dtype=float)
    if Q.ndim != 2 or Q.shape[1] != arm.nq or len(Q) == 0:
        return np.zeros(len(Q), dtype=bool)
    good = np.all(np.isfinite(Q), axis=1)
    if limits:
        good &= arm.limits.contain(np.where(good[:, None], Q, 0.0))
    offsets = np.full(len(Q), np.inf)
    if np.any(good):
        targets = np.broadcast_to(loop.start, (int(good.sum()), arm.target_size))
        offsets[good] = arm.tracking_errors(Q[good], targets)
    return good & (offsets < 0.5 * tolerance)
