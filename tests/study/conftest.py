"""Fixtures of the study tests: coarse study options, solved units, synthetic units."""

from pathlib import Path

import numpy as np
import pytest

from rik_pin.collision import CollisionSpec
from rik_pin.kinematics import ArmSpec, TaskMapKind
from rik_pin.loops import LoopKind
from rik_pin.scores import ScoreTimings
from rik_pin.solver import StopReason
from rik_pin.study import CustomTask, StudyOptions, UnitResult, run_unit

ROOT = Path(__file__).resolve().parents[2]

#: Coarse grids: every unit solves in well under a second or two.
SMALL = StudyOptions(pend3_grid_deg=8.0, pend5_grid_deg=45.0, arm22_samples=30)


@pytest.fixture(scope="session")
def small_options() -> StudyOptions:
    return SMALL


@pytest.fixture(scope="session")
def unit_task1() -> UnitResult:
    """Task 1 at R = 0.1 on an 8 deg grid (38 entries)."""
    return run_unit(1, 0.1, SMALL)


@pytest.fixture(scope="session")
def unit_table1() -> UnitResult:
    """Table 1 at R = 4.0 on a 45 deg grid."""
    return run_unit(0, 4.0, SMALL)


@pytest.fixture(scope="session")
def ur5_task() -> CustomTask:
    """A 5 cm square in the tool frame of ur5 at its start posture, 25 entries."""
    return CustomTask(
        ArmSpec(robot="ur5", task_map=TaskMapKind.XYZ),
        kind=LoopKind.RECTANGLE,
        r_values=(0.05,),
        samples=25,
    )


@pytest.fixture(scope="session")
def unit_ur5(ur5_task) -> UnitResult:
    return run_unit(ur5_task, 0.05)


@pytest.fixture(scope="session")
def panda_collision_task() -> CustomTask:
    """A 10 cm square at panda's tool, 24 entries, checked against examples/table.yaml."""
    return CustomTask(ArmSpec(robot="panda"), r_values=(0.1,), samples=24, seed=0)


@pytest.fixture(scope="session")
def unit_panda_collisions(panda_collision_task) -> UnitResult:
    """That task's unit: some entries rejected by the pre-check, never solved."""
    spec = CollisionSpec(obstacles=str(ROOT / "examples" / "table.yaml"))
    return run_unit(panda_collision_task, 0.1, StudyOptions(collisions=spec))


@pytest.fixture()
def make_unit():
    """Build a synthetic UnitResult from lengths [deg] (NaN = not converged) and scores.

    ``scores`` (N, 5) is used at q0, q_m and both band nodes, so every variant equals it.
    """

    def make(lengths, scores=None, task=1, R=0.1, solve_seconds=None, status=None, cycle_time=None):
        lengths = np.asarray(lengths, dtype=float)
        n = len(lengths)
        if scores is None:
            scores = np.tile(lengths[:, None], (1, 5))
        scores = np.asarray(scores, dtype=float)
        if status is None:
            status = tuple(
                StopReason.CONVERGED.value if np.isfinite(v) else StopReason.NODE_CAP.value
                for v in lengths
            )
        return UnitResult(
            task=task,
            R=R,
            q0=np.arange(3.0 * n).reshape(n, 3) / 10,
            q_m=np.arange(3.0 * n).reshape(n, 3) / 20,
            status=tuple(status),
            length_deg=lengths,
            scores_q0=scores,
            scores_qm=scores,
            scores_band=np.stack([scores, scores]),
            solve_seconds=np.ones(n) if solve_seconds is None else np.asarray(solve_seconds),
            timings=ScoreTimings(0.01, 0.02, 0.03),
            optimized_q0=np.zeros(3),
            optimized_length_deg=float(np.nanmin(lengths))
            if np.isfinite(lengths).any()
            else np.nan,
            optimize_seconds=0.5,
            cycle_time=None if cycle_time is None else np.asarray(cycle_time, dtype=float),
        )

    return make
