"""Cycle times of solved Q-loops: spline, time-optimal timing, and the fastest candidate."""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .._ranking import ranked
from .._values import ArrayValue
from ..errors import RikError
from ..kinematics import Arm
from ..loops import XLoop
from ..solver import BandOptions, QLoop
from .dynamics import BindingConstraint, Dynamics, binding_constraint
from .limits import TimingLimits, TimingOptions
from .parametrize import TimedPath, time_path, timing_grid
from .spline import SmoothLoop, smooth_loop
from .trajectory import DEFAULT_RATE, TimedTrajectory, sample_trajectory


@dataclass(frozen=True, eq=False)
class TimedLoop(ArrayValue):
    """A Q-loop's periodic spline and its time-optimal cycle.

    Attributes:
        smooth: the spline, refined to track the X-loop within tolerance.
        timed: the cycle's path-speed profile.
        spline_seconds: wall time of the spline and its refinement [s] (not compared).
        timing_seconds: wall time of toppra and the limit check [s] (not compared).
        binding: the limit that decides T (:func:`~.dynamics.binding_constraint`).
        dynamics: the (payload) arm's inverse dynamics when timed within torque limits
            (for the effort of :meth:`sample`; not compared).
    """

    smooth: SmoothLoop
    timed: TimedPath
    spline_seconds: float = field(default=0.0, compare=False)
    timing_seconds: float = field(default=0.0, compare=False)
    binding: BindingConstraint | None = None
    dynamics: Dynamics | None = field(default=None, compare=False)

    @property
    def duration(self) -> float:
        """The cycle time T [s]."""
        return self.timed.duration

    def sample(self, rate: float = DEFAULT_RATE) -> TimedTrajectory:
        """The cycle sampled at ``rate`` [Hz] (with the effort under torque limits)."""
        return sample_trajectory(self.timed, rate, self.dynamics, self.binding)


def time_loop(
    arm: Arm,
    loop: XLoop,
    qloop: QLoop,
    options: TimingOptions = TimingOptions(),  # noqa: B008 - frozen, immutable
    band: BandOptions = BandOptions(),  # noqa: B008
    limits: TimingLimits | None = None,
    dynamics: Dynamics | None = None,
) -> TimedLoop:
    """The time-optimal cycle of a converged Q-loop.

    The periodic spline tracks the X-loop within ``band.tolerance`` [m] (nodes inserted by
    the band's Newton step where it does not); toppra times it within ``limits`` (default:
    :meth:`TimingLimits.for_arm` of ``options``), and within the torque limits with the
    inverse dynamics of the arm with its payload (``dynamics``, default
    :meth:`Dynamics.of` ``arm`` and ``limits``) when ``limits.torque`` is set.

    Raises:
        MissingLimitError: a joint has no usable velocity (or effort) limit and none is given.
        SplineTrackingError: the spline cannot be brought within tolerance.
        TimingError: toppra finds no parametrisation, or the path is infeasible even at
            rest (the gravity torque of a joint above its limit: the joint and s named).
    """
    limits = TimingLimits.for_arm(arm, options) if limits is None else limits
    if dynamics is None:
        dynamics = Dynamics.of(arm, limits)
    start = time.perf_counter()
    smooth = smooth_loop(arm, loop, qloop, band)
    middle = time.perf_counter()
    if dynamics is not None:
        dynamics.check_at_rest(smooth.spline, timing_grid(smooth.spline, options))
    timed = time_path(smooth.spline, limits, options, dynamics)
    binding = binding_constraint(timed, dynamics)
    return TimedLoop(smooth, timed, middle - start, time.perf_counter() - middle, binding, dynamics)


@dataclass(frozen=True)
class CandidateTimes:
    """The cycle of every candidate (None where it has none) and why not.

    Attributes:
        loops: one :class:`TimedLoop` or None per candidate.
        messages: why a converged candidate has no cycle ("" where it has one, or it did
            not converge).
        limits: the limits every cycle is timed within.
        options: the timing options.
    """

    loops: tuple[TimedLoop | None, ...]
    messages: tuple[str, ...]
    limits: TimingLimits
    options: TimingOptions

    @property
    def bindings(self) -> tuple[BindingConstraint | None, ...]:
        """The binding limit of each candidate's cycle (None where there is none)."""
        return tuple(None if c is None else c.binding for c in self.loops)

    @property
    def durations(self) -> np.ndarray:
        """Cycle time T [s] per candidate, NaN where there is none."""
        return np.array([np.nan if c is None else c.duration for c in self.loops])

    def ranking(self) -> list[int]:
        """Indices of the timed candidates, shortest cycle first."""
        return ranked(self.durations).tolist()

    @property
    def fastest(self) -> int | None:
        """Index of the shortest cycle (None if no candidate was timed)."""
        order = self.ranking()
        return order[0] if order else None

    @property
    def slowest(self) -> int | None:
        """Index of the longest cycle (None if no candidate was timed)."""
        order = self.ranking()
        return order[-1] if order else None


def time_candidates(
    arm: Arm,
    loop: XLoop,
    candidates: Sequence[QLoop],
    options: TimingOptions = TimingOptions(),  # noqa: B008 - frozen, immutable
    band: BandOptions = BandOptions(),  # noqa: B008
) -> CandidateTimes:
    """The cycle of every converged candidate; a candidate that cannot be timed gets None.

    Raises:
        MissingLimitError: a joint has no usable velocity (or effort) limit and none is
            given (checked once, before any candidate).
    """
    limits = TimingLimits.for_arm(arm, options)
    dynamics = Dynamics.of(arm, limits)
    loops: list[TimedLoop | None] = []
    messages: list[str] = []
    for candidate in candidates:
        if not candidate.converged:
            loops.append(None)
            messages.append("")
            continue
        try:
            loops.append(time_loop(arm, loop, candidate, options, band, limits, dynamics))
            messages.append("")
        except RikError as exc:
            loops.append(None)
            messages.append(str(exc))
    return CandidateTimes(tuple(loops), tuple(messages), limits, options)
