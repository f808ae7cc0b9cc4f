import numpy as np
import pytest

from rik_pin import (
    InvalidLoopError,
    UnknownLoopKindError,
    circle,
    line,
    make_loop,
    parallelogram,
    rectangle,
    waypoints_csv,
)

LOOPS = {
    "line": lambda: line([2.0, 0.1], [0.0, 0.5]),
    "line3d": lambda: line([1.0, 0.0, 0.5], [0.3, 0.3, 0.3]),
    "rectangle": lambda: rectangle([1.5, 0.1], 0.5, 1.0),
    "parallelogram": lambda: parallelogram([1.0, 0.0, 0.5], [0.2, 0.2, 0.2], [0.0, 0.2, 0.0]),
    "circle": lambda: circle([2.0, 0.5], 0.3),
}


@pytest.mark.parametrize("name", sorted(LOOPS))
def test_loop_is_closed_and_arc_length_parametrised(name):
    loop = LOOPS[name]()
    np.testing.assert_array_equal(
        loop.point(np.array([0.0]))[0], loop.point(np.array([loop.s_max]))[0]
    )
    s = np.linspace(0, loop.s_max, 40001)
    points = loop.point(s)
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    # unit speed: chord lengths equal ds, except at corners where they are shorter
    assert np.all(steps <= np.diff(s) * (1 + 1e-9))
    assert steps.sum() == pytest.approx(loop.s_max, rel=1e-4)
    # tangent equals the finite-difference derivative away from corners
    h = 1e-7
    mid = s[1:-1:500]
    numeric = (loop.point(mid + h) - loop.point(mid - h)) / (2 * h)
    tangent = loop.tangent(mid)
    smooth = np.linalg.norm(numeric, axis=1) > 0.999
    np.testing.assert_allclose(numeric[smooth], tangent[smooth], atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(tangent, axis=1), 1.0, atol=1e-12)


def test_line_goes_out_and_back():
    loop = line([2.0, 0.1], [0.0, 0.5])
    assert loop.s_max == pytest.approx(1.0)
    np.testing.assert_allclose(loop.point(np.array([0.5]))[0], [2.0, 0.6])
    np.testing.assert_allclose(loop.directions, [[0.0, 1.0]])
    np.testing.assert_allclose(loop.weights, [1.0])
    assert loop.farthest_s == pytest.approx(0.5)


def test_rectangle_weights_are_one_third_and_two_thirds():
    R = 0.3
    loop = rectangle([2 - R, 0.1], R, 2 * R)
    assert loop.s_max == pytest.approx(6 * R)
    np.testing.assert_allclose(loop.directions, [[1, 0], [0, 1]])
    np.testing.assert_allclose(loop.weights, [1 / 3, 2 / 3])


def test_parallelogram_directions_are_unit_sides():
    R = 0.5
    loop = parallelogram([1, 0, 0.5], [R, R, R], [0, R, 0])
    np.testing.assert_allclose(loop.directions, [np.ones(3) / np.sqrt(3), [0, 1, 0]])
    side1, side2 = np.sqrt(3) * R, R
    np.testing.assert_allclose(loop.weights, [side1, side2] / (side1 + side2))


def test_csv_waypoints(tmp_path):
    path = tmp_path / "square.csv"
    path.write_text("x,y\n1,0\n1.2,0\n1.2,0.2\n1,0.2\n")
    loop = waypoints_csv(path)
    assert loop.s_max == pytest.approx(0.8)
    np.testing.assert_allclose(loop.start, [1, 0])
    bad = tmp_path / "bad.csv"
    bad.write_text("1,0\n1,zero\n")
    with pytest.raises(InvalidLoopError, match="row 2"):
        waypoints_csv(bad)
    with pytest.raises(InvalidLoopError, match="not found"):
        waypoints_csv(tmp_path / "none.csv")


@pytest.mark.parametrize("name", sorted(LOOPS))
def test_make_loop_rebuilds_from_parameters(name):
    loop = LOOPS[name]()
    rebuilt = make_loop(loop.kind, **loop.parameters())
    s = np.linspace(0, loop.s_max, 33)
    np.testing.assert_allclose(rebuilt.point(s), loop.point(s), atol=1e-12)


def test_unknown_kind_lists_choices():
    with pytest.raises(
        UnknownLoopKindError, match="'spiral'.*circle, csv, line, parallelogram, rectangle"
    ):
        make_loop("spiral")


def test_degenerate_loops_are_errors():
    with pytest.raises(InvalidLoopError):
        line([0, 0], [0, 0])
    with pytest.raises(InvalidLoopError):
        parallelogram([0, 0], [1, 0], [2, 0])
    with pytest.raises(InvalidLoopError):
        circle([0, 0], -1.0)


def test_pose_loop_follows_orientation_keyframes():
    import pinocchio as pin

    from rik_pin import pose_loop

    position = rectangle([0.5, 0.0, 0.4], 0.1, 0.1)
    start = np.eye(3)
    turned = pin.exp3(np.array([0.0, 0.0, 0.3]))
    loop = pose_loop(position, start, 0.1, keyframes=[(0.2, turned)])
    assert loop.dim == 12 and not loop.fixed_orientation
    np.testing.assert_array_equal(
        loop.point(np.array([0.0]))[0], loop.point(np.array([loop.s_max]))[0]
    )
    np.testing.assert_allclose(loop.rotation(np.array([0.2]))[0], turned, atol=1e-12)
    np.testing.assert_allclose(
        loop.rotation(np.array([0.1]))[0], pin.exp3(np.array([0, 0, 0.15])), atol=1e-12
    )
    # tangent = (dp/ds, w * omega) against finite differences of the rotation
    s, h = np.array([0.05, 0.3]), 1e-6
    tangent = loop.tangent(s)
    for k, value in enumerate(s):
        R1, R2 = loop.rotation(np.array([value - h, value + h]))
        omega = pin.log3(R2 @ R1.T) / (2 * h)
        np.testing.assert_allclose(tangent[k, 3:], 0.1 * omega, atol=1e-6)
    assert len(loop.directions) == 0  # a turning tool has no straight runs in 6-D
    rebuilt = make_loop(loop.kind, **loop.parameters())
    np.testing.assert_allclose(rebuilt.point(s), loop.point(s))
