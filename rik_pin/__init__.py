"""rik_pin: repeatable inverse kinematics on Pinocchio.

Solve closed joint-space loops (Q-loops) for closed task-space paths (X-loops) with the
elastic-band method, and score entry configurations before any loop is solved.

Layers, each importing only from those below it: ``kinematics`` (task maps, limits, the
arm, loading), ``loops`` (X-loops), ``solver`` (Newton, the band, sweeps, loops as arrays),
``collision`` (collision models, obstacle scenes, checks along loops), ``timing`` (periodic
splines, time-optimal cycles by the native TOPP-RA, trajectory files), ``scores`` (e1 to e4, L_hat,
variants, selection), ``job`` (the whole solve as one value: SolveJob, run_job,
JobResult and its results file), ``study`` (the paper's study), ``viz`` (meshcat playback)
and ``cli`` (the ``rik-pin`` command).

The package imports nothing heavy when it is imported: each public name is loaded from its
layer on first use (PEP 562), so ``import rik_pin`` and the ``rik-pin`` command start at
once, and a Ctrl-C while they start is an exit, not a traceback. The names are those of
:data:`__all__`; each layer's package (``rik_pin.solver``, ``rik_pin.errors``, ...) has more.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from ._version import __version__ as __version__

#: Every public name and the layer it comes from.
_EXPORTS: dict[str, str] = {
    "Arm": "kinematics",
    "ArmSpec": "kinematics",
    "BandOptions": "solver",
    "Choice": "job",
    "CollisionModel": "collision",
    "CollisionOptions": "collision",
    "CollisionSpec": "collision",
    "CycleMode": "timing",
    "EntryScores": "scores",
    "GivenEntries": "job",
    "GridEntries": "job",
    "JobResult": "job",
    "LoopFrame": "loops",
    "LoopKind": "loops",
    "LoopSpec": "loops",
    "NewtonOptions": "solver",
    "QLoop": "solver",
    "RankBy": "job",
    "ReachReport": "solver",
    "RikError": "errors",
    "SampledEntries": "job",
    "Scene": "collision",
    "Score": "scores",
    "SolveJob": "job",
    "StopReason": "solver",
    "TaskMapKind": "kinematics",
    "TimedLoop": "timing",
    "TimedTrajectory": "timing",
    "TimingLimits": "timing",
    "TimingOptions": "timing",
    "Variant": "scores",
    "XLoop": "loops",
    "check_loop": "collision",
    "check_loop_reach": "solver",
    "circle": "loops",
    "collision_model": "collision",
    "default_loop": "job",
    "ellipsoid_projection": "scores",
    "ellipsoid_section": "scores",
    "entry_scores": "scores",
    "line": "loops",
    "load_robot": "kinematics",
    "load_scene": "collision",
    "load_urdf": "kinematics",
    "optimize_entry": "scores",
    "parallelogram": "loops",
    "pendulum_grid": "solver",
    "pose_loop": "loops",
    "precheck_entries": "collision",
    "prepare_job": "job",
    "rank_candidates": "scores",
    "read_trajectory": "timing",
    "rectangle": "loops",
    "retime": "job",
    "robot_names": "kinematics",
    "run_job": "job",
    "sample_entry_configurations": "solver",
    "solve": "solver",
    "solve_all": "solver",
    "start_posture": "kinematics",
    "time_candidates": "timing",
    "time_loop": "timing",
    "tool_loop": "loops",
    "waypoints_csv": "loops",
}

#: The layers, importable as attributes (``rik_pin.solver``) without importing them first.
_LAYERS = ("cli", "collision", "errors", "job", "kinematics", "loops", "reference", "scores",
           "solver", "study", "timing", "viz")  # fmt: skip

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    """A public name or a layer, imported on first use."""
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value
        return value
    if name in _LAYERS:
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__, *_LAYERS})


if TYPE_CHECKING:  # the same names, for type checkers (tests/test_layers.py checks they agree)
    from .collision import CollisionModel as CollisionModel
    from .collision import CollisionOptions as CollisionOptions
    from .collision import CollisionSpec as CollisionSpec
    from .collision import Scene as Scene
    from .collision import check_loop as check_loop
    from .collision import collision_model as collision_model
    from .collision import load_scene as load_scene
    from .collision import precheck_entries as precheck_entries
    from .errors import RikError as RikError
    from .job import Choice as Choice
    from .job import GivenEntries as GivenEntries
    from .job import GridEntries as GridEntries
    from .job import JobResult as JobResult
    from .job import RankBy as RankBy
    from .job import SampledEntries as SampledEntries
    from .job import SolveJob as SolveJob
    from .job import default_loop as default_loop
    from .job import prepare_job as prepare_job
    from .job import retime as retime
    from .job import run_job as run_job
    from .kinematics import Arm as Arm
    from .kinematics import ArmSpec as ArmSpec
    from .kinematics import TaskMapKind as TaskMapKind
    from .kinematics import load_robot as load_robot
    from .kinematics import load_urdf as load_urdf
    from .kinematics import robot_names as robot_names
    from .kinematics import start_posture as start_posture
    from .loops import LoopFrame as LoopFrame
    from .loops import LoopKind as LoopKind
    from .loops import LoopSpec as LoopSpec
    from .loops import XLoop as XLoop
    from .loops import circle as circle
    from .loops import line as line
    from .loops import parallelogram as parallelogram
    from .loops import pose_loop as pose_loop
    from .loops import rectangle as rectangle
    from .loops import tool_loop as tool_loop
    from .loops import waypoints_csv as waypoints_csv
    from .scores import EntryScores as EntryScores
    from .scores import Score as Score
    from .scores import Variant as Variant
    from .scores import ellipsoid_projection as ellipsoid_projection
    from .scores import ellipsoid_section as ellipsoid_section
    from .scores import entry_scores as entry_scores
    from .scores import optimize_entry as optimize_entry
    from .scores import rank_candidates as rank_candidates
    from .solver import BandOptions as BandOptions
    from .solver import NewtonOptions as NewtonOptions
    from .solver import QLoop as QLoop
    from .solver import ReachReport as ReachReport
    from .solver import StopReason as StopReason
    from .solver import check_loop_reach as check_loop_reach
    from .solver import pendulum_grid as pendulum_grid
    from .solver import sample_entry_configurations as sample_entry_configurations
    from .solver import solve as solve
    from .solver import solve_all as solve_all
    from .timing import CycleMode as CycleMode
    from .timing import TimedLoop as TimedLoop
    from .timing import TimedTrajectory as TimedTrajectory
    from .timing import TimingLimits as TimingLimits
    from .timing import TimingOptions as TimingOptions
    from .timing import read_trajectory as read_trajectory
    from .timing import time_candidates as time_candidates
    from .timing import time_loop as time_loop
