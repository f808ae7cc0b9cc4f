"""Timing layer: a Q-loop as a C²-periodic spline, timed time-optimally with toppra.

``spline`` (the periodic spline in joint coordinates and its refinement), ``limits``
(velocity and acceleration limits, :class:`TimingOptions`, :class:`CycleMode`),
``parametrize`` (toppra), ``trajectory`` (the sampled :class:`TimedTrajectory`, its CSV and
JSON files), ``cycle`` (cycle times of candidates), ``plots`` (figures).
"""

from .cycle import CandidateTimes, TimedLoop, time_candidates, time_loop
from .limits import (
    ACCELERATION_DEFAULTS,
    DEFAULT_ACCELERATION,
    CycleMode,
    TimingLimits,
    TimingOptions,
)
from .parametrize import TimedPath, time_path
from .spline import PeriodicSpline, SmoothLoop, configurations_of, joint_coordinates, smooth_loop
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
