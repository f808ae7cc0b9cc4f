"""The study's tasks: the paper's five and Table 1, custom tasks on any arm, default loops."""

import numpy as np
import pytest

from rik_pin import load_robot, start_posture
from rik_pin.errors import RikError, UnknownChoiceError
from rik_pin.job import DEFAULT_LOOPS, default_loop
from rik_pin.kinematics import ArmSpec, TaskMapKind
from rik_pin.loops import LoopFrame, LoopKind
from rik_pin.study import (
    DEFAULT_TASKS,
    PAPER_TABLE1,
    PAPER_TASKS,
    CustomTask,
    PaperTask,
    StudyOptions,
    all_tasks,
    paper_task,
    resolve_task,
    study_entries,
    study_units,
    task_number,
    unit_key,
)


def closes(loop) -> bool:
    ends = loop.point(np.array([0.0, loop.s_max]))
    return bool(np.allclose(ends[0], ends[1], atol=1e-12))


# --- the paper's tasks ----------------------------------------------------------------------


def test_paper_tasks_are_numbered_one_to_five_and_table1_is_zero():
    assert sorted(PAPER_TASKS) == [0, 1, 2, 3, 4, 5]
    assert all_tasks() == [1, 2, 3, 4, 5, 0]
    assert all(isinstance(t, PaperTask) and t.number == n for n, t in PAPER_TASKS.items())
    arms = {n: (t.arm, t.task_map) for n, t in PAPER_TASKS.items()}
    assert arms == {
        0: ("pend5", TaskMapKind.XY),
        1: ("pend3", TaskMapKind.XY),
        2: ("pend3", TaskMapKind.XY),
        3: ("pend5", TaskMapKind.XY),
        4: ("arm22", TaskMapKind.XYZ),
        5: ("arm22", TaskMapKind.XYZ),
    }


@pytest.mark.parametrize(
    "number, first, last, count",
    [(1, 0.1, 1.5, 15), (2, 0.1, 0.8, 15), (3, 0.1, 2.5, 25), (4, 0.1, 1.1, 11), (5, 0.1, 0.9, 9)],
)
def test_r_values_are_the_papers_sweeps(number, first, last, count):
    values = PAPER_TASKS[number].r_values
    assert len(values) == count
    assert values[0] == pytest.approx(first) and values[-1] == pytest.approx(last)
    steps = np.diff(values)
    np.testing.assert_allclose(steps, steps[0], atol=1e-9)  # an even grid, no float drift
    assert all(v == round(v, 10) for v in values)


def test_table1_matches_the_paper():
    assert PAPER_TASKS[0].r_values == (2.5, 3.0, 3.5, 4.0)
    assert set(PAPER_TABLE1) == set(PAPER_TASKS[0].r_values)
    assert PAPER_TABLE1[4.0] == (326, 44.4, 128.6, 88.8, 19.3)


@pytest.mark.parametrize(
    "number, R, start, s_max",
    [
        (1, 0.3, [2.0, 0.1], 0.6),  # out and back along +y
        (2, 0.2, [1.8, 0.1], 6 * 0.2),  # rectangle R x 2R from (2 - R, 0.1)
        (3, 0.5, [3.5, 0.1], 1.0),
        (4, 0.3, [1.0, 0.0, 0.5], 2 * np.sqrt(3) * 0.3),
        (5, 0.3, [1.0, 0.0, 0.5], 2 * (np.sqrt(3) + 1) * 0.3),
        (0, 3.0, [3.0, 0.1], 4.0),  # Table 1: line of length 2 from (R, 0.1)
    ],
)
def test_each_task_loop_starts_at_the_papers_x0_and_closes(number, R, start, s_max):
    loop = PAPER_TASKS[number].loop(R)
    np.testing.assert_allclose(loop.start, start, atol=1e-12)
    assert loop.s_max == pytest.approx(s_max)
    assert closes(loop)


def test_tasks_with_several_run_directions_weight_e4():
    weighted = {n for n, t in PAPER_TASKS.items() if t.direction_weights}
    assert weighted == {2, 5}


def test_unknown_paper_task_names_the_valid_ones():
    with pytest.raises(UnknownChoiceError, match=r"unknown paper task 7; valid choices: 0, 1, 2"):
        paper_task(7)
    with pytest.raises(RikError):
        resolve_task(99)


def test_resolve_task_and_task_number():
    assert resolve_task(3) is PAPER_TASKS[3]
    custom = CustomTask(ArmSpec(robot="pend5"))
    assert resolve_task(custom) is custom
    assert task_number(3) == 3 and task_number(custom) == 100


def test_study_units_and_keys():
    units = study_units([1, 0])
    assert len(units) == 15 + 4
    assert units[0] == (1, 0.1) and units[-1] == (0, 4.0)
    assert unit_key(3, 0.5) == "task3_R0.500"
    assert unit_key(0, 2.5) == "task0_R2.500"
    assert unit_key(100, 0.05) == "task100_R0.050"


def test_default_grids_give_the_papers_entry_counts():
    # StudyOptions documents: 2 deg -> 152 entries of pend3 at (2, 0.1) (the paper's "150"),
    # 22.5 deg -> 618 entries of pend5 at (3.5, 0.1) (the paper's "about 600")
    options = StudyOptions()
    for number, count in ((1, 152), (3, 618)):
        task = PAPER_TASKS[number]
        arm = task.spec.build()
        loop = task.loop(task.r_values[0])
        q0 = study_entries(task, arm, loop.start, options)
        assert q0.shape == (count, arm.nq)
        np.testing.assert_allclose(arm.fk_batch(q0), np.tile(loop.start, (count, 1)), atol=1e-9)


# --- default loops --------------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(DEFAULT_TASKS))
def test_bundled_arms_run_their_paper_task_by_default(name):
    arm = load_robot(name)
    number, R = DEFAULT_TASKS[name]
    loop = default_loop(arm)
    expected = PAPER_TASKS[number].loop(R)
    np.testing.assert_allclose(loop.start, expected.start)
    assert loop.s_max == pytest.approx(expected.s_max)
    assert loop.parameters() == expected.parameters()


def test_pend5_default_is_the_task3_line_of_length_one():
    loop = default_loop(load_robot("pend5"))
    assert loop.parameters()["vertices"] == [[3.5, 0.1], [3.5, 1.1]]


def test_other_arms_run_a_10cm_square_at_the_tool():
    arm = load_robot("ur5")
    loop = default_loop(arm)
    np.testing.assert_allclose(loop.start, arm.fk(start_posture(arm)), atol=1e-12)
    assert loop.s_max == pytest.approx(0.4)
    assert closes(loop)


def test_bundled_arm_with_a_start_posture_runs_the_tool_square(pend5):
    q = pend5.configuration_from_angles([0.3, 0.2, 0.1, 0.2, 0.3])
    loop = default_loop(pend5, q)
    np.testing.assert_allclose(loop.start, pend5.fk(q), atol=1e-12)
    assert loop.s_max == pytest.approx(0.4)


def test_bundled_arm_with_another_task_map_runs_the_tool_square():
    arm = load_robot("pend5", task_map="xyz", check_redundancy=True)
    loop = default_loop(arm)
    assert len(loop.start) == 3 and loop.s_max == pytest.approx(0.4)


# --- custom tasks ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def ur5_spec():
    return ArmSpec(robot="ur5", task_map=TaskMapKind.XYZ)


def test_custom_task_defaults(ur5_spec):
    task = CustomTask(ur5_spec)
    assert task.kind is LoopKind.RECTANGLE and task.r_values == (0.05, 0.1, 0.2)
    assert task.number == 100 and task.direction_weights
    assert task.title == "ur5 (xyz), rectangle of size R in the tool frame"


@pytest.mark.parametrize(
    "kind, extra, s_max",
    [
        (LoopKind.LINE, {"direction": (3.0, 4.0, 0.0)}, 2 * 0.1),
        (LoopKind.RECTANGLE, {"aspect": 2.0}, 2 * (0.1 + 0.2)),
        (LoopKind.CIRCLE, {}, 2 * np.pi * 0.1),
        (LoopKind.PARALLELOGRAM, {"side1": (1.0, 0.0, 0.0), "side2": (0.0, 0.5, 0.0)}, 0.3),
    ],
)
def test_custom_task_loop_has_size_r_at_the_tool(ur5_spec, kind, extra, s_max):
    task = CustomTask(ur5_spec, kind=kind, **extra)
    spec = task.loop_spec(0.1)
    assert spec.kind is kind and spec.frame is LoopFrame.TOOL
    arm = ur5_spec.build()
    loop = task.loop(0.1, arm)
    np.testing.assert_allclose(loop.start, arm.fk(start_posture(arm)), atol=1e-12)
    assert loop.s_max == pytest.approx(s_max, rel=1e-6)
    assert closes(loop)
    assert task.direction_weights == (kind in (LoopKind.RECTANGLE, LoopKind.PARALLELOGRAM))


def test_custom_line_direction_is_normalised(ur5_spec):
    spec = CustomTask(ur5_spec, kind=LoopKind.LINE, direction=(0.0, 3.0, 4.0)).loop_spec(0.5)
    np.testing.assert_allclose(spec.delta, [0.0, 0.3, 0.4])


def test_custom_task_start_posture(ur5_spec):
    arm = ur5_spec.build()
    q_start = (0.1, -1.0, 1.5, -1.9, -1.5, 0.2)
    loop = CustomTask(ur5_spec, q_start=q_start).loop(0.05, arm)
    np.testing.assert_allclose(loop.start, arm.fk(arm.configuration_from_angles(q_start)))


def test_custom_entries_are_seeded_samples_on_the_self_motion_manifold(ur5_spec):
    arm = ur5_spec.build()
    task = CustomTask(ur5_spec, samples=5, seed=3)
    loop = task.loop(0.05, arm)
    first = study_entries(task, arm, loop.start, StudyOptions())
    again = study_entries(task, arm, loop.start, StudyOptions())
    other = study_entries(CustomTask(ur5_spec, samples=5, seed=4), arm, loop.start, StudyOptions())
    assert first.shape == (5, arm.nq)
    np.testing.assert_array_equal(first, again)
    assert not np.allclose(first, other)
    np.testing.assert_allclose(arm.fk_batch(first), np.tile(loop.start, (5, 1)), atol=1e-6)


@pytest.mark.parametrize("name", sorted(DEFAULT_TASKS))
def test_default_loops_are_the_paper_task_members(name):
    """The job layer's default loops are the study's tasks at their default R."""
    number, R = DEFAULT_TASKS[name]
    task = paper_task(number)
    kind, spec = DEFAULT_LOOPS[name]
    assert kind is task.task_map
    assert spec.build() == task.loop(R)
