"""Timing layer: a Q-loop as a C²-periodic spline, timed time-optimally by the native TOPP-RA.

``spline`` (the periodic spline in joint coordinates and its refinement), ``limits``
(velocity, acceleration and torque limits, :class:`TimingOptions`, :class:`CycleMode`),
``profile`` (the timed profile :class:`TimedPath`, its active limits and the binding one),
``topp`` (the native TOPP-RA in C++: :func:`time_path`), ``dynamics`` (the payload and the
effort), ``trajectory`` (the sampled :class:`TimedTrajectory`, its CSV and JSON files),
``cycle`` (cycle times of candidates), ``plots`` (figures). toppra is not used here: it is
the tests' oracle, in :mod:`rik_pin.reference.timing`.
"""

from .cycle import CandidateTimes, TimedLoop, time_candidates, time_loop
from .limits import (
    ACCELERATION_DEFAULTS,
    DEFAULT_ACCELERATION,
    CycleMode,
    TimingLimits,
    TimingOptions,
)
from .profile import TimedPath
from .spline import PeriodicSpline, SmoothLoop, configurations_of, joint_coordinates, smooth_loop
from .topp import time_path
from .trajectory import (
    DEFAULT_RATE,
    TRAJECTORY_SUFFIXES,
    TimedTrajectory,
    read_trajectory,
    sample_trajectory,
)

__all__ = [
    "ACCELERATION_DEFAULTS",
    "CandidateTimes",
    "CycleMode",
    "DEFAULT_ACCELERATION",
    "DEFAULT_RATE",
    "PeriodicSpline",
    "SmoothLoop",
    "TRAJECTORY_SUFFIXES",
    "TimedLoop",
    "TimedPath",
    "TimedTrajectory",
    "TimingLimits",
    "TimingOptions",
    "configurations_of",
    "joint_coordinates",
    "read_trajectory",
    "sample_trajectory",
    "smooth_loop",
    "time_candidates",
    "time_loop",
    "time_path",
]
