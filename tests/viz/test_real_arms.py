"""Playback of real arms (folded in from the old tests/test_robots.py): the band's
interpolation, which the playback animates, keeps a pose loop's orientation."""

import numpy as np
import pinocchio as pin
import pytest

from rik_pin import (
    pose_loop,
    sample_entry_configurations,
    solve,
    solve_all,
    start_posture,
    tool_loop,
)
from rik_pin.solver import tracking_error
from rik_pin.viz import band_configurations, build_scene, playback_entries
from rik_pin.viz.offline import RecordingWindow


def check_loop(arm, loop, result, tolerance=1e-3):
    assert result.converged, result.message
    np.testing.assert_array_equal(result.q[0], result.q[-1])
    for qk, target in zip(result.q, result.x, strict=True):
        assert np.linalg.norm(arm.residual(qk, target)) < 1e-9
    fine = tracking_error(arm, loop, result.s, result.q, points_per_segment=60)
    assert fine.max_error <= tolerance
    assert all(arm.limits.contains(qk) for qk in result.q)


@pytest.fixture(scope="module")
def panda_line(panda):
    loop = tool_loop(panda, "line", start_posture(panda), delta=[0.1, 0.0, 0.0])
    entries = sample_entry_configurations(panda, loop.start, 3, np.random.default_rng(1))
    return loop, solve_all(panda, loop, entries.configurations)


def test_panda_pose_line_holds_the_orientation_between_nodes(panda, panda_line):
    assert (panda.nv, panda.m, panda.redundancy) == (7, 6, 1)
    assert set(panda.locked) == {"panda_finger_joint1", "panda_finger_joint2"}
    loop, loops = panda_line
    rotation = loop.rotation(np.array([0.0]))[0]
    s = np.linspace(0, loop.s_max, 200)
    for result in loops:
        check_loop(panda, loop, result)
        # every configuration the playback shows keeps the tool's rotation
        for q in band_configurations(panda, result, s):
            angle = np.linalg.norm(pin.log3(rotation @ panda.placement(q).rotation.T))
            assert angle <= 1e-3 / panda.orientation_weight + 1e-12


def test_panda_pose_loop_with_a_turning_tool(panda):
    square = tool_loop(panda, "rectangle", start_posture(panda), width=0.08, height=0.08)
    start = square.rotation(np.array([0.0]))[0]
    turned = start @ pin.exp3(np.array([0.0, 0.0, 0.2]))
    loop = pose_loop(square.position, start, panda.orientation_weight, keyframes=[(0.16, turned)])
    result = solve(panda, loop, start_posture(panda))
    check_loop(panda, loop, result)
    at_keyframe = band_configurations(panda, result, [0.16])[0]
    angle = np.linalg.norm(pin.log3(turned @ panda.placement(at_keyframe).rotation.T))
    assert angle <= 1e-3 / panda.orientation_weight  # the tool has turned by 0.2 rad there


def test_panda_scene_draws_its_meshes(panda, panda_line):
    import meshcat

    loop, loops = panda_line
    window = RecordingWindow()
    info = build_scene(meshcat.Visualizer(window=window), panda, loop, playback_entries(loops))
    assert panda.visual_model is not None and panda.visual_model.ngeoms > 0
    for nodes in info.robot_nodes:
        assert len(nodes) == panda.visual_model.ngeoms
        assert all("/robot/visuals/" in node for node in nodes)
