"""Real arms from example-robot-data: ur5 (xyz), panda (pose, fingers locked), kinova
(continuous joints), and the errors of bad input."""

import numpy as np
import pinocchio as pin
import pytest

from rik_pin import (
    ArmSpec,
    RedundancyError,
    StopReason,
    UnknownChoiceError,
    UnreachableTargetError,
    line,
    load_robot,
    sample_entry_configurations,
    solve,
    solve_all,
    start_posture,
    tool_loop,
    tracking_error,
)
from rik_pin.metrics import directional_score, jacobian_svd, scores_at


@pytest.fixture(scope="session")
def ur5():
    return load_robot("ur5", task="xyz")


@pytest.fixture(scope="session")
def panda():
    return load_robot("panda", task="pose")


@pytest.fixture(scope="session")
def kinova():
    return load_robot("kinova", task="xyz")


def relative(arm, name, kind, **parameters):
    return tool_loop(arm, kind, start_posture(arm, name), **parameters)


def check_loop(arm, loop, result, tolerance=1e-3):
    assert result.converged, result.message
    np.testing.assert_array_equal(result.q[0], result.q[-1])
    for qk, target in zip(result.q, result.x, strict=True):
        assert np.linalg.norm(arm.residual(qk, target)) < 1e-9
    fine = tracking_error(arm, loop, result.s, result.q, points_per_segment=60)
    assert fine.max_error <= tolerance
    assert all(arm.within_limits(qk) for qk in result.q)
    steps = [
        np.linalg.norm(pin.difference(arm.model, a, b))
        for a, b in zip(result.q[:-1], result.q[1:], strict=True)
    ]
    assert result.length_rad == pytest.approx(sum(steps), rel=1e-12)
    return steps


def test_ur5_xyz_line(ur5):
    assert (ur5.nv, ur5.m, ur5.redundancy, ur5.frame_name) == (6, 3, 3, "tool0")
    loop = relative(ur5, "ur5", "line", delta=[0.15, 0.05, 0.0])
    entries = sample_entry_configurations(
        ur5, loop.start, 4, np.random.default_rng(0)
    ).configurations
    for result in solve_all(ur5, loop, entries):
        check_loop(ur5, loop, result)


def test_panda_pose_line_with_fingers_locked(panda):
    assert (panda.nv, panda.m, panda.redundancy) == (7, 6, 1)
    assert set(panda.locked) == {"panda_finger_joint1", "panda_finger_joint2"}
    loop = relative(panda, "panda", "line", delta=[0.1, 0.0, 0.0])
    rotation = loop.rotation(np.array([0.0]))[0]
    entries = sample_entry_configurations(
        panda, loop.start, 3, np.random.default_rng(1)
    ).configurations
    for result in solve_all(panda, loop, entries):
        check_loop(panda, loop, result)
        # orientation is held: every interpolated configuration keeps the tool's rotation
        s = np.linspace(0, loop.s_max, 200)
        from rik_pin.playback import band_configurations

        for q in band_configurations(panda, result, s):
            placement = panda.placement(q)
            angle = np.linalg.norm(pin.log3(rotation @ placement.rotation.T))
            assert angle <= 1e-3 / panda.orientation_weight + 1e-12


def test_kinova_continuous_joints_never_jump(kinova):
    assert kinova.nq == 9 and kinova.nv == 6 and not kinova.is_vector_space
    loop = relative(kinova, "kinova", "circle", radius=0.05)
    entries = sample_entry_configurations(
        kinova, loop.start, 3, np.random.default_rng(2)
    ).configurations
    for result in solve_all(kinova, loop, entries):
        steps = check_loop(kinova, loop, result)
        assert max(steps) < 0.5  # no 2 pi jump between neighbouring nodes
        for qk in result.q:  # continuous joints stay on the unit circle
            for joint in kinova.model.joints[1:]:
                if joint.nq == 2:
                    c, s = qk[joint.idx_q : joint.idx_q + 2]
                    assert c * c + s * s == pytest.approx(1.0, abs=1e-12)


def test_joint_limits_can_be_ignored(ur5):
    loop = relative(ur5, "ur5", "rectangle", width=0.1, height=0.1)
    q0 = start_posture(ur5, "ur5")
    from rik_pin import BandOptions

    kept = solve(ur5, loop, q0)
    free = solve(ur5, loop, q0, BandOptions().without_limits())
    assert kept.converged and free.converged
    assert kept.status is StopReason.CONVERGED


def test_pose_scores_use_the_six_task_rows(panda):
    loop = relative(panda, "panda", "line", delta=[0.1, 0.0, 0.0])
    entries = sample_entry_configurations(
        panda, loop.start, 4, np.random.default_rng(3)
    ).configurations
    J = panda.jacobian_batch(entries)
    assert J.shape == (4, 6, 7)
    J6 = pin.computeFrameJacobian(
        panda.model, panda.data, entries[0], panda.frame_id, pin.LOCAL_WORLD_ALIGNED
    )
    np.testing.assert_allclose(J[0, :3], J6[:3])
    np.testing.assert_allclose(J[0, 3:], panda.orientation_weight * J6[3:])
    b = np.zeros(6)
    b[:3] = loop.position.directions[0]
    direct = np.linalg.norm(np.linalg.pinv(J) @ b, axis=1)
    np.testing.assert_allclose(directional_score(jacobian_svd(J), b), direct, rtol=1e-10)
    # the loop's own e4 column is this directional score (one straight run, weight 1)
    np.testing.assert_allclose(scores_at(panda, loop, entries)[:, 3], direct, rtol=1e-10)


def test_unknown_robot_lists_names():
    with pytest.raises(UnknownChoiceError, match="unknown robot 'ur6'.*ur5"):
        load_robot("ur6")


def test_unknown_joint_to_lock_lists_joints():
    with pytest.raises(UnknownChoiceError, match="unknown joint to lock 'hand'.*panda_joint1"):
        load_robot("panda", lock=["hand"])


def test_non_redundant_choice_names_n_and_m():
    with pytest.raises(RedundancyError, match="n = 6 joints .* m = 6"):
        load_robot("ur5", task="pose")


def test_loop_leaving_the_workspace_is_an_error(ur5):
    q0 = start_posture(ur5, "ur5")
    start = ur5.fk(q0)
    loop = line(start, [3.0, 0.0, 0.0])
    with pytest.raises(UnreachableTargetError, match="leaves the workspace.*reach of 1.24"):
        solve(ur5, loop, q0)


def test_arm_spec_rebuilds_the_same_arm(panda):
    rebuilt = ArmSpec.from_description(panda.describe()).build()
    q = start_posture(panda, "panda")
    np.testing.assert_allclose(rebuilt.fk(q), panda.fk(q))
    assert rebuilt.locked == panda.locked and rebuilt.frame_name == panda.frame_name


def test_study_runs_on_a_real_arm(tmp_path):
    from rik_pin.report import write_outputs
    from rik_pin.study import CustomTask, correlations, regrets, run_unit

    task = CustomTask(
        ArmSpec(robot="ur5", task="xyz"), kind="rectangle", r_values=(0.05,), samples=25
    )
    unit = run_unit(task, 0.05)
    assert unit.task == 100 and len(unit.q0) == 25 and unit.converged.sum() >= 20
    by = {(c.score, c.variant): c for c in correlations(unit)}
    assert by[("e4", "0m")].pearson > 0.8  # the directional score tracks L on a real arm too
    assert all(r.regret >= 1.0 for r in regrets(unit))
    report = write_outputs([unit], tmp_path, tasks={100: task})
    assert "Task 100: ur5 (xyz), rectangle" in report.read_text()


def test_panda_pose_loop_with_a_turning_tool(panda):
    from rik_pin import pose_loop

    square = tool_loop(panda, "rectangle", start_posture(panda, "panda"), width=0.08, height=0.08)
    start = square.rotation(np.array([0.0]))[0]
    turned = start @ pin.exp3(np.array([0.0, 0.0, 0.2]))
    loop = pose_loop(square.position, start, panda.orientation_weight, keyframes=[(0.16, turned)])
    result = solve(panda, loop, start_posture(panda, "panda"))
    check_loop(panda, loop, result)
    from rik_pin.playback import band_configurations

    at_keyframe = band_configurations(panda, result, [0.16])[0]
    angle = np.linalg.norm(pin.log3(turned @ panda.placement(at_keyframe).rotation.T))
    assert angle <= 1e-3 / panda.orientation_weight  # the tool has turned by 0.2 rad there
