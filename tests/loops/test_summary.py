"""A loop described as a person reads it: one line, its points and length with units.

The points and numbers printed are read back and compared with the loop itself, so the text
says where the loop is (to 0.1 mm), not only what kind it is.
"""

import re

import numpy as np
import pinocchio as pin
import pytest

from rik_pin.loops import circle, line, parallelogram, pose_loop, rectangle, waypoints_csv

NUMBER = r"-?\d+(?:\.\d+)?(?:e[-+]\d+)?"
POINT = rf"\(({NUMBER}(?:, {NUMBER})*)\)"


def points(text: str) -> np.ndarray:
    """Every (x, y, ...) of ``text``, in order, as rows (of the first point's size)."""
    found = [[float(v) for v in m.split(", ")] for m in re.findall(POINT, text)]
    return np.array(found, dtype=float)


def s_max_of(text: str) -> float:
    match = re.search(rf", s_max = ({NUMBER}) m$", text)
    assert match, text
    return float(match.group(1))


def readable(text: str) -> None:
    """One line, no Python containers, no rounding noise such as 1e-16."""
    assert "\n" not in text and "[[" not in text and "{" not in text and "'" not in text
    assert not re.search(r"e-1\d", text), text


def test_line_names_both_ends_and_the_way_back():
    loop = line([3.5, 0.1], [0.0, 1.0])
    text = loop.summary()
    assert text == "line from (3.5, 0.1) to (3.5, 1.1) and back, s_max = 2 m"
    readable(text)
    np.testing.assert_allclose(points(text), loop.vertex_array)


@pytest.mark.parametrize("corner", [[1.5, 0.1], [0.3, -0.2, 0.45]], ids=["xy", "xyz"])
def test_rectangle_gives_its_sides_and_corners(corner):
    loop = rectangle(corner, 0.5, 1.0)
    text = loop.summary()
    readable(text)
    assert text.startswith("rectangle 0.5 m by 1 m, corners ")
    np.testing.assert_allclose(points(text), loop.vertex_array, atol=5e-5)
    assert s_max_of(text) == pytest.approx(loop.s_max, rel=1e-3)


def test_a_rotated_rectangle_is_given_by_its_corners_to_a_tenth_of_a_millimetre():
    angle = 0.3
    u = np.array([np.cos(angle), np.sin(angle), 0.0])
    v = np.array([-np.sin(angle), np.cos(angle), 0.0])
    start = np.array([0.61234567, 0.1, 0.25])
    loop = parallelogram(start, 0.1 * u, 0.05 * v)
    text = loop.summary()
    readable(text)
    assert text.startswith("parallelogram, corners ")
    np.testing.assert_allclose(points(text), loop.vertex_array, atol=5e-5)


def test_circle_gives_radius_center_plane_and_start():
    loop = circle([0.3, 0.1, 0.4], 0.05)
    text = loop.summary()
    readable(text)
    assert text.startswith("circle of radius 0.05 m about (0.25, 0.1, 0.4) in the x-y plane")
    center, start = points(text)
    np.testing.assert_allclose(center, loop.center)
    np.testing.assert_allclose(start, loop.start)
    assert s_max_of(text) == pytest.approx(2 * np.pi * 0.05, rel=1e-3)


def test_a_circle_off_the_coordinate_planes_names_its_axes():
    start = np.array([1.0, 1.0])
    loop = circle(start, 0.2, center=start - 0.2 * np.array([0.6, 0.8]))
    text = loop.summary()
    readable(text)
    assert "in the plane of u = (0.6, 0.8) and v = (-0.8, 0.6)" in text


def test_pose_loop_holds_its_orientation_in_degrees():
    rotation = pin.rpy.rpyToMatrix(np.pi, 1e-17, np.pi / 2)  # a tool pointing down
    loop = pose_loop(line([0.3, 0.0, 0.5], [0.1, 0.0, 0.0]), rotation, 0.1)
    text = loop.summary()
    readable(text)
    assert text == (
        "line from (0.3, 0, 0.5) to (0.4, 0, 0.5) and back; orientation held at rpy "
        "(180, 0, 90) [deg], s_max = 0.2 m"
    )
    rpy = np.radians(points(text.split("; ")[1])[0])
    np.testing.assert_allclose(pin.rpy.rpyToMatrix(*rpy), rotation, atol=1e-9)


def test_pose_loop_with_keyframes_lists_them():
    turned = pin.rpy.rpyToMatrix(0.0, 0.0, np.pi / 4)
    loop = pose_loop(line([0.3, 0.0, 0.5], [0.1, 0.0, 0.0]), np.eye(3), 0.1, [(0.1, turned)])
    text = loop.summary()
    readable(text)
    assert "orientation from rpy (0, 0, 0) through (0, 0, 45) at s = 0.1 m and back [deg]" in text


def test_csv_waypoints_name_their_file(tmp_path):
    path = tmp_path / "square.csv"
    path.write_text("1,0\n1.2,0\n1.2,0.2\n1,0.2\n1.1,0.3\n1,0\n")
    text = waypoints_csv(path).summary()
    readable(text)
    assert text.startswith(f"5 waypoints of {path}: (1, 0), (1.2, 0), (1.2, 0.2), ..., (1.1, 0.3)")
