"""Default loops: the bundled arms' paper loops are within reach (checked again with
Pinocchio at the reach check's own configurations); any other arm runs a 10 cm square in the
tool's x-y plane that starts at the tool; a job without a loop runs the default one."""

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from rik_pin.job import (
    DEFAULT_LOOPS,
    DEFAULT_TOOL_LOOP,
    SampledEntries,
    SolveJob,
    default_loop,
    default_loop_checked,
    prepare_job,
)
from rik_pin.job import setup as job_setup
from rik_pin.kinematics import ArmSpec, TaskMapKind, start_posture
from rik_pin.loops import LoopFrame, LoopKind


def tool_placement(arm, q) -> pin.SE3:
    data = arm.model.createData()
    pin.framesForwardKinematics(arm.model, data, q)
    return data.oMf[arm.frame_id]


def test_the_table_names_the_bundled_arms():
    assert set(DEFAULT_LOOPS) == {"pend3", "pend5", "arm22"}
    assert DEFAULT_TOOL_LOOP.frame is LoopFrame.TOOL
    assert DEFAULT_TOOL_LOOP.kind is LoopKind.RECTANGLE
    assert DEFAULT_TOOL_LOOP.width == DEFAULT_TOOL_LOOP.height == 0.1


@pytest.mark.parametrize("name", ["pend3", "pend5", "arm22"])
def test_bundled_default_loops_are_reachable(request, name):
    arm = request.getfixturevalue(name)
    kind, spec = DEFAULT_LOOPS[name]
    assert arm.kind is kind
    loop, report, halvings = default_loop_checked(arm)
    assert halvings == 0 and report.reachable
    expected = spec.build()
    s = np.linspace(0.0, expected.s_max, 33)
    assert loop.s_max == expected.s_max
    np.testing.assert_array_equal(loop.point(s), expected.point(s))
    # the reach check's configurations really reach the loop there (Pinocchio, not rik_pin)
    dims = loop.dim
    for s_k, q in zip(report.s, report.configurations, strict=True):
        tip = tool_placement(arm, q).translation[:dims]
        assert np.linalg.norm(tip - loop.point(np.array([s_k]))[0]) <= report.tolerance
    assert default_loop(arm).point(s).tolist() == loop.point(s).tolist()


def check_tool_square(arm, loop, q, side=0.1):
    placement = tool_placement(arm, q)
    origin, axes = placement.translation, placement.rotation
    v = np.array(loop.vertices)
    assert v.shape == (4, 3)
    np.testing.assert_allclose(v[0], origin, atol=1e-12)  # starts at the tool
    np.testing.assert_allclose(loop.start, origin, atol=1e-12)
    np.testing.assert_allclose(v[1] - v[0], side * axes[:, 0], atol=1e-12)  # along tool x
    np.testing.assert_allclose(v[3] - v[0], side * axes[:, 1], atol=1e-12)  # along tool y
    np.testing.assert_allclose(v[2], v[1] + v[3] - v[0], atol=1e-12)
    assert loop.s_max == pytest.approx(4 * side, rel=1e-12)
    np.testing.assert_allclose(loop.point(np.array([loop.s_max]))[0], origin, atol=1e-12)


def test_ur5_runs_a_10_cm_square_starting_at_the_tool(ur5):
    assert ur5.kind is TaskMapKind.XYZ
    loop, report, halvings = default_loop_checked(ur5)
    assert halvings == 0 and report.reachable
    check_tool_square(ur5, loop, start_posture(ur5))


def test_a_bundled_arm_with_a_start_posture_runs_the_tool_square(ur5):
    q = start_posture(ur5) + 0.1
    loop, report, halvings = default_loop_checked(ur5, q)
    assert halvings == 0
    check_tool_square(ur5, loop, q)


def test_a_job_without_a_loop_runs_the_default_one(pend5):
    setup = prepare_job(SolveJob(ArmSpec(robot="pend5"), entries=SampledEntries(2), timing=None))
    _, spec = DEFAULT_LOOPS["pend5"]
    s = np.linspace(0, setup.loop.s_max, 9)
    np.testing.assert_array_equal(setup.loop.point(s), spec.build().point(s))
    assert setup.halvings == 0 and setup.notes == ()


def test_a_job_with_q_start_runs_the_tool_square_there(ur5):
    q = start_posture(ur5) + 0.05
    job = SolveJob(
        ArmSpec(robot="ur5", task_map="xyz"),
        q_start=tuple(q),
        entries=SampledEntries(1),
        timing=None,
    )
    setup = prepare_job(job)
    check_tool_square(setup.arm, setup.loop, q)


def test_a_shrunk_default_square_is_noted(monkeypatch, pend5):
    real = job_setup.default_loop_checked

    def halved_twice(arm, q_start=None, joint_limits=True):
        loop, report, _ = real(arm, q_start, joint_limits=joint_limits)
        return loop, report, 2

    monkeypatch.setattr(job_setup, "default_loop_checked", halved_twice)
    job = SolveJob(ArmSpec(robot="pend5"), entries=SampledEntries(1), timing=None)
    setup = prepare_job(job)
    assert setup.halvings == 2
    (note,) = setup.notes
    assert "10 cm square is out of reach" in note and "2.5 cm square (2 halvings)" in note


def test_an_unreachable_default_square_is_noted_and_solved_anyway(monkeypatch, pend5):
    real = job_setup.default_loop_checked

    def never(arm, q_start=None, joint_limits=True):
        loop, report, _ = real(arm, q_start, joint_limits=joint_limits)
        return loop, replace(report, reachable=False, unreachable_ranges=((0.0, 1.0, 0.5),)), 4

    monkeypatch.setattr(job_setup, "default_loop_checked", never)
    job = SolveJob(ArmSpec(robot="pend5"), entries=SampledEntries(1), timing=None)
    (note,) = prepare_job(job).notes
    assert "out of reach even as a 0.625 cm square" in note and "solving it anyway" in note
