"""prepare_job: everything that can fail on bad input fails here, named (with a command
line's own option names when given); the entries it draws are on x(0), reproducible by seed,
and given entries are checked and polished."""

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from rik_pin.errors import (
    DimensionError,
    JointValueError,
    MissingLimitError,
    OffLoopConfigurationError,
    UnreachableLoopError,
    UrdfNotFoundError,
)
from rik_pin.job import (
    DEFAULT_TOOL_LOOP,
    INPUT_NAMES,
    GivenEntries,
    GridEntries,
    SampledEntries,
    SolveJob,
    prepare_job,
)
from rik_pin.job.setup import configuration
from rik_pin.kinematics import ArmSpec, TaskMapKind, bundled_urdf
from rik_pin.loops import LoopKind, LoopSpec
from rik_pin.solver import BandOptions
from rik_pin.timing import TimingOptions

PEND5 = ArmSpec(robot="pend5")
#: The pend3 paper line (Task 1 at R = 0.5).
PEND3_LINE = LoopSpec(LoopKind.LINE, start=(2.0, 0.1), delta=(0.0, 0.5))
CLI = {
    "entries": "--entry",
    "q_start": "--q-start",
    "allow_unreachable": "--allow-unreachable",
    "ignore_limits": "--ignore-limits",
}


def tip_xy(arm, q):
    data = arm.model.createData()
    pin.framesForwardKinematics(arm.model, data, q)
    return data.oMf[arm.frame_id].translation[:2]


@pytest.fixture(scope="module")
def sampled():
    return prepare_job(SolveJob(PEND5, entries=SampledEntries(6, seed=3)))


def test_the_setup_of_a_sampled_job(sampled):
    assert sampled.arm.nq == 5 and sampled.arm.kind is TaskMapKind.XY
    assert sampled.entries.shape == (6, 5)
    assert sampled.reach.reachable and sampled.halvings == 0
    assert sampled.timing_limits is not None  # pend5 has velocity limits
    assert len(sampled.timing_limits.velocity) == 5
    for q in sampled.entries:  # on x(0)
        assert np.linalg.norm(tip_xy(sampled.arm, q) - sampled.loop.start) < 1e-9
        assert sampled.arm.limits.contains(q)


def test_entries_are_reproducible_by_seed(sampled):
    again = prepare_job(SolveJob(PEND5, entries=SampledEntries(6, seed=3)))
    np.testing.assert_array_equal(again.entries, sampled.entries)
    other = prepare_job(SolveJob(PEND5, entries=SampledEntries(6, seed=4)))
    assert not np.allclose(other.entries, sampled.entries)
    more = prepare_job(SolveJob(PEND5, entries=SampledEntries(8, seed=3), timing=None))
    assert more.entries.shape == (8, 5) and more.timing_limits is None


def test_grid_entries_are_on_x0():
    setup = prepare_job(SolveJob(PEND5, entries=GridEntries(90.0), timing=None))
    assert len(setup.entries) > 0
    for q in setup.entries:
        assert np.linalg.norm(tip_xy(setup.arm, q) - setup.loop.start) < 1e-9


def test_given_entries_are_polished_onto_x0(sampled):
    near = sampled.entries[:3] + 1e-6  # within entry_tolerance (1e-3 m)
    setup = prepare_job(replace(sampled.job, entries=GivenEntries(near)))
    assert setup.entries.shape == (3, 5)
    for given, q in zip(near, setup.entries, strict=True):
        assert np.linalg.norm(tip_xy(setup.arm, q) - setup.loop.start) < 1e-9
        assert np.max(np.abs(q - given)) < 1e-4


def test_given_entries_in_one_pass_are_the_one_at_a_time_checks(sampled):
    """Rows already on x(0) skip the per-row checks; the result is what the problem's own
    check and polish give row by row, mixed with rows that need the polish."""
    from rik_pin.solver import Problem

    rows = sampled.entries.copy()
    rows[[1, 4]] += 1e-6  # these two need Newton's polish
    setup = prepare_job(replace(sampled.job, entries=GivenEntries(rows)))
    problem = Problem(setup.arm, setup.loop, sampled.job.band)
    one_by_one = np.array([problem.entry(q) for q in rows])
    np.testing.assert_array_equal(setup.entries, one_by_one)
    assert np.array_equal(setup.entries[0], rows[0]) and not np.array_equal(
        setup.entries[1], rows[1]
    )


def test_an_off_manifold_given_entry_is_refused(sampled):
    far = sampled.entries[:2].copy()
    far[1] += 0.2
    with pytest.raises(OffLoopConfigurationError):
        prepare_job(replace(sampled.job, entries=GivenEntries(far)))


def test_given_entries_outside_the_limits_name_the_row_and_the_way_out(sampled, pend5):
    q = sampled.entries[:3].copy()
    q[2, 0] = pend5.limits.upper[0] + 0.5 if np.isfinite(pend5.limits.upper[0]) else 10.0
    job = replace(sampled.job, entries=GivenEntries(q))
    with pytest.raises(JointValueError, match=r"entries row 2.*BandOptions\.without_limits"):
        prepare_job(job)
    with pytest.raises(JointValueError, match=r"--entry row 2.*--ignore-limits"):
        prepare_job(job, names=CLI)
    one = replace(sampled.job, entries=GivenEntries(q[2:]))
    with pytest.raises(JointValueError, match=r"^entries: "):  # one entry: no row number
        prepare_job(one)


def test_given_entries_of_the_wrong_size(sampled):
    with pytest.raises(DimensionError, match=r"--entry row 0"):
        prepare_job(replace(sampled.job, entries=GivenEntries(np.zeros((2, 3)))), names=CLI)


def test_q_start_checks(sampled, pend5):
    with pytest.raises(DimensionError, match="q_start"):
        prepare_job(replace(sampled.job, q_start=(0.0,) * 4))
    with pytest.raises(DimensionError, match="--q-start"):
        prepare_job(replace(sampled.job, q_start=(0.0,) * 6), names=CLI)
    outside = np.zeros(5)
    outside[1] = 10.0
    with pytest.raises(JointValueError, match=r"--q-start.*--ignore-limits"):
        prepare_job(replace(sampled.job, q_start=tuple(outside)), names=CLI)


@pytest.fixture(scope="module")
def xarm7_middle():
    """xarm7 at the middle of its joint limits: its 10 cm tool square is out of reach there
    (inside the crude reach bound), the 5 cm one is not."""
    arm = ArmSpec(robot="xarm7").build()
    return tuple(0.5 * (arm.limits.lower + arm.limits.upper))


def test_an_unreachable_loop_names_the_way_out(xarm7_middle):
    job = SolveJob(
        ArmSpec(robot="xarm7"),
        loop=DEFAULT_TOOL_LOOP,
        q_start=xarm7_middle,
        entries=SampledEntries(1),
        timing=None,
    )
    with pytest.raises(UnreachableLoopError, match="allow_unreachable=True"):
        prepare_job(job)
    with pytest.raises(UnreachableLoopError, match="--allow-unreachable"):
        prepare_job(job, names=CLI)
    setup = prepare_job(replace(job, allow_unreachable=True), names=CLI)
    assert not setup.reach.reachable
    (note,) = [n for n in setup.notes if "out of reach" in n]
    assert note.endswith("solving it anyway (--allow-unreachable)")
    # no loop given: the default square is halved until it is within reach, and says so
    default = prepare_job(replace(job, loop=None))
    assert default.halvings == 1 and default.reach.reachable
    assert default.loop.s_max == pytest.approx(0.2)
    assert any("shrunk to a 5 cm square (1 halving)" in n for n in default.notes)


def test_a_missing_urdf_fails_first(tmp_path):
    with pytest.raises(UrdfNotFoundError, match="nowhere.urdf"):
        prepare_job(SolveJob(ArmSpec(urdf=str(tmp_path / "nowhere.urdf"))))


@pytest.fixture(scope="module")
def no_velocity_urdf(tmp_path_factory):
    """pend3 with every velocity limit 0 (missing): the loops cannot be timed."""
    text = bundled_urdf("pend3").read_text().replace('velocity="10.0"', 'velocity="0"')
    path = tmp_path_factory.mktemp("urdf") / "pend3_novel.urdf"
    path.write_text(text)
    return str(path)


def test_missing_velocity_limits_leave_the_loops_untimed_with_a_note(no_velocity_urdf):
    job = SolveJob(
        ArmSpec(urdf=no_velocity_urdf, task_map=TaskMapKind.XY),
        loop=PEND3_LINE,
        entries=SampledEntries(2),
    )
    setup = prepare_job(job)
    assert setup.timing_limits is None
    assert any(n.startswith("loops not timed:") for n in setup.notes)
    with pytest.raises(MissingLimitError):
        prepare_job(replace(job, require_timing=True))
    # given velocity limits, they are timed
    timed = prepare_job(replace(job, timing=TimingOptions(velocity=2.0), require_timing=True))
    assert timed.timing_limits is not None
    np.testing.assert_array_equal(timed.timing_limits.velocity, [2.0, 2.0, 2.0])


def test_configuration_from_angles_when_nq_differs(kinova):
    assert kinova.nq != kinova.nv
    angles = np.zeros(kinova.nv)
    q = configuration(kinova, angles, "q_start", limits=False)
    assert q.shape == (kinova.nq,)
    np.testing.assert_allclose(q, kinova.configuration_from_angles(angles))
    with pytest.raises(DimensionError, match="q_start"):
        configuration(kinova, np.zeros(kinova.nv + 1), "q_start", limits=False)


def test_input_names_cover_every_input():
    assert set(INPUT_NAMES) == set(CLI)


def test_without_limits_entries_outside_them_are_accepted(sampled, pend5):
    q = sampled.entries[:1].copy()
    q[0, 0] += 2 * np.pi  # the same tip position, outside [-pi, pi]
    band = BandOptions().without_limits()
    setup = prepare_job(replace(sampled.job, entries=GivenEntries(q), band=band))
    assert setup.entries[0, 0] > np.pi
