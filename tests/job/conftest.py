"""Results of real jobs, each run once for all the job tests (the panda collision job is
the slowest: about 4 s)."""

from dataclasses import replace

import pytest

from rik_pin.collision import CollisionSpec
from rik_pin.job import Choice, JobResult, SampledEntries, SolveJob, run_job
from rik_pin.kinematics import ArmSpec

#: The pend5 job of the brief: the paper's Task 3 line, 12 sampled entries, timed.
PEND5_JOB = SolveJob(ArmSpec(robot="pend5"), entries=SampledEntries(12, seed=1))

#: The panda job with the table scene: 20 entries, collisions checked, timed.
PANDA_JOB = SolveJob(
    ArmSpec(robot="panda"),
    entries=SampledEntries(20, seed=0),
    collisions=CollisionSpec(obstacles="examples/table.yaml"),
)


@pytest.fixture(scope="session")
def plain() -> JobResult:
    """Every entry solved and timed."""
    return run_job(PEND5_JOB)


@pytest.fixture(scope="session")
def untimed() -> JobResult:
    return run_job(replace(PEND5_JOB, timing=None))


@pytest.fixture(scope="session")
def selected() -> JobResult:
    """The 3 entries of 12 with the lowest L_hat (band variant), untimed."""
    return run_job(replace(PEND5_JOB, choice=Choice.selecting("lhat", 3), timing=None))


@pytest.fixture(scope="session")
def optimised() -> JobResult:
    """The optimum of L_hat from the 3 best entries, and nothing else, untimed."""
    return run_job(replace(PEND5_JOB, choice=Choice.optimizing("lhat"), timing=None))


@pytest.fixture(scope="session")
def collision() -> JobResult:
    return run_job(PANDA_JOB)


@pytest.fixture(scope="session")
def panda_arm():
    """The arm of :data:`PANDA_JOB` (its default task map, not the root conftest's pose)."""
    return PANDA_JOB.arm.build()
