"""Solver layer: Newton with null-space optimisation, the elastic band, sweeps, loops as arrays."""

from .band import solve
from .native import (
    NativeUnavailableError,
    native_available,
    newton_batch,
    scores_native,
    solve_native,
    use_threads,
)
from .newton import (
    NewtonOptions,
    NewtonResult,
    anchor_gradient,
    newton_solve,
    null_space_step,
    pseudo_inverse,
)
from .options import BandOptions, Criterion, Tracking
from .problem import Problem, check_entry, check_reach
from .qloop import QLoop, StopReason
from .reach import REACH_TOLERANCE, ReachReport, check_loop_reach, shrink_until_reachable
from .sampling import (
    MAX_GRID_HEADS,
    EntrySet,
    SamplingOptions,
    pendulum_grid,
    sample_entry_configurations,
)
from .storage import pack_loops, unpack_loops
from .sweep import Clock, SweepInterrupted, solve_all, solve_each
from .tracking import TrackingError, segment_error, tracking_error

__all__ = [
    "BandOptions",
    "Clock",
    "Criterion",
    "EntrySet",
    "MAX_GRID_HEADS",
    "NativeUnavailableError",
    "NewtonOptions",
    "NewtonResult",
    "Problem",
    "QLoop",
    "REACH_TOLERANCE",
    "ReachReport",
    "SamplingOptions",
    "StopReason",
    "SweepInterrupted",
    "Tracking",
    "TrackingError",
    "anchor_gradient",
    "check_entry",
    "check_loop_reach",
    "check_reach",
    "native_available",
    "newton_batch",
    "newton_solve",
    "null_space_step",
    "pack_loops",
    "pendulum_grid",
    "pseudo_inverse",
    "sample_entry_configurations",
    "scores_native",
    "segment_error",
    "shrink_until_reachable",
    "solve",
    "solve_all",
    "solve_each",
    "solve_native",
    "tracking_error",
    "unpack_loops",
    "use_threads",
]
