"""LoopSpec: the one factory of loops, in the world frame or an arm's tool frame."""

import numpy as np
import pinocchio as pin
import pytest

from rik_pin import (
    LoopFrame,
    LoopKind,
    LoopSpec,
    TaskMapKind,
    circle,
    line,
    parallelogram,
    rectangle,
    start_posture,
    tool_loop,
    waypoints_csv,
)
from rik_pin.errors import (
    DimensionError,
    InvalidLoopError,
    UnknownChoiceError,
    UnknownLoopKindError,
)
from rik_pin.loops import TOOL_KINDS, PolygonLoop, PoseLoop

#: Sizes of each tool-frame kind.
SIZES = {
    LoopKind.CIRCLE: {"radius": 0.04},
    LoopKind.LINE: {"delta": (0.05, 0.02, 0.01)},
    LoopKind.PARALLELOGRAM: {"side1": (0.05, 0.01, 0.0), "side2": (0.0, 0.04, 0.02)},
    LoopKind.RECTANGLE: {"width": 0.06, "height": 0.03},
}
#: A posture of pend5 away from its stretched (singular) one.
PEND5_Q = np.array([0.3, 0.5, -0.4, 0.6, 0.2])


def posture(arm, name):
    return PEND5_Q if name == "pend5" else start_posture(arm)


def test_tool_kinds():
    assert set(TOOL_KINDS) == set(SIZES)
    assert LoopKind.CSV not in TOOL_KINDS


@pytest.mark.parametrize(
    ("kind", "frame", "given", "missing"),
    [
        ("line", "world", {}, "start, delta"),
        ("line", "world", {"start": (0, 0)}, "delta"),
        ("line", "tool", {}, "delta"),
        ("rectangle", "world", {"start": (0, 0), "height": 1.0}, "width"),
        ("rectangle", "tool", {}, "width, height"),
        ("parallelogram", "world", {"side1": (1, 0)}, "start, side2"),
        ("parallelogram", "tool", {"side2": (1, 0)}, "side1"),
        ("circle", "world", {"radius": 0.1}, "start"),
        ("circle", "tool", {}, "radius"),
        ("csv", "world", {"start": (0, 0)}, "csv"),
    ],
)
def test_missing_parameters_are_named(kind, frame, given, missing):
    with pytest.raises(
        InvalidLoopError, match=f"a {kind} loop in the {frame} frame needs {missing}$"
    ):
        LoopSpec(kind, frame, **given)


def test_unknown_kinds_and_frames():
    message = (
        "unknown loop kind 'spiral'; valid choices: circle, csv, line, parallelogram, rectangle$"
    )
    with pytest.raises(UnknownLoopKindError, match=message):
        LoopSpec("spiral")
    with pytest.raises(UnknownLoopKindError, match="'polygon'"):  # records only
        LoopSpec(LoopKind.POLYGON, start=(0, 0))
    with pytest.raises(UnknownChoiceError, match="loop frame 'body'.*tool, world"):
        LoopSpec("line", "body", delta=(1, 0))


def test_csv_loops_cannot_be_given_in_the_tool_frame(pend5, tmp_path):
    for given in ({}, {"csv": str(tmp_path / "a.csv")}):
        with pytest.raises(InvalidLoopError, match="cannot be given in the tool frame"):
            LoopSpec("csv", "tool", **given)
    with pytest.raises(InvalidLoopError, match="tool-frame kinds: circle, line"):
        tool_loop(pend5, "csv")
    with pytest.raises(UnknownLoopKindError, match="'spiral'"):
        tool_loop(pend5, "spiral", delta=(1, 0))


def test_specs_are_values():
    a = LoopSpec("line", "world", start=[1, 0], delta=np.array([0.0, 1.0]))
    b = LoopSpec(LoopKind.LINE, LoopFrame.WORLD, start=(1.0, 0.0), delta=(0.0, 1.0))
    assert a == b and hash(a) == hash(b) and len({a, b}) == 1
    assert a.kind is LoopKind.LINE and a.frame is LoopFrame.WORLD
    assert a != LoopSpec("line", "world", start=(1, 0), delta=(0.0, 2.0))


def test_world_loops_are_the_shape_functions(tmp_path):
    assert LoopSpec("line", start=(1, 0), delta=(0, 0.5)).build() == line([1, 0], [0, 0.5])
    assert LoopSpec("rectangle", start=(1, 0), width=0.2, height=0.1).build() == rectangle(
        [1, 0], 0.2, 0.1
    )
    assert LoopSpec(
        "parallelogram", start=(1, 0, 0), side1=(0.1, 0, 0), side2=(0, 0.1, 0.1)
    ).build() == parallelogram([1, 0, 0], [0.1, 0, 0], [0, 0.1, 0.1])
    assert LoopSpec("circle", start=(1, 0), radius=0.1).build() == circle([1, 0], 0.1)
    path = tmp_path / "w.csv"
    path.write_text("0,0\n1,0\n1,1\n")
    assert LoopSpec("csv", csv=str(path), close=True).build() == waypoints_csv(path, close=True)
    with pytest.raises(InvalidLoopError, match="open"):
        LoopSpec("csv", csv=str(path)).build()


def test_world_loops_of_a_pose_arm_hold_the_start_orientation(panda):
    spec = LoopSpec("line", start=(0.4, 0.0, 0.5), delta=(0.1, 0.0, 0.0))
    loop = spec.build(panda)
    assert isinstance(loop, PoseLoop) and loop.fixed_orientation
    assert loop.position == line([0.4, 0.0, 0.5], [0.1, 0.0, 0.0])
    assert loop.orientation_weight == panda.orientation_weight
    q = start_posture(panda)
    np.testing.assert_allclose(loop.rotation(0.0)[0], panda.placement(q).rotation)
    other = panda.random_configuration(np.random.default_rng(0))
    np.testing.assert_allclose(
        spec.build(panda, other).rotation(0.0)[0], panda.placement(other).rotation
    )
    flat = LoopSpec("line", start=(0.4, 0.0), delta=(0.1, 0.0)).build(panda)
    assert isinstance(flat, PolygonLoop)  # a 2-D loop is not a pose loop


@pytest.mark.parametrize("kind", sorted(SIZES, key=lambda k: k.value))
@pytest.mark.parametrize("name", ["pend5", "arm22", "ur5", "panda", "kinova"])
def test_tool_frame_loops_start_at_the_tool(name, kind, request):
    arm = request.getfixturevalue(name)
    q = posture(arm, name)
    loop = LoopSpec(kind, LoopFrame.TOOL, **SIZES[kind]).build(arm, q)
    assert loop.kind is kind and loop.dim == arm.target_size
    np.testing.assert_allclose(loop.start, arm.fk(q), atol=1e-12)
    np.testing.assert_array_equal(loop.point(loop.s_max)[0], loop.start)
    assert isinstance(loop, PoseLoop) == (arm.kind is TaskMapKind.POSE)
    assert loop == tool_loop(arm, kind.value, q, **SIZES[kind])


@pytest.mark.parametrize("name", ["pend5", "ur5", "panda", "kinova"])
def test_tool_frame_default_posture_is_the_start_posture(name, request):
    arm = request.getfixturevalue(name)
    q = start_posture(arm)
    for kind, sizes in SIZES.items():
        loop = LoopSpec(kind, "tool", **sizes).build(arm)
        np.testing.assert_allclose(loop.start, arm.fk(q), atol=1e-12)
        assert loop == tool_loop(arm, kind, **sizes) == tool_loop(arm, kind, q, **sizes)


def test_tool_frame_vectors_are_along_the_tool_axes(ur5, pend5):
    q = start_posture(ur5)
    R = ur5.placement(q).rotation
    origin = ur5.fk(q)
    far = tool_loop(ur5, "line", q, delta=(0.1, 0.0, 0.0)).vertex_array[1]
    np.testing.assert_allclose(far, origin + 0.1 * R[:, 0], atol=1e-12)
    square = tool_loop(ur5, "rectangle", q, width=0.06, height=0.03)
    assert square.kind is LoopKind.RECTANGLE
    np.testing.assert_allclose(
        square.vertex_array,
        [
            origin,
            origin + 0.06 * R[:, 0],
            origin + 0.06 * R[:, 0] + 0.03 * R[:, 1],
            origin + 0.03 * R[:, 1],
        ],
        atol=1e-12,
    )
    ring = tool_loop(ur5, "circle", q, radius=0.04)
    np.testing.assert_allclose(ring.center, origin - 0.04 * R[:, 0], atol=1e-12)
    np.testing.assert_allclose(np.cross(ring.u, ring.v), R[:, 2], atol=1e-12)
    # xy: the tool axes are those of the heading in the plane, q1 + ... + q5 for the pendulum
    heading = PEND5_Q.sum()
    far = tool_loop(pend5, "line", PEND5_Q, delta=(0.1, 0.0)).vertex_array[1]
    np.testing.assert_allclose(
        far, pend5.fk(PEND5_Q) + 0.1 * np.array([np.cos(heading), np.sin(heading)])
    )


def test_tool_frame_pose_loops_hold_the_tool_orientation(panda):
    q = start_posture(panda)
    loop = tool_loop(panda, "rectangle", q, width=0.08, height=0.08)
    assert isinstance(loop, PoseLoop) and loop.fixed_orientation
    assert loop.record_kind == "pose-rectangle"
    for R in loop.rotation(np.linspace(0, loop.s_max, 7)):
        np.testing.assert_allclose(R, panda.placement(q).rotation, atol=1e-12)
    # a step along the tool's x axis
    R0 = panda.placement(q).rotation
    np.testing.assert_allclose(loop.tangent(0.01)[0, :3], R0[:, 0], atol=1e-12)
    assert pin.log3(R0.T @ loop.rotation(loop.s_max)[0]) == pytest.approx(np.zeros(3))


def test_bad_tool_frame_loops(ur5, pend5):
    with pytest.raises(InvalidLoopError, match="needs the arm"):
        LoopSpec("line", "tool", delta=(0.1, 0.0, 0.0)).build()
    with pytest.raises(InvalidLoopError, match="positive"):
        tool_loop(ur5, "rectangle", width=0.0, height=0.1)
    with pytest.raises(InvalidLoopError, match="positive"):
        tool_loop(ur5, "circle", radius=-0.1)
    with pytest.raises(InvalidLoopError, match="non-zero"):
        tool_loop(ur5, "line", delta=(0.0, 0.0, 0.0))
    with pytest.raises(DimensionError):
        tool_loop(ur5, "line", np.zeros(5), delta=(0.1, 0.0, 0.0))
    with pytest.raises(InvalidLoopError, match="linearly independent"):
        tool_loop(pend5, "parallelogram", PEND5_Q, side1=(0.1, 0.0), side2=(0.2, 0.0))


def test_scaled_scales_the_sizes_and_keeps_the_start():
    line_spec = LoopSpec("line", start=(1.0, 0.5), delta=(0.1, -0.2))
    assert line_spec.scaled(2.0) == LoopSpec("line", start=(1.0, 0.5), delta=(0.2, -0.4))
    box = LoopSpec("rectangle", "tool", width=0.1, height=0.05)
    assert box.scaled(0.5) == LoopSpec("rectangle", "tool", width=0.05, height=0.025)
    sides = LoopSpec("parallelogram", start=(0, 0), side1=(0.1, 0.0), side2=(0.0, 0.3))
    assert sides.scaled(3.0) == LoopSpec(
        "parallelogram", start=(0, 0), side1=(0.1 * 3.0, 0.0), side2=(0.0, 0.3 * 3.0)
    )
    ring = LoopSpec("circle", start=(1, 0), radius=0.2)
    assert ring.scaled(1.5).radius == pytest.approx(0.3) and ring.scaled(1.5).start == (1.0, 0.0)
    assert ring.scaled(1.5).build().s_max == pytest.approx(1.5 * ring.build().s_max)
    assert line_spec.scaled(1.0) == line_spec


def test_scaled_tool_loops_start_at_the_same_tool_position(ur5):
    spec = LoopSpec("rectangle", "tool", width=0.1, height=0.05)
    small, large = spec.build(ur5), spec.scaled(2.0).build(ur5)
    np.testing.assert_array_equal(small.start, large.start)
    assert large.s_max == pytest.approx(2 * small.s_max)
    np.testing.assert_allclose(
        large.vertex_array - large.start, 2 * (small.vertex_array - small.start), atol=1e-12
    )
