"""rik_pin: repeatable inverse kinematics on Pinocchio.

Solve closed joint-space loops (Q-loops) for closed task-space paths (X-loops) with the
elastic-band method, and score entry configurations before any loop is solved.
"""

from .elastic_band import (
    BandOptions,
    QLoop,
    StopReason,
    TrackingError,
    check_entry,
    first_band_step,
    solve,
    solve_all,
    tracking_error,
)
from .errors import (
    DimensionError,
    InvalidBasisError,
    InvalidLoopError,
    OffLoopConfigurationError,
    RedundancyError,
    RikError,
    SingularJacobianError,
    UnknownChoiceError,
    UnknownFrameError,
    UnknownLoopKindError,
    UnknownScoreError,
    UnknownTaskMapError,
    UnreachableTargetError,
    UrdfNotFoundError,
)
from .loops import (
    LOOP_KINDS,
    CircleLoop,
    PolygonLoop,
    XLoop,
    circle,
    line,
    make_loop,
    parallelogram,
    rectangle,
    waypoints_csv,
)
from .newton import NewtonOptions, NewtonResult, newton_solve, pseudo_inverse
from .results import SolveRun, write_csv_atomic, write_json_atomic
from .robot import TASK_MAPS, Arm
from .sampling import EntrySet, SamplingOptions, pendulum_grid, sample_entry_configurations
from .tasks import DEFAULT_TASKS, PAPER_TABLE1, PAPER_TASKS, PaperTask, paper_task

__version__ = "0.1.0"

__all__ = [
    "Arm",
    "BandOptions",
    "CircleLoop",
    "DEFAULT_TASKS",
    "DimensionError",
    "EntrySet",
    "InvalidBasisError",
    "InvalidLoopError",
    "LOOP_KINDS",
    "NewtonOptions",
    "NewtonResult",
    "OffLoopConfigurationError",
    "PAPER_TABLE1",
    "PAPER_TASKS",
    "PaperTask",
    "PolygonLoop",
    "QLoop",
    "RedundancyError",
    "RikError",
    "SamplingOptions",
    "SingularJacobianError",
    "SolveRun",
    "StopReason",
    "TASK_MAPS",
    "TrackingError",
    "UnknownChoiceError",
    "UnknownFrameError",
    "UnknownLoopKindError",
    "UnknownScoreError",
    "UnknownTaskMapError",
    "UnreachableTargetError",
    "UrdfNotFoundError",
    "XLoop",
    "check_entry",
    "circle",
    "first_band_step",
    "line",
    "make_loop",
    "newton_solve",
    "paper_task",
    "parallelogram",
    "pendulum_grid",
    "pseudo_inverse",
    "rectangle",
    "sample_entry_configurations",
    "solve",
    "solve_all",
    "tracking_error",
    "waypoints_csv",
    "write_csv_atomic",
    "write_json_atomic",
]
