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
from .dynamics import Dynamics
from .jerk import jerk_timed
from .limits import TimingLimits, TimingOptions
from .profile import BindingConstraint, TimedPath, binding_constraint
from .spline import SmoothLoop, smooth_loop, smooth_loops
from .topp import time_paths_native
from .trajectory import DEFAULT_RATE, TimedTrajectory, sample_trajectory


@dataclass(frozen=True, eq=False)
class TimedLoop(ArrayValue):
    """A Q-loop's periodic spline and its time-optimal cycle.

    Attributes:
        smooth: the spline, refined to track the X-loop within tolerance.
        timed: the cycle's path-speed profile.
        spline_seconds: wall time of the spline and its refinement [s] (not compared).
        timing_seconds: wall time of the native timing [s], a batch's wall time shared
            equally among its loops (not compared).
        binding: the limit that decides T (:func:`~.profile.binding_constraint`; None
            where no limit is active).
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
    the band's Newton step where it does not); the native TOPP-RA
    (:func:`~.topp.time_paths_native`) times it within ``limits`` (default:
    :meth:`TimingLimits.for_arm` of ``options``), and within the torque limits with the
    inverse dynamics of the arm with its payload (``dynamics``, default
    :meth:`Dynamics.of` ``arm`` and ``limits``) when ``limits.torque`` is set. The binding
    limit is the native timing's longest active one (:func:`~.profile.binding_constraint`).

    Raises:
        MissingLimitError: a joint has no usable velocity (or effort) limit and none is given.
        SplineTrackingError: the spline cannot be brought within tolerance.
        TimingError: no parametrisation exists, or the path is infeasible even at rest (the
            gravity torque of a joint above its limit: the joint and s named,
            :class:`~.topp.TorqueInfeasibleError`).
    """
    limits = TimingLimits.for_arm(arm, options) if limits is None else limits
    if dynamics is None:
        dynamics = Dynamics.of(arm, limits)
    start = time.perf_counter()
    smooth = smooth_loop(arm, loop, qloop, band)
    spline_seconds = time.perf_counter() - start
    timed = _time_smooth([smooth], [spline_seconds], limits, options, dynamics)[0]
    if isinstance(timed, Exception):
        raise timed
    return timed


def _time_smooth(
    smooths: Sequence[SmoothLoop],
    spline_seconds: Sequence[float],
    limits: TimingLimits,
    options: TimingOptions,
    dynamics: Dynamics | None,
) -> list[TimedLoop | RikError]:
    """Every spline timed in one native call: a :class:`TimedLoop` or the error, per spline.

    Each loop's ``timing_seconds`` is its share (1 / count) of the call's wall time.
    """
    if not smooths:
        return []
    start = time.perf_counter()
    splines = [smooth.spline for smooth in smooths]
    if dynamics is None:
        results = time_paths_native(splines, limits, options)
    else:
        results = time_paths_native(splines, limits, options, dynamics.arm, dynamics.torque)
    if limits.jerk is not None:
        results = [_jerk_limited(timed, limits.jerk, dynamics) for timed in results]
    each = (time.perf_counter() - start) / len(smooths)
    out: list[TimedLoop | RikError] = []
    for smooth, seconds, timed in zip(smooths, spline_seconds, results, strict=True):
        if isinstance(timed, RikError):
            out.append(timed)
        else:
            binding = binding_constraint(timed)
            out.append(TimedLoop(smooth, timed, seconds, each, binding, dynamics))
    return out


def _jerk_limited(
    timed: TimedPath | RikError, jerk: np.ndarray, dynamics: Dynamics | None
) -> TimedPath | RikError:
    """The jerk-limited cycle of a timed path, or its error (not raised); errors pass."""
    if isinstance(timed, RikError):
        return timed
    try:
        return jerk_timed(timed, jerk, dynamics)
    except RikError as exc:
        return exc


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

    Every converged candidate's spline is built (:func:`~.spline.smooth_loop`), then all
    of them are timed in one native call across threads (:func:`~.topp.time_paths_native`);
    a candidate whose spline or timing fails keeps the error's message.

    Raises:
        MissingLimitError: a joint has no usable velocity (or effort) limit and none is
            given (checked once, before any candidate).
    """
    limits = TimingLimits.for_arm(arm, options)
    dynamics = Dynamics.of(arm, limits)
    loops: list[TimedLoop | None] = [None] * len(candidates)
    messages: list[str] = [""] * len(candidates)
    smooths: list[SmoothLoop] = []
    seconds: list[float] = []
    where: list[int] = []
    converged = [k for k, candidate in enumerate(candidates) if candidate.converged]
    refined = smooth_loops(arm, loop, [candidates[k] for k in converged], band)
    for k, (smooth, secs) in zip(converged, refined, strict=True):
        if isinstance(smooth, RikError):
            messages[k] = str(smooth)
            continue
        smooths.append(smooth)
        seconds.append(secs)
        where.append(k)
    for k, timed in zip(
        where, _time_smooth(smooths, seconds, limits, options, dynamics), strict=True
    ):
        if isinstance(timed, TimedLoop):
            loops[k] = timed
        else:
            messages[k] = str(timed)
    return CandidateTimes(tuple(loops), tuple(messages), limits, options)
