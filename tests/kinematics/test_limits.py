"""JointLimits: a hand-built case with known answers, and the limits of real models."""

import numpy as np
import pytest

from rik_pin.kinematics import JointLimits

INF = np.inf


@pytest.fixture()
def limits() -> JointLimits:
    """Coordinates (a, b, c_cos, c_sin, d), tangents (a, b, c, d).

    a: revolute in [-1, 1] rad; b: revolute without limits; c: continuous (two coordinates,
    not bounded here; Pinocchio gives its coordinates +-1.01); d: prismatic in [0, 2] m.
    """
    return JointLimits(
        lower=np.array([-1.0, -INF, -1.01, -1.01, 0.0]),
        upper=np.array([1.0, INF, 1.01, 1.01, 2.0]),
        v_index=np.array([0, 1, 3]),
        q_index=np.array([0, 1, 4]),
        names=("a", "b", "d"),
    )


def test_clamp_clips_only_bounded_joints(limits):
    q = np.array([2.0, 100.0, 5.0, -5.0, -1.0])
    np.testing.assert_array_equal(limits.clamp(q), [1.0, 100.0, 5.0, -5.0, 0.0])
    np.testing.assert_array_equal(q, [2.0, 100.0, 5.0, -5.0, -1.0])  # not in place
    inside = np.array([0.5, -7.0, 1.0, 0.0, 1.5])
    np.testing.assert_array_equal(limits.clamp(inside), inside)
    np.testing.assert_array_equal(limits.clamp([-3, 0, 0, 1, 3]), [-1, 0, 0, 1, 2])


def test_contains_with_and_without_margin(limits):
    q = np.array([0.5, 100.0, 5.0, -5.0, 1.0])  # continuous coordinates are not checked
    assert limits.contains(q)
    assert limits.contains(q, margin=0.5)  # a = 0.5 <= 1 - 0.5 exactly
    assert not limits.contains(q, margin=0.6)
    assert limits.contains([1.0, 0, 1, 0, 0.0])  # on the limits counts as inside
    assert not limits.contains([1.0 + 1e-9, 0, 1, 0, 0.0])
    assert not limits.contains([0.0, 0, 1, 0, 2.5])
    assert not limits.contains([0.0, 0, 1, 0, -1e-9])


def test_at_limit_names_the_joints(limits):
    assert limits.at_limit([0.0, 1e9, 1, 0, 1.0]) == []
    assert limits.at_limit([1.0, 0.0, 1, 0, 0.0]) == ["a", "d"]
    assert limits.at_limit([-1.0, 0.0, 1, 0, 2.0]) == ["a", "d"]
    assert limits.at_limit([1.5, 0.0, 1, 0, 1.0]) == ["a"]  # beyond counts as at
    assert limits.at_limit([1.0 - 1e-13, 0.0, 1, 0, 1.0]) == ["a"]  # within AT_LIMIT
    assert limits.at_limit([1.0 - 1e-6, 0.0, 1, 0, 1.0]) == []


def test_blocked_gives_tangent_indices_pushed_further_out(limits):
    q = np.array([1.0, 0.0, 1.0, 0.0, 0.0])  # a at its upper limit, d at its lower one
    np.testing.assert_array_equal(limits.blocked(q, [1.0, 5.0, 3.0, -1.0]), [0, 3])
    np.testing.assert_array_equal(limits.blocked(q, [-1.0, 5.0, 3.0, 1.0]), [])
    np.testing.assert_array_equal(limits.blocked(q, [1.0, 5.0, 3.0, 0.0]), [0])
    np.testing.assert_array_equal(limits.blocked(q, [0.0, -5.0, -3.0, -1.0]), [3])
    free = np.array([0.0, 0.0, 1.0, 0.0, 1.0])
    np.testing.assert_array_equal(limits.blocked(free, [9.0, 9.0, 9.0, 9.0]), [])


def test_bounds_for_scipy(limits):
    assert limits.bounds() == [
        (-1.0, 1.0),
        (None, None),
        (-1.01, 1.01),
        (-1.01, 1.01),
        (0.0, 2.0),
    ]


def test_sampling_box_replaces_infinite_limits_by_pi(limits):
    low, high = limits.sampling_box()
    np.testing.assert_array_equal(low, [-1.0, -np.pi, 0.0])
    np.testing.assert_array_equal(high, [1.0, np.pi, 2.0])
    half = JointLimits(
        lower=np.array([-INF, 0.5]),
        upper=np.array([0.25, INF]),
        v_index=np.array([0, 1]),
        q_index=np.array([0, 1]),
        names=("x", "y"),
    )
    low, high = half.sampling_box()
    np.testing.assert_array_equal(low, [-np.pi, 0.5])
    np.testing.assert_array_equal(high, [0.25, np.pi])


def test_limits_of_the_pendulum_are_pi(pend5):
    limits = pend5.limits
    assert limits.names == ("joint1", "joint2", "joint3", "joint4", "joint5")
    np.testing.assert_array_equal(limits.q_index, np.arange(5))
    np.testing.assert_array_equal(limits.v_index, np.arange(5))
    np.testing.assert_allclose(limits.lower, -np.pi)
    np.testing.assert_allclose(limits.upper, np.pi)


def test_continuous_joints_are_not_bounded(kinova):
    """Kinova's joints 1, 4, 6 are continuous (nq = 2, nv = 1): only 2, 3, 5 are bounded."""
    limits = kinova.limits
    assert limits.names == ("j2s6s200_joint_2", "j2s6s200_joint_3", "j2s6s200_joint_5")
    np.testing.assert_array_equal(limits.q_index, [2, 3, 6])
    np.testing.assert_array_equal(limits.v_index, [1, 2, 4])
    assert len(limits.lower) == len(limits.upper) == kinova.nq == 9
    q = kinova.random_configuration(np.random.default_rng(3))
    q[[0, 1]] = [np.cos(10.0), np.sin(10.0)]  # any angle of a continuous joint is fine
    assert limits.contains(q)
    dq = np.ones(kinova.nv)
    at_upper = limits.clamp(q + np.array([0, 0, 9, 9, 0, 0, 9, 0, 0]))
    assert limits.at_limit(at_upper) == list(limits.names)
    np.testing.assert_array_equal(limits.blocked(at_upper, dq), [1, 2, 4])


@pytest.mark.parametrize("name", ["pend3", "arm22", "ur5", "panda", "kinova"])
def test_random_configurations_lie_inside(name, request):
    arm = request.getfixturevalue(name)
    rng = np.random.default_rng(11)
    for _ in range(50):
        assert arm.limits.contains(arm.random_configuration(rng))
