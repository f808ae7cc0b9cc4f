"""The Arm: forward kinematics against closed forms, batched forms, configuration space."""

import numpy as np
import pinocchio as pin
import pytest

from conftest import arm22_fk, pendulum_fk
from rik_pin import Arm, TaskMapKind
from rik_pin.errors import DimensionError

ARMS = ["pend3", "pend5", "arm22", "ur5", "panda", "kinova"]


@pytest.mark.parametrize("name", ["pend3", "pend5"])
def test_pendulum_fk_matches_eq19(name, rng, request):
    arm = request.getfixturevalue(name)
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, arm.nq)
        np.testing.assert_allclose(arm.fk(q), pendulum_fk(q), atol=1e-12)
    Q = rng.uniform(-2 * np.pi, 2 * np.pi, (20, arm.nq))
    np.testing.assert_allclose(arm.fk_batch(Q), [pendulum_fk(q) for q in Q], atol=1e-12)


def test_arm22_fk_matches_eq23(arm22, rng):
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, 4)
        np.testing.assert_allclose(arm22.fk(q), arm22_fk(q), atol=1e-12)
    Q = rng.uniform(-np.pi, np.pi, (20, 4))
    np.testing.assert_allclose(arm22.fk_batch(Q), [arm22_fk(q) for q in Q], atol=1e-12)


def test_pendulum_joint_positions_are_the_partial_sums(pend5, rng):
    q = rng.uniform(-np.pi, np.pi, 5)
    positions = pend5.joint_positions(q)
    assert positions.shape == (6, 3)  # five joint origins, then the tip
    np.testing.assert_allclose(positions[0], 0.0, atol=1e-15)
    for k in range(1, 6):
        np.testing.assert_allclose(positions[k, :2], pendulum_fk(q[:k]), atol=1e-12)
    np.testing.assert_allclose(positions[:, 2], 0.0, atol=1e-15)
    placements = pend5.joint_placements(q)
    assert len(placements) == 6  # the universe first
    np.testing.assert_allclose(placements[3].translation, positions[2], atol=1e-15)


def test_sizes_kinds_and_default_frame(pend3, pend5, arm22, ur5, panda, kinova):
    assert pend5.frame_name == "tip" and arm22.frame_name == "tip"
    assert (pend3.nq, pend3.nv, pend3.m, pend3.redundancy) == (3, 3, 2, 1)
    assert (pend5.nq, pend5.m, pend5.redundancy) == (5, 2, 3)
    assert (arm22.nq, arm22.m, arm22.redundancy) == (4, 3, 1)
    assert pend5.kind is TaskMapKind.XY and arm22.kind is TaskMapKind.XYZ
    assert panda.kind is TaskMapKind.POSE and panda.target_size == 12 and panda.m == 6
    assert panda.orientation_weight == 0.1
    assert (kinova.nq, kinova.nv, kinova.is_vector_space) == (9, 6, False)
    assert ur5.is_vector_space and pend5.is_vector_space
    bare = Arm(pend5.model)  # no frame: the model's last frame
    assert bare.frame_name == pend5.model.frames[-1].name == "tip"
    assert bare.kind is TaskMapKind.XY
    assert pend5.joint_names == ["joint1", "joint2", "joint3", "joint4", "joint5"]
    assert "tip" in pend5.frame_names
    assert repr(pend5) == ("Arm(source='robot:pend5', frame='tip', task_map='xy', nq=5, nv=5, m=2)")


def test_describe(panda):
    record = panda.describe()
    assert record["urdf"] == "robot:panda" and record["tip_frame"] == "panda_hand_tcp"
    assert record["task_map"] == "pose" and record["orientation_weight"] == 0.1
    assert record["locked"] == {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}
    assert (record["nq"], record["nv"], record["m"]) == (7, 7, 6)
    assert record["joints"] == [f"panda_joint{i}" for i in range(1, 8)]


def test_wrong_configuration_size(pend3, kinova):
    with pytest.raises(DimensionError, match=r"\(3,\)"):
        pend3.check_configuration(np.zeros(4))
    with pytest.raises(DimensionError, match=r"\(9,\)"):
        kinova.check_configuration(np.zeros(6))
    with pytest.raises(DimensionError, match="nv = 6"):
        kinova.configuration_from_angles(np.zeros(9))
    q = pend3.check_configuration([1, 2, 3])
    assert q.dtype == float and q.shape == (3,)


@pytest.mark.parametrize("name", ARMS)
def test_batched_forms_equal_single_calls(name, request, rng):
    arm = request.getfixturevalue(name)
    Q = np.array([arm.random_configuration(rng) for _ in range(6)])
    targets = np.array([arm.fk(arm.random_configuration(rng)) for _ in range(6)])
    np.testing.assert_allclose(arm.fk_batch(Q), [arm.fk(q) for q in Q], atol=1e-14)
    np.testing.assert_allclose(arm.jacobian_batch(Q), [arm.jacobian(q) for q in Q], atol=1e-14)
    residuals, jacobians = arm.residuals_jacobians_batch(Q, targets)
    expected = [arm.residual_jacobian(q, t) for q, t in zip(Q, targets, strict=True)]
    np.testing.assert_allclose(residuals, [e for e, _ in expected], atol=1e-14)
    np.testing.assert_allclose(jacobians, [J for _, J in expected], atol=1e-14)
    errors = arm.tracking_errors(Q, targets)
    np.testing.assert_allclose(errors, np.linalg.norm(residuals, axis=1), atol=1e-14)
    translations, rotations, J6 = arm.placements_batch(Q)
    assert J6 is None and (rotations is None) == (arm.kind is not TaskMapKind.POSE)
    np.testing.assert_allclose(translations, [arm.placement(q).translation for q in Q])


def test_interpolate_batch_equals_pinocchio(pend5, kinova, rng):
    for arm in (pend5, kinova):  # the closed form, and pin.interpolate per t
        q1, q2 = arm.random_configuration(rng), arm.random_configuration(rng)
        ts = np.linspace(0, 1, 7)
        expected = [pin.interpolate(arm.model, q1, q2, t) for t in ts]
        np.testing.assert_allclose(arm.interpolate_batch(q1, q2, ts), expected, atol=1e-14)
        np.testing.assert_allclose(
            arm.interpolate(q1, q2, 0.3), pin.interpolate(arm.model, q1, q2, 0.3), atol=1e-14
        )
    q1, q2 = rng.uniform(-np.pi, np.pi, (2, 5))
    assert pend5.distance(q1, q2) == pytest.approx(np.linalg.norm(q2 - q1))


def test_continuous_joints_use_the_configuration_manifold(kinova, rng):
    angles = rng.uniform(-np.pi, np.pi, 6)
    q = kinova.configuration_from_angles(angles)
    assert q.shape == (9,)
    for joint in kinova.model.joints[1:]:
        i, v = joint.idx_q, joint.idx_v
        if joint.nq == 2:
            np.testing.assert_allclose(q[i : i + 2], [np.cos(angles[v]), np.sin(angles[v])])
        else:
            assert q[i] == pytest.approx(angles[v])
    np.testing.assert_allclose(kinova.difference(kinova.neutral(), q), angles, atol=1e-12)
    q2 = kinova.random_configuration(rng)
    v = kinova.difference(q, q2)
    np.testing.assert_allclose(kinova.integrate(q, v), q2, atol=1e-12)
    assert kinova.distance(q, q2) == pytest.approx(np.linalg.norm(v))
    # a full turn of a continuous joint is the same configuration: distance 0, not 2 pi
    turned = kinova.configuration_from_angles(angles + 2 * np.pi * np.eye(6)[0])
    assert kinova.distance(q, turned) == pytest.approx(0.0, abs=1e-12)
    path = np.array([kinova.interpolate(q, q2, t) for t in np.linspace(0, 1, 5)])
    assert kinova.path_length(path) == pytest.approx(np.linalg.norm(v), rel=1e-12)


def test_vector_space_configuration_from_angles_is_the_angles(pend5):
    angles = np.array([0.1, -0.2, 0.3, -0.4, 0.5])
    q = pend5.configuration_from_angles(angles)
    np.testing.assert_array_equal(q, angles)
    assert q is not angles


@pytest.mark.parametrize("name", ARMS)
def test_random_configurations_are_reproducible_and_on_the_manifold(name, request):
    arm = request.getfixturevalue(name)
    a = [arm.random_configuration(np.random.default_rng(5)) for _ in range(2)]
    np.testing.assert_array_equal(a[0], a[1])
    rng = np.random.default_rng(6)
    samples = np.array([arm.random_configuration(rng) for _ in range(40)])
    assert not np.allclose(samples[0], samples[1])
    for joint in arm.model.joints[1:]:
        if joint.nq == 2:
            c, s = samples[:, joint.idx_q], samples[:, joint.idx_q + 1]
            np.testing.assert_allclose(c * c + s * s, 1.0, atol=1e-12)


@pytest.mark.parametrize("name", ARMS)
def test_drawing_many_configurations_at_once_draws_the_same_ones(name, request):
    # the sampler draws a batch in one call; a seed must give what one call per entry gives
    arm = request.getfixturevalue(name)
    rng = np.random.default_rng(11)
    one_by_one = np.array([arm.random_configuration(rng) for _ in range(25)])
    np.testing.assert_array_equal(
        arm.random_configurations(np.random.default_rng(11), 25), one_by_one
    )
    stacked = arm.wrap(one_by_one * 3.0)  # stacked rows wrap as each one does
    np.testing.assert_array_equal(stacked, np.array([arm.wrap(q) for q in one_by_one * 3.0]))
    inside = arm.limits.contain(stacked)
    assert inside.tolist() == [arm.limits.contains(q) for q in stacked]


@pytest.mark.parametrize("name", ARMS)
def test_reach_bounds_the_tip_distance(name, request):
    arm = request.getfixturevalue(name)
    rng = np.random.default_rng(8)
    base = arm.base_position
    for _ in range(100):
        tip = arm.placement(arm.random_configuration(rng)).translation
        assert np.linalg.norm(tip - base) <= arm.reach + 1e-12


def test_reach_of_the_pendula(pend3, pend5, arm22):
    assert pend3.reach == pytest.approx(3.0)
    assert pend5.reach == pytest.approx(5.0)
    assert arm22.reach == pytest.approx(4.0)
    # stretched out the pendulum reaches exactly that far
    assert np.linalg.norm(pend5.fk(np.zeros(5))) == pytest.approx(pend5.reach)


def test_wrap_shifts_angles_within_limits(pend5, ur5, kinova):
    q = np.array([3.5, -4.0, 0.5, 7.0, -0.1])
    wrapped = pend5.wrap(q)
    np.testing.assert_allclose(
        wrapped, [3.5 - 2 * np.pi, -4.0 + 2 * np.pi, 0.5, 7 - 2 * np.pi, -0.1]
    )
    assert np.all((wrapped >= -np.pi) & (wrapped < np.pi))
    np.testing.assert_allclose(pend5.fk(wrapped), pend5.fk(q), atol=1e-12)
    np.testing.assert_allclose(ur5.wrap(np.full(6, 4.0))[0], 4.0 - 2 * np.pi)
    # kinova's joint 2 is limited to [0.82, 5.46] rad: 5 - 2 pi would leave them, so it stays;
    # continuous joints (cos, sin) are left alone
    q = kinova.configuration_from_angles([0.0, 5.0, 1.0, 0.0, 1.0, 0.0])
    np.testing.assert_array_equal(kinova.wrap(q), q)


def test_copy_has_its_own_data(pend5, rng):
    twin = pend5.copy()
    assert twin._data is not pend5._data and twin.model is pend5.model
    q1, q2 = rng.uniform(-np.pi, np.pi, (2, 5))
    x1 = pend5.fk(q1)
    twin.fk(q2)  # does not disturb the original's data
    np.testing.assert_array_equal(pend5.placement(q1).translation[:2], x1)
    np.testing.assert_array_equal(twin.fk(q1), x1)
    assert twin.limits is pend5.limits and twin.kind is pend5.kind
