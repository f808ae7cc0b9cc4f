"""Circles by arc length."""

import numpy as np
import pytest

from rik_pin import LoopKind, circle
from rik_pin.errors import InvalidLoopError
from rik_pin.loops import CircleLoop

CIRCLES = {
    "plane": lambda: circle([2.0, 0.5], 0.3),
    "centered": lambda: circle([2.0, 0.5], 0.5, center=[2.0, 0.0]),
    "spatial": lambda: circle([0.4, 0.1, 0.3], 0.05),
    "tilted": lambda: CircleLoop(
        (0.1, 0.2, 0.3), 0.2, (1.0, 0.0, 0.0), (0.0, np.sqrt(0.5), np.sqrt(0.5))
    ),
}


@pytest.mark.parametrize("name", sorted(CIRCLES))
def test_circle_is_closed_exactly_and_arc_length_parametrised(name):
    loop = CIRCLES[name]()
    assert loop.kind is LoopKind.CIRCLE
    assert loop.s_max == pytest.approx(2 * np.pi * loop.radius)
    np.testing.assert_array_equal(loop.point(np.array([loop.s_max]))[0], loop.start)
    np.testing.assert_array_equal(loop.point(0.0)[0], loop.start)
    s = np.linspace(0, loop.s_max, 20001)
    points = loop.point(s)
    np.testing.assert_allclose(np.linalg.norm(points - np.array(loop.center), axis=1), loop.radius)
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    assert steps.sum() == pytest.approx(loop.s_max, rel=1e-6)
    h = 1e-7
    mid = s[1:-1:400]
    numeric = (loop.point(mid + h) - loop.point(mid - h)) / (2 * h)
    tangent = loop.tangent(mid)
    np.testing.assert_allclose(numeric, tangent, atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(tangent, axis=1), 1.0, atol=1e-12)
    assert loop.directions.shape == (0, loop.dim) and loop.weights.shape == (0,)


def test_circle_turns_counter_clockwise_in_the_plane():
    loop = circle([2.0, 0.5], 0.3)
    np.testing.assert_allclose(loop.center, [1.7, 0.5])
    quarter = loop.point(np.array([loop.s_max / 4, loop.s_max / 2]))
    np.testing.assert_allclose(quarter, [[1.7, 0.8], [1.4, 0.5]], atol=1e-15)
    np.testing.assert_allclose(loop.tangent(0.0), [[0.0, 1.0]], atol=1e-15)
    assert loop.farthest_s == pytest.approx(loop.s_max / 2, abs=loop.s_max / 2000)


def test_circle_about_a_given_center():
    loop = circle([2.0, 0.5], 0.5, center=[2.0, 0.0])
    np.testing.assert_allclose(loop.u, [0.0, 1.0])
    np.testing.assert_allclose(loop.v, [-1.0, 0.0])
    np.testing.assert_allclose(loop.start, [2.0, 0.5], atol=1e-15)
    spatial = circle([0.3, 0.0, 0.7], 0.3, center=[0.0, 0.0, 0.7])
    np.testing.assert_allclose(spatial.point(spatial.s_max / 4)[0], [0.0, 0.3, 0.7], atol=1e-15)


def test_quadrature_integrates_over_the_circle():
    loop = circle([1.0, 0.0, 0.0], 0.5)
    tangents, weights = loop.quadrature(64)
    assert weights.sum() == pytest.approx(loop.s_max)
    np.testing.assert_allclose(tangents.T @ weights, 0.0, atol=1e-12)  # a closed path
    second = (tangents[:, :2] ** 2).T @ weights
    np.testing.assert_allclose(second, [loop.s_max / 2] * 2)


def test_bad_circles_are_errors():
    with pytest.raises(InvalidLoopError, match="positive"):
        circle([0, 0], -1.0)
    with pytest.raises(InvalidLoopError, match="positive"):
        circle([0, 0], float("nan"))
    with pytest.raises(InvalidLoopError, match="distance radius"):
        circle([1.0, 0.0], 0.5, center=[0.0, 0.0])
    with pytest.raises(InvalidLoopError, match="differ from center in the"):
        circle([0.0, 0.0, 1.0], 1.0, center=[0.0, 0.0, 0.0])
    with pytest.raises(InvalidLoopError, match="orthonormal"):
        CircleLoop((0.0, 0.0), 1.0, (1.0, 0.0), (1.0, 1.0))
    with pytest.raises(InvalidLoopError, match="same dimension"):
        CircleLoop((0.0, 0.0), 1.0, (1.0, 0.0, 0.0), (0.0, 1.0, 0.0))
    with pytest.raises(InvalidLoopError, match="positive"):
        CircleLoop((0.0, 0.0), 0.0, (1.0, 0.0), (0.0, 1.0))


def test_circles_are_values():
    a, b = circle([2.0, 0.5], 0.3), circle(np.array([2.0, 0.5]), 0.3)
    assert a == b and hash(a) == hash(b) and len({a, b}) == 1
    assert {a: 1}[b] == 1
    assert a != circle([2.0, 0.5], 0.31)
    other_start = circle([1.7, 0.8], 0.3, center=[1.7, 0.5])  # the same circle from its top
    np.testing.assert_allclose(other_start.center, a.center)
    assert a != other_start
    assert a == CircleLoop((1.7, 0.5), 0.3, (1.0, 0.0), (0.0, 1.0))
    assert isinstance(a.center, tuple) and isinstance(a.radius, float)
