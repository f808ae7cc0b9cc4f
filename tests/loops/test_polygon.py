"""Polygons at unit speed: lines, rectangles, parallelograms, CSV waypoints."""

import numpy as np
import pytest

from rik_pin import LoopKind, line, parallelogram, rectangle, waypoints_csv
from rik_pin.errors import InvalidLoopError
from rik_pin.loops import PolygonLoop

LOOPS = {
    "line": lambda: line([2.0, 0.1], [0.0, 0.5]),
    "line3d": lambda: line([1.0, 0.0, 0.5], [0.3, 0.3, 0.3]),
    "rectangle": lambda: rectangle([1.5, 0.1], 0.5, 1.0),
    "rectangle3d": lambda: rectangle([0.4, -0.1, 0.3], 0.2, 0.1),
    "parallelogram": lambda: parallelogram([1.0, 0.0, 0.5], [0.2, 0.2, 0.2], [0.0, 0.2, 0.0]),
    "polygon": lambda: PolygonLoop(((0.0, 0.0), (1.0, 0.0), (0.3, 0.7))),
}


@pytest.mark.parametrize("name", sorted(LOOPS))
def test_loop_is_closed_and_arc_length_parametrised(name):
    loop = LOOPS[name]()
    assert loop.point(0.0).shape == (1, loop.dim)
    np.testing.assert_array_equal(loop.point(np.array([0.0]))[0], loop.start)
    np.testing.assert_array_equal(loop.point(np.array([loop.s_max]))[0], loop.start)
    s = np.linspace(0, loop.s_max, 40001)
    points = loop.point(s)
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    # unit speed: chord lengths equal ds, except at corners where they are shorter
    assert np.all(steps <= np.diff(s) * (1 + 1e-9))
    assert steps.sum() == pytest.approx(loop.s_max, rel=1e-4)
    # the tangent is the finite-difference derivative of point(s) away from corners
    h = 1e-7
    mid = s[1:-1:500]
    numeric = (loop.point(mid + h) - loop.point(mid - h)) / (2 * h)
    tangent = loop.tangent(mid)
    smooth = np.linalg.norm(numeric, axis=1) > 0.999
    assert smooth.sum() > 0.9 * len(mid)
    np.testing.assert_allclose(numeric[smooth], tangent[smooth], atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(tangent, axis=1), 1.0, atol=1e-12)


@pytest.mark.parametrize("name", sorted(LOOPS))
def test_polygons_pass_through_their_vertices(name):
    loop = LOOPS[name]()
    vertices = loop.vertex_array
    lengths = np.linalg.norm(np.diff(np.vstack([vertices, vertices[:1]]), axis=0), axis=1)
    corners = np.concatenate([[0.0], np.cumsum(lengths)[:-1]])
    np.testing.assert_allclose(loop.point(corners), vertices, atol=1e-12)
    assert loop.s_max == pytest.approx(lengths.sum())
    tangents, weights = loop.quadrature()  # the exact rule: one node per edge
    np.testing.assert_allclose(weights, lengths)
    np.testing.assert_allclose(
        tangents * weights[:, None], np.diff(np.vstack([vertices, vertices[:1]]), axis=0)
    )
    assert loop.weights.sum() == pytest.approx(1.0)


def test_line_goes_out_and_back():
    loop = line([2.0, 0.1], [0.0, 0.5])
    assert loop.kind is LoopKind.LINE and loop.record_kind == "line"
    assert loop.s_max == pytest.approx(1.0)
    np.testing.assert_allclose(loop.point(np.array([0.5]))[0], [2.0, 0.6])
    np.testing.assert_allclose(loop.point(np.array([0.75]))[0], [2.0, 0.35])
    np.testing.assert_allclose(loop.tangent(np.array([0.25, 0.75])), [[0, 1], [0, -1]])
    np.testing.assert_allclose(loop.directions, [[0.0, 1.0]])
    np.testing.assert_allclose(loop.weights, [1.0])
    assert loop.farthest_s == pytest.approx(0.5)
    assert loop.vertices == ((2.0, 0.1), (2.0, 0.6))


def test_points_outside_zero_to_s_max_are_clipped():
    loop = line([0.0, 0.0], [1.0, 0.0])
    np.testing.assert_array_equal(loop.point([-1.0, 5.0]), [[0.0, 0.0], [0.0, 0.0]])


def test_rectangle_weights_are_one_third_and_two_thirds():
    R = 0.3
    loop = rectangle([2 - R, 0.1], R, 2 * R)
    assert loop.s_max == pytest.approx(6 * R)
    np.testing.assert_allclose(loop.directions, [[1, 0], [0, 1]])
    np.testing.assert_allclose(loop.weights, [1 / 3, 2 / 3])
    np.testing.assert_allclose(loop.farthest_s, 3 * R, atol=loop.s_max / 2000)


def test_rectangle_keeps_extra_coordinates():
    loop = rectangle([0.4, -0.1, 0.3], 0.2, 0.1)
    np.testing.assert_allclose(loop.point(np.linspace(0, loop.s_max, 50))[:, 2], 0.3)
    np.testing.assert_allclose(loop.vertex_array[2], [0.6, 0.0, 0.3])


def test_parallelogram_directions_are_unit_sides():
    R = 0.5
    loop = parallelogram([1, 0, 0.5], [R, R, R], [0, R, 0])
    np.testing.assert_allclose(loop.directions, [np.ones(3) / np.sqrt(3), [0, 1, 0]])
    side1, side2 = np.sqrt(3) * R, R
    np.testing.assert_allclose(loop.weights, [side1, side2] / (side1 + side2))


def test_directions_are_signed_by_their_first_non_zero_coordinate():
    loop = line([0.0, 0.0], [-1.0, 1.0])
    np.testing.assert_allclose(loop.directions, [[np.sqrt(0.5), -np.sqrt(0.5)]])
    loop = line([0.0, 0.0, 0.0], [0.0, -1.0, 0.0])
    np.testing.assert_allclose(loop.directions, [[0.0, 1.0, 0.0]])


def test_a_repeated_first_vertex_is_dropped():
    closed = PolygonLoop(((0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 0.0)))
    assert closed == PolygonLoop(((0.0, 0.0), (1.0, 0.0), (1.0, 1.0)))
    assert closed.s_max == pytest.approx(2 + np.sqrt(2))


def test_csv_waypoints(tmp_path):
    path = tmp_path / "square.csv"
    path.write_text("x,y\n1,0\n1.2,0\n\n1.2,0.2\n1,0.2\n1,0\n")
    loop = waypoints_csv(path)
    assert loop.kind is LoopKind.CSV and loop.source == str(path)
    assert loop.s_max == pytest.approx(0.8)
    np.testing.assert_allclose(loop.start, [1, 0])
    np.testing.assert_allclose(loop.vertex_array, [[1, 0], [1.2, 0], [1.2, 0.2], [1, 0.2]])
    headless = tmp_path / "headless.csv"
    headless.write_text("1,0\n1.2,0\n1.2,0.2\n1,0.2\n")  # open: closed only on request
    with pytest.raises(InvalidLoopError, match="the path is open.*close=True"):
        waypoints_csv(headless)
    assert waypoints_csv(headless, close=True).vertices == loop.vertices


@pytest.mark.parametrize(
    "text",
    ["1,0\n1.2,0\n1.2,0.2\n1,0.2\n1,0\n", "x,y\r\n1,0\r\n1.2,0\r\n1.2,0.2\r\n1,0.2\r\n1,0\r\n"],
    ids=["no header", "header, CRLF"],
)
def test_a_byte_order_mark_is_not_part_of_the_first_row(tmp_path, text):
    # spreadsheet programs write UTF-8 CSV with a BOM: the first row is still a waypoint
    plain, marked = tmp_path / "plain.csv", tmp_path / "marked.csv"
    plain.write_text(text, newline="")
    marked.write_bytes(b"\xef\xbb\xbf" + text.encode())
    loop = waypoints_csv(marked)
    assert loop.vertices == waypoints_csv(plain).vertices
    assert loop.vertices[0] == (1.0, 0.0) and len(loop.vertices) == 4  # closed: not "open"
    assert loop.s_max == pytest.approx(0.8)
    only = tmp_path / "only.csv"
    only.write_bytes(b"\xef\xbb\xbf")
    with pytest.raises(InvalidLoopError, match="no waypoints"):
        waypoints_csv(only)


def test_bad_csv_files(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("1,0\n1,zero\n")
    with pytest.raises(InvalidLoopError, match="row 2"):
        waypoints_csv(bad)
    with pytest.raises(InvalidLoopError, match="not found"):
        waypoints_csv(tmp_path / "none.csv")
    for text in ("1,0\nnan,0\n1,0\n", "1,0\n2,inf\n1,0\n"):
        bad.write_text(text)
        with pytest.raises(InvalidLoopError, match="row 2 is not finite"):
            waypoints_csv(bad)
    ragged = tmp_path / "ragged.csv"
    ragged.write_text("1,0\n1,0,0\n")
    with pytest.raises(InvalidLoopError, match="different numbers of coordinates"):
        waypoints_csv(ragged)
    empty = tmp_path / "empty.csv"
    empty.write_text("x,y\n")
    with pytest.raises(InvalidLoopError, match="no waypoints"):
        waypoints_csv(empty)
    binary = tmp_path / "binary.csv"
    binary.write_bytes(b"\xff\xfe\x00\x81garbage")
    with pytest.raises(InvalidLoopError, match="not a text CSV"):
        waypoints_csv(binary)
    single = tmp_path / "single.csv"
    single.write_text("1,0\n")
    with pytest.raises(InvalidLoopError, match="two distinct vertices"):
        waypoints_csv(single)


def test_degenerate_polygons_are_errors():
    with pytest.raises(InvalidLoopError, match="non-zero"):
        line([0, 0], [0, 0])
    with pytest.raises(InvalidLoopError, match="linearly independent"):
        parallelogram([0, 0], [1, 0], [2, 0])
    with pytest.raises(InvalidLoopError, match="positive"):
        rectangle([0, 0], 0.0, 1.0)
    with pytest.raises(InvalidLoopError, match="positive"):
        rectangle([0, 0], 1.0, float("nan"))
    with pytest.raises(InvalidLoopError, match="same dimension.*start has 2, delta has 3"):
        line([0, 0], [1, 0, 0])
    with pytest.raises(InvalidLoopError, match="2 or more coordinates"):
        line([0], [1])
    with pytest.raises(InvalidLoopError, match="delta must be a vector of numbers"):
        line([0, 0], ["a", "b"])
    with pytest.raises(InvalidLoopError, match="finite"):
        line([0, np.inf], [1, 0])
    with pytest.raises(InvalidLoopError, match="equal consecutive vertices"):
        PolygonLoop(((0.0, 0.0), (0.0, 0.0), (1.0, 0.0)))
    with pytest.raises(InvalidLoopError, match="finite"):
        PolygonLoop(((0.0, 0.0), (np.nan, 0.0)))


def test_polygons_are_values():
    a, b = line([2.0, 0.1], [0.0, 0.5]), line([2.0, 0.1], [0.0, 0.5])
    assert a == b and a is not b and hash(a) == hash(b)
    assert line(np.array([2.0, 0.1]), (0.0, 0.5)) == a  # whatever sequence type it came from
    assert len({a, b}) == 1 and {a: "first"}[b] == "first"
    assert a != line([2.0, 0.1], [0.0, 0.6])
    assert a != line([2.0, 0.1, 0.0], [0.0, 0.5, 0.0])
    # the same vertices from another shape are another loop (records keep the shape)
    assert a != PolygonLoop(a.vertices) and a.vertices == PolygonLoop(a.vertices).vertices
    square = rectangle([0, 0], 1, 1)
    assert square != parallelogram([0, 0], [1, 0], [0, 1])
    loops = {line([0, 0], [1, 0]), line([0, 0], [1, 0]), rectangle([0, 0], 1, 2)}
    assert len(loops) == 2
    with pytest.raises(AttributeError):
        a.vertices = ()  # frozen
