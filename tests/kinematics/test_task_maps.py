"""Task maps: targets, residuals and Jacobians, checked against finite differences on every
arm (the paper's pendula and arm22, and example-robot-data's ur5, panda and kinova)."""

import pickle

import numpy as np
import pinocchio as pin
import pytest

from rik_pin import Arm, TaskMapKind
from rik_pin.errors import InvalidOptionError, UnknownTaskMapError
from rik_pin.kinematics import ORIENTATION_WEIGHT, PoseMap, PositionMap, pose_target, task_map

ARMS = ["pend3", "pend5", "arm22", "ur5", "panda", "kinova"]
TASK_MAPS = {
    "xy": PositionMap((0, 1)),
    "xyz": PositionMap((0, 1, 2)),
    "pose-w0.1": PoseMap(0.1),
    "pose-w1": PoseMap(1.0),
    "pose-w0.03": PoseMap(0.03),
}


def with_task_map(base: Arm, kind) -> Arm:
    """The same model and tip frame under another task map (redundant or not)."""
    return Arm(base.model, frame=base.frame_name, task_map=kind, check_redundancy=False)


def tangent_fd(arm: Arm, function, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Central differences of ``function`` along each tangent direction, through integrate."""
    columns = []
    for e in np.eye(arm.nv):
        plus, minus = arm.integrate(q, h * e), arm.integrate(q, -h * e)
        columns.append((function(plus) - function(minus)) / (2 * h))
    return np.column_stack(columns)


@pytest.mark.parametrize("map_name", sorted(TASK_MAPS))
@pytest.mark.parametrize("arm_name", ARMS)
def test_jacobian_is_minus_the_residual_derivative(arm_name, map_name, request):
    """d e = -J dq for e = target - k(q), along tangent directions (nq != nv on kinova).

    The pose residual's rotation part is w log3(R* R^T); its derivative is exactly
    -w J_omega where R* = R, so the target is the placement at q itself there; position
    residuals do not depend on the target, so they get a random one.
    """
    arm = with_task_map(request.getfixturevalue(arm_name), TASK_MAPS[map_name])
    rng = np.random.default_rng([20261212, ARMS.index(arm_name), sorted(TASK_MAPS).index(map_name)])
    for _ in range(4):
        q = arm.random_configuration(rng)
        target = arm.fk(q)
        if arm.kind is not TaskMapKind.POSE:
            target = target + rng.normal(size=target.shape)
        J = arm.jacobian(q)
        assert J.shape == (arm.m, arm.nv)
        numeric = tangent_fd(arm, lambda qq, t=target: arm.residual(qq, t), q)
        scale = max(1.0, np.abs(J).max())
        np.testing.assert_allclose(numeric, -J, rtol=0, atol=1e-6 * scale)
        # and the task map k(q) itself, for position maps: dk = J dq
        if arm.kind is not TaskMapKind.POSE:
            np.testing.assert_allclose(tangent_fd(arm, arm.fk, q), J, rtol=0, atol=1e-6 * scale)


@pytest.mark.parametrize("arm_name", ARMS)
def test_pose_jacobian_rows_are_the_frame_jacobian_with_weighted_angular_rows(arm_name, request):
    base = request.getfixturevalue(arm_name)
    rng = np.random.default_rng(7)
    q = base.random_configuration(rng)
    J6 = pin.computeFrameJacobian(
        base.model, base.model.createData(), q, base.frame_id, pin.LOCAL_WORLD_ALIGNED
    )
    for w in (0.1, 1.0, 0.03):
        J = with_task_map(base, PoseMap(w)).jacobian(q)
        np.testing.assert_allclose(J[:3], J6[:3], atol=1e-14)
        np.testing.assert_allclose(J[3:], w * J6[3:], atol=1e-14)
    np.testing.assert_allclose(with_task_map(base, "xy").jacobian(q), J6[:2], atol=1e-14)
    np.testing.assert_allclose(with_task_map(base, "xyz").jacobian(q), J6[:3], atol=1e-14)


@pytest.mark.parametrize("arm_name", ARMS)
def test_residual_jacobian_does_not_use_stale_kinematics(arm_name, request, rng):
    """One pass gives the same residual and Jacobian as separate calls, whatever ran before."""
    for kind in ("xy", "xyz", PoseMap(0.2)):
        arm = with_task_map(request.getfixturevalue(arm_name), kind)
        q, other = arm.random_configuration(rng), arm.random_configuration(rng)
        target = arm.fk(arm.random_configuration(rng))
        arm.fk(other)  # leave another configuration in the arm's data
        e, J = arm.residual_jacobian(q, target)
        np.testing.assert_allclose(e, arm.residual(q, target), atol=1e-14)
        np.testing.assert_allclose(J, arm.jacobian(q), atol=1e-14)


@pytest.mark.parametrize("arm_name", ARMS)
def test_fk_residual_of_own_target_is_zero(arm_name, request, rng):
    for kind in ("xy", "xyz", "pose"):
        arm = with_task_map(request.getfixturevalue(arm_name), kind)
        q = arm.random_configuration(rng)
        assert arm.fk(q).shape == (arm.target_size,)
        np.testing.assert_allclose(arm.residual(q, arm.fk(q)), np.zeros(arm.m), atol=1e-12)


def test_sizes_and_kinds():
    xy, xyz, pose = task_map("xy"), task_map("xyz"), task_map("pose")
    assert (xy.kind, xy.m, xy.target_size, xy.needs_rotation) == (TaskMapKind.XY, 2, 2, False)
    assert (xyz.kind, xyz.m, xyz.target_size) == (TaskMapKind.XYZ, 3, 3)
    assert (pose.kind, pose.m, pose.target_size, pose.needs_rotation) == (
        TaskMapKind.POSE,
        6,
        12,
        True,
    )
    assert pose.orientation_weight == ORIENTATION_WEIGHT == 0.1
    assert task_map("pose", 0.25).orientation_weight == 0.25
    assert task_map(TaskMapKind.XYZ) == PositionMap((0, 1, 2))
    given = PoseMap(0.3)
    assert task_map(given) is given


def test_task_maps_are_values():
    assert task_map("xy") == PositionMap((0, 1)) == PositionMap([0, 1])
    assert hash(task_map("pose", 0.2)) == hash(PoseMap(0.2))
    assert PoseMap(0.2) != PoseMap(0.3) and PositionMap((0, 1)) != PositionMap((0, 1, 2))
    assert pickle.loads(pickle.dumps(PoseMap(0.2))) == PoseMap(0.2)


def test_unknown_task_maps_list_the_choices():
    with pytest.raises(UnknownTaskMapError, match="'joint'.*pose, xy, xyz"):
        task_map("joint")
    with pytest.raises(UnknownTaskMapError):
        PositionMap((1, 2))


@pytest.mark.parametrize("w", [0.0, -0.1, float("nan"), float("inf")])
def test_orientation_weight_must_be_positive(w):
    with pytest.raises(InvalidOptionError, match="orientation_weight"):
        PoseMap(w)


def test_pose_residual_by_hand():
    w = 0.2
    placement = pin.SE3(np.eye(3), np.array([0.1, 0.2, 0.3]))
    wanted = pin.SE3(pin.exp3(np.array([0.0, 0.0, 0.3])), np.array([1.0, 2.0, 3.0]))
    target = pose_target(wanted)
    np.testing.assert_array_equal(target, PoseMap(w).target(wanted))
    np.testing.assert_array_equal(target[3:].reshape(3, 3), wanted.rotation)
    np.testing.assert_allclose(
        PoseMap(w).residual(placement, target), [0.9, 1.8, 2.7, 0.0, 0.0, w * 0.3], atol=1e-15
    )
    np.testing.assert_allclose(PositionMap((0, 1)).residual(placement, [1.0, 1.0]), [0.9, 0.8])
    np.testing.assert_allclose(PositionMap().target(placement), [0.1, 0.2, 0.3])


def test_batched_targets_and_residuals_equal_single_ones(rng):
    rotations = np.array([pin.exp3(rng.normal(size=3)) for _ in range(5)])
    translations = rng.normal(size=(5, 3))
    for tm in (PositionMap((0, 1)), PositionMap(), PoseMap(0.4)):
        targets = tm.targets(translations, rotations)
        assert targets.shape == (5, tm.target_size)
        wanted = targets[::-1].copy()
        residuals = tm.residuals(translations, rotations, wanted)
        for k in range(5):
            placement = pin.SE3(rotations[k], translations[k])
            np.testing.assert_allclose(targets[k], tm.target(placement), atol=1e-15)
            np.testing.assert_allclose(residuals[k], tm.residual(placement, wanted[k]), atol=1e-14)
