"""The band on example-robot-data arms: ur5 (xyz), kinova (continuous joints), limits, reach.

Every converged loop is re-checked with raw Pinocchio: closure, nodes on the loop, and the
tracking error of the band's interpolation on a fine grid (pin.interpolate, pin.forwardKinematics).
"""

import numpy as np
import pinocchio as pin
import pytest

from rik_pin.errors import UnreachableTargetError
from rik_pin.kinematics import start_posture
from rik_pin.loops import line, tool_loop
from rik_pin.solver import BandOptions, StopReason, sample_entry_configurations, solve, solve_all


def fine_tracking_error(arm, loop, result, per_segment=60):
    """Largest ||x(s) - p(L_cont(s))|| over a fine grid, position task maps, raw Pinocchio."""
    data = arm.model.createData()
    worst = 0.0
    for k in range(len(result.s) - 1):
        for t in np.linspace(0.0, 1.0, per_segment + 1):
            q = pin.interpolate(arm.model, result.q[k], result.q[k + 1], t)
            pin.forwardKinematics(arm.model, data, q)
            p = pin.updateFramePlacement(arm.model, data, arm.frame_id).translation
            s = result.s[k] + t * (result.s[k + 1] - result.s[k])
            worst = max(worst, float(np.linalg.norm(loop.point(s)[0] - p[: loop.dim])))
    return worst


def test_ur5_xyz_line_closes_and_tracks(ur5):
    assert (ur5.nv, ur5.m, ur5.redundancy, ur5.frame_name) == (6, 3, 3, "tool0")
    loop = tool_loop(ur5, "line", delta=(0.15, 0.05, 0.0))
    rng = np.random.default_rng(0)
    entries = sample_entry_configurations(ur5, loop.start, 4, rng).configurations
    for result in solve_all(ur5, loop, entries):
        assert result.converged, result.message
        np.testing.assert_array_equal(result.q[0], result.q[-1])
        assert fine_tracking_error(ur5, loop, result) <= 1e-3 * 1.01
        assert all(ur5.limits.contains(q) for q in result.q)


def test_kinova_continuous_joints_never_jump(kinova):
    assert kinova.nq == 9 and kinova.nv == 6 and not kinova.is_vector_space
    loop = tool_loop(kinova, "circle", radius=0.05)
    rng = np.random.default_rng(2)
    entries = sample_entry_configurations(kinova, loop.start, 3, rng).configurations
    for result in solve_all(kinova, loop, entries):
        assert result.converged, result.message
        steps = [
            np.linalg.norm(pin.difference(kinova.model, a, b))
            for a, b in zip(result.q[:-1], result.q[1:], strict=True)
        ]
        assert max(steps) < 0.5  # no 2 pi jump between neighbouring nodes
        assert result.length_rad == pytest.approx(sum(steps), rel=1e-12)
        for q in result.q:  # continuous joints stay on the unit circle
            for joint in kinova.model.joints[1:]:
                if joint.nq == 2:
                    c, s = q[joint.idx_q : joint.idx_q + 2]
                    assert c * c + s * s == pytest.approx(1.0, abs=1e-12)
        assert fine_tracking_error(kinova, loop, result) <= 1e-3 * 1.01


def test_joint_limits_can_be_ignored(ur5):
    loop = tool_loop(ur5, "rectangle", width=0.1, height=0.1)
    q0 = start_posture(ur5)
    kept = solve(ur5, loop, q0)
    free = solve(ur5, loop, q0, BandOptions().without_limits())
    assert kept.status is StopReason.CONVERGED and free.converged
    assert all(ur5.limits.contains(q) for q in kept.q)


def test_loop_leaving_the_workspace_is_an_error_before_solving(ur5):
    q0 = start_posture(ur5)
    loop = line(ur5.fk(q0), [3.0, 0.0, 0.0])
    with pytest.raises(UnreachableTargetError, match="leaves the workspace.*reach of 1.24"):
        solve(ur5, loop, q0)
