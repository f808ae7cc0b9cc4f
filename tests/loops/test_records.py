"""Loop records: every loop comes back equal from its record, and old files still load."""

import json

import numpy as np
import pinocchio as pin
import pytest

from rik_pin import (
    LoopKind,
    circle,
    line,
    parallelogram,
    pose_loop,
    rectangle,
    start_posture,
    tool_loop,
    waypoints_csv,
)
from rik_pin.errors import InvalidLoopError, UnknownLoopKindError
from rik_pin.loops import CircleLoop, PolygonLoop, PoseLoop, loop_from_record, loop_to_record

TURNED = pin.exp3(np.array([0.1, -0.2, 0.3]))

LOOPS = {
    "line": lambda: line([2.0, 0.1], [0.0, 0.5]),
    "line3d": lambda: line([1.0, 0.0, 0.5], [0.3, 0.3, 0.3]),
    "rectangle": lambda: rectangle([1.5, 0.1], 0.5, 1.0),
    "parallelogram": lambda: parallelogram([1.0, 0.0, 0.5], [0.2, 0.2, 0.2], [0.0, 0.2, 0.0]),
    "polygon": lambda: PolygonLoop(((0.0, 0.0), (1.0, 0.0), (0.3, 0.7))),
    "circle": lambda: circle([2.0, 0.5], 0.3),
    "circle-centered": lambda: circle([2.0, 0.5], 0.5, center=[2.0, 0.0]),
    "circle-tilted": lambda: CircleLoop(
        (0.1, 0.2, 0.3), 0.2, (1.0, 0.0, 0.0), (0.0, np.sqrt(0.5), np.sqrt(0.5))
    ),
    "pose-fixed": lambda: pose_loop(line([0.5, 0.0, 0.4], [0.1, 0.0, 0.0]), TURNED, 0.1),
    "pose-keyframes": lambda: pose_loop(
        rectangle([0.5, 0.0, 0.4], 0.1, 0.1),
        np.eye(3),
        0.2,
        keyframes=[(0.1, TURNED), (0.25, pin.exp3(np.array([0.0, 0.0, -0.4])))],
    ),
    "pose-circle": lambda: pose_loop(circle([0.5, 0.0, 0.4], 0.05), TURNED, 0.1),
}


def round_trip(loop):
    """Through the record and JSON text, as a results file stores it."""
    return loop_from_record(json.loads(json.dumps(loop_to_record(loop, count=8))))


def check_round_trip(loop):
    record = loop.describe(count=8)
    assert record == loop_to_record(loop, count=8)
    assert record["kind"] == loop.record_kind and record["s_max"] == loop.s_max
    assert len(record["sampled"]["s"]) == 9
    again = loop_from_record(record)
    assert again == loop and hash(again) == hash(loop) and type(again) is type(loop)
    assert round_trip(loop) == loop
    s = np.linspace(0, loop.s_max, 13)
    np.testing.assert_array_equal(again.point(s), loop.point(s))


@pytest.mark.parametrize("name", sorted(LOOPS))
def test_every_loop_comes_back_equal_from_its_record(name):
    check_round_trip(LOOPS[name]())


def test_csv_loops_come_back_from_their_record(tmp_path):
    path = tmp_path / "waypoints.csv"
    path.write_text("x,y,z\n0.4,0,0.3\n0.5,0,0.3\n0.5,0.1,0.35\n")
    loop = waypoints_csv(path, close=True)
    check_round_trip(loop)
    assert loop.parameters()["path"] == str(path)
    path.unlink()  # the vertices are in the record: the file is not needed any more
    assert loop_from_record(loop.describe()) == loop
    check_round_trip(pose_loop(loop, TURNED, 0.1))


@pytest.mark.parametrize("kind", ["circle", "line", "parallelogram", "rectangle"])
@pytest.mark.parametrize("name", ["ur5", "panda", "pend5"])
def test_tool_frame_loops_come_back_from_their_record(name, kind, request):
    arm = request.getfixturevalue(name)
    q = np.array([0.3, 0.5, -0.4, 0.6, 0.2]) if name == "pend5" else start_posture(arm)
    sizes = {
        "circle": {"radius": 0.04},
        "line": {"delta": (0.05, 0.02, 0.01)},
        "parallelogram": {"side1": (0.05, 0.01, 0.0), "side2": (0.0, 0.04, 0.02)},
        "rectangle": {"width": 0.06, "height": 0.03},
    }[kind]
    check_round_trip(tool_loop(arm, kind, q, **sizes))


def test_pose_records_name_the_position_loop():
    record = LOOPS["pose-keyframes"]().describe(count=4)
    assert record["kind"] == "pose-rectangle"
    parameters = record["parameters"]
    assert parameters["position_kind"] == "rectangle"
    assert parameters["keyframe_s"] == [0.0, 0.1, 0.25]
    assert parameters["orientation_weight"] == 0.2
    assert len(parameters["keyframe_rotations"]) == 3
    assert len(parameters["keyframe_rotations"][0]) == 9
    assert len(record["sampled"]["x"][0]) == 12


# --- records written before the package was split into layers (rik_pin 0.1) -----------------
# Written by that version's ``loop.describe()`` (the ``sampled`` entries left out).
OLD_LINE = {
    "kind": "line",
    "parameters": {
        "start": [2.0, 0.1],
        "delta": [0.0, 0.5],
        "vertices": [[2.0, 0.1], [2.0, 0.6]],
    },
}
OLD_RECTANGLE = {
    "kind": "rectangle",
    "parameters": {
        "corner": [1.5, 0.1, 0.2],
        "width": 0.5,
        "height": 1.0,
        "vertices": [[1.5, 0.1, 0.2], [2.0, 0.1, 0.2], [2.0, 1.1, 0.2], [1.5, 1.1, 0.2]],
    },
}
OLD_PARALLELOGRAM = {
    "kind": "parallelogram",
    "parameters": {
        "start": [1.0, 0.0, 0.5],
        "side1": [0.2, 0.2, 0.2],
        "side2": [0.0, 0.2, 0.0],
        "vertices": [[1.0, 0.0, 0.5], [1.2, 0.2, 0.7], [1.2, 0.4, 0.7], [1.0, 0.2, 0.5]],
    },
}
OLD_CIRCLE = {
    "kind": "circle",
    "parameters": {
        "start": [2.0, 0.5],
        "radius": 0.25,
        "center": [1.75, 0.5],
        "u": [1.0, 0.0],
        "v": [0.0, 1.0],
    },
}
OLD_CIRCLE_CENTERED = {
    "kind": "circle",
    "parameters": {
        "start": [2.0, 0.5],
        "radius": 0.5,
        "center": [2.0, 0.0],
        "u": [0.0, 1.0],
        "v": [-1.0, 0.0],
    },
}
# tool_frame_loop("rectangle", (0.5, 0.1, 0.4), Rz(0.5), "xyz", width=0.1, height=0.05)
OLD_TOOL_RECTANGLE = {
    "kind": "rectangle",
    "parameters": {
        "width": 0.1,
        "height": 0.05,
        "vertices": [
            [0.5, 0.1, 0.4],
            [0.5877582561890373, 0.14794255386042032, 0.4],
            [0.5637869792588271, 0.19182168195493896, 0.4],
            [0.4760287230697898, 0.14387912809451864, 0.4],
        ],
    },
}
# pose_loop(rectangle((0.5, 0, 0.4), 0.125, 0.25), Rz(0.5), 0.1, [(0.25, Rz(0.5) Ry(0.25))])
OLD_POSE = {
    "kind": "pose-rectangle",
    "parameters": {
        "position_kind": "rectangle",
        "position": {
            "corner": [0.5, 0.0, 0.4],
            "width": 0.125,
            "height": 0.25,
            "vertices": [[0.5, 0.0, 0.4], [0.625, 0.0, 0.4], [0.625, 0.25, 0.4], [0.5, 0.25, 0.4]],
        },
        "keyframe_s": [0.0, 0.25],
        "keyframe_rotations": [
            [0.8775825618903728, -0.479425538604203, 0.0, 0.479425538604203]
            + [0.8775825618903728, 0.0, 0.0, 0.0, 1.0],
            [0.8503006452922328, -0.479425538604203, 0.21711740038440563, 0.46452135963892854]
            + [0.8775825618903728, 0.11861177641841196, -0.24740395925452294, 0.0]
            + [0.9689124217106447],
        ],
        "orientation_weight": 0.1,
    },
}


def test_old_polygon_records_still_load():
    assert loop_from_record(OLD_LINE) == line([2.0, 0.1], [0.0, 0.5])
    assert loop_from_record(OLD_RECTANGLE) == rectangle([1.5, 0.1, 0.2], 0.5, 1.0)
    assert loop_from_record(OLD_PARALLELOGRAM) == parallelogram(
        [1.0, 0.0, 0.5], [0.2, 0.2, 0.2], [0.0, 0.2, 0.0]
    )
    tool = loop_from_record(OLD_TOOL_RECTANGLE)
    assert tool.kind is LoopKind.RECTANGLE
    np.testing.assert_array_equal(tool.vertex_array, OLD_TOOL_RECTANGLE["parameters"]["vertices"])
    assert tool.s_max == pytest.approx(0.3)


def test_old_circle_records_still_load():
    assert loop_from_record(OLD_CIRCLE) == circle([2.0, 0.5], 0.25)
    centered = loop_from_record(OLD_CIRCLE_CENTERED)
    assert centered == circle([2.0, 0.5], 0.5, center=[2.0, 0.0])
    np.testing.assert_allclose(centered.start, [2.0, 0.5], atol=1e-15)


def test_old_pose_records_still_load():
    loop = loop_from_record(OLD_POSE)
    assert isinstance(loop, PoseLoop) and loop.record_kind == "pose-rectangle"
    assert loop.position == rectangle([0.5, 0.0, 0.4], 0.125, 0.25)
    assert loop.keyframe_s == (0.0, 0.25) and loop.orientation_weight == 0.1
    start = pin.exp3(np.array([0.0, 0.0, 0.5]))
    turned = start @ pin.exp3(np.array([0.0, 0.25, 0.0]))
    np.testing.assert_allclose(loop.rotation(np.array([0.0, 0.25]))[0], start, atol=1e-15)
    np.testing.assert_allclose(loop.rotation(np.array([0.0, 0.25]))[1], turned, atol=1e-15)
    rebuilt = pose_loop(loop.position, start, 0.1, keyframes=[(0.25, turned)])
    s = np.linspace(0, loop.s_max, 21)
    np.testing.assert_allclose(loop.point(s), rebuilt.point(s), atol=1e-14)
    assert loop_from_record(loop.describe()) == loop


def test_records_without_vertices_are_rebuilt_from_the_shape_parameters(tmp_path):
    """Hand-written records: a shape's own parameters are enough."""
    assert loop_from_record(
        {"kind": "line", "parameters": {"start": [0, 0], "delta": [1, 0]}}
    ) == line([0, 0], [1, 0])
    assert loop_from_record(
        {"kind": "rectangle", "parameters": {"corner": [0, 0], "width": 1, "height": 2}}
    ) == rectangle([0, 0], 1, 2)
    assert loop_from_record(
        {"kind": "parallelogram", "parameters": {"start": [0, 0], "side1": [1, 0], "side2": [1, 1]}}
    ) == parallelogram([0, 0], [1, 0], [1, 1])
    assert loop_from_record(
        {"kind": "circle", "parameters": {"start": [1, 0], "radius": 0.5}}
    ) == circle([1, 0], 0.5)
    assert loop_from_record(
        {"kind": "circle", "parameters": {"start": [1, 0], "radius": 1.0, "center": [0, 0]}}
    ) == circle([1, 0], 1.0, center=[0, 0])
    path = tmp_path / "w.csv"
    path.write_text("0,0\n1,0\n1,1\n")
    assert loop_from_record({"kind": "csv", "parameters": {"path": str(path)}}) == waypoints_csv(
        path, close=True
    )


def test_bad_records():
    with pytest.raises(UnknownLoopKindError, match="'spiral'"):
        loop_from_record({"kind": "spiral", "parameters": {}})
    with pytest.raises(InvalidLoopError, match="lacks 'parameters'"):
        loop_from_record({"kind": "line"})
    with pytest.raises(InvalidLoopError, match="lacks 'kind'"):
        loop_from_record({"parameters": {}})
    with pytest.raises(InvalidLoopError, match="lacks 'delta'"):
        loop_from_record({"kind": "line", "parameters": {"start": [0, 0]}})
    with pytest.raises(InvalidLoopError, match="needs its vertices"):
        loop_from_record({"kind": "polygon", "parameters": {}})
    with pytest.raises(InvalidLoopError, match="malformed"):
        loop_from_record({"kind": "circle", "parameters": {"start": [0, 0], "radius": "big"}})
    with pytest.raises(InvalidLoopError, match="malformed"):
        loop_from_record({"kind": "line", "parameters": 5})
    with pytest.raises(InvalidLoopError, match="non-zero"):
        loop_from_record({"kind": "line", "parameters": {"start": [0, 0], "delta": [0, 0]}})
    with pytest.raises(InvalidLoopError, match="lacks 'position_kind'"):
        loop_from_record({"kind": "pose-line", "parameters": {}})
