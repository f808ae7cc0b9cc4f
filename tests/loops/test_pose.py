"""Pose loops: a 3-D position loop with a fixed orientation or orientation keyframes."""

import numpy as np
import pinocchio as pin
import pytest

from rik_pin import LoopKind, circle, line, pose_loop, rectangle
from rik_pin.errors import InvalidLoopError
from rik_pin.loops import PoseLoop

W = 0.1
TURNED = pin.exp3(np.array([0.0, 0.0, 0.3]))


def keyframed() -> PoseLoop:
    return pose_loop(rectangle([0.5, 0.0, 0.4], 0.1, 0.1), np.eye(3), W, keyframes=[(0.2, TURNED)])


def test_pose_loop_follows_orientation_keyframes():
    loop = keyframed()
    assert loop.dim == 12 and not loop.fixed_orientation
    assert loop.kind is LoopKind.RECTANGLE and loop.record_kind == "pose-rectangle"
    np.testing.assert_array_equal(
        loop.point(np.array([0.0]))[0], loop.point(np.array([loop.s_max]))[0]
    )
    np.testing.assert_allclose(loop.rotation(np.array([0.2]))[0], TURNED, atol=1e-12)
    np.testing.assert_allclose(
        loop.rotation(np.array([0.1]))[0], pin.exp3(np.array([0, 0, 0.15])), atol=1e-12
    )
    # after the last keyframe the tool turns back: half way from s = 0.2 to s_max = 0.4
    np.testing.assert_allclose(
        loop.rotation(np.array([0.3]))[0], pin.exp3(np.array([0, 0, 0.15])), atol=1e-12
    )
    assert len(loop.directions) == 0 and len(loop.weights) == 0  # no straight 6-D runs


def test_pose_tangents_match_finite_differences():
    """Tangent = (dp/ds, w omega), omega the world angular rate, against differences."""
    loop = keyframed()
    s, h = np.array([0.05, 0.15, 0.25, 0.33]), 1e-6
    tangent = loop.tangent(s)
    assert tangent.shape == (4, 6)
    for k, value in enumerate(s):
        (p1, p2), (R1, R2) = (
            loop.point(np.array([value - h, value + h]))[:, :3],
            loop.rotation(np.array([value - h, value + h])),
        )
        np.testing.assert_allclose(tangent[k, :3], (p2 - p1) / (2 * h), atol=1e-6)
        omega = pin.log3(R2 @ R1.T) / (2 * h)
        np.testing.assert_allclose(tangent[k, 3:], W * omega, atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(tangent[:, :3], axis=1), 1.0)


def test_points_are_position_then_rotation_row_by_row():
    loop = keyframed()
    s = np.linspace(0, loop.s_max, 17)
    points = loop.point(s)
    assert points.shape == (17, 12)
    np.testing.assert_array_equal(points[:, :3], loop.position.point(s))
    np.testing.assert_array_equal(points[:, 3:].reshape(-1, 3, 3), loop.rotation(s))
    np.testing.assert_array_equal(loop.start[3:], np.eye(3).ravel())


def test_fixed_orientation_keeps_the_position_runs():
    rotation = pin.exp3(np.array([0.1, -0.2, 0.3]))
    loop = pose_loop(line([0.5, 0.0, 0.4], [0.1, 0.0, 0.0]), rotation, W)
    assert loop.fixed_orientation and loop.record_kind == "pose-line"
    np.testing.assert_allclose(loop.directions, [[1, 0, 0, 0, 0, 0]])
    np.testing.assert_allclose(loop.weights, [1.0])
    np.testing.assert_allclose(loop.tangent(np.array([0.05]))[0, 3:], 0.0, atol=1e-15)
    for R in loop.rotation(np.linspace(0, loop.s_max, 9)):
        np.testing.assert_allclose(R, rotation, atol=1e-15)
    assert loop.farthest_s == loop.position.farthest_s
    assert loop.s_max == loop.position.s_max


def test_pose_loop_over_a_circle_is_closed_exactly():
    loop = pose_loop(circle([0.5, 0.0, 0.4], 0.05), TURNED, W, keyframes=[(0.1, np.eye(3))])
    np.testing.assert_array_equal(loop.point(loop.s_max)[0], loop.start)


def test_bad_pose_loops_are_errors():
    square = rectangle([0.5, 0.0, 0.4], 0.1, 0.1)
    with pytest.raises(InvalidLoopError, match="3-D position loop, got 2-D"):
        pose_loop(line([0.0, 0.0], [1.0, 0.0]), np.eye(3), W)
    with pytest.raises(InvalidLoopError, match="rotation matrices"):
        pose_loop(square, 2 * np.eye(3), W)
    with pytest.raises(InvalidLoopError, match="rotation matrices"):
        pose_loop(square, np.diag([1.0, 1.0, -1.0]), W)  # a reflection
    with pytest.raises(InvalidLoopError, match="increase strictly"):
        pose_loop(square, np.eye(3), W, keyframes=[(0.4, TURNED)])  # s = s_max
    with pytest.raises(InvalidLoopError, match="increase strictly"):
        pose_loop(square, np.eye(3), W, keyframes=[(0.2, TURNED), (0.1, np.eye(3))])
    with pytest.raises(InvalidLoopError, match="first at s = 0"):
        PoseLoop(square, (0.1,), (tuple(np.eye(3).ravel()),))
    with pytest.raises(InvalidLoopError, match="one rotation per s"):
        PoseLoop(square, (0.0, 0.1), (tuple(np.eye(3).ravel()),))


def test_pose_loops_are_values():
    a, b = keyframed(), keyframed()
    assert a == b and hash(a) == hash(b) and len({a, b}) == 1 and {a: 1}[b] == 1
    assert a != pose_loop(a.position, np.eye(3), W)  # no keyframe
    assert a != pose_loop(a.position, np.eye(3), 0.2, keyframes=[(0.2, TURNED)])  # other w
    moved = rectangle([0.5, 0.0, 0.41], 0.1, 0.1)
    assert a != pose_loop(moved, np.eye(3), W, keyframes=[(0.2, TURNED)])
    assert a.keyframe_s == (0.0, 0.2) and isinstance(a.keyframe_rotations[1], tuple)
