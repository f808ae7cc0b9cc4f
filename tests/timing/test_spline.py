"""The periodic spline of a Q-loop: C² at the seam, through the nodes, tracking the X-loop."""

import numpy as np
import pytest

import rik_pin as rk
from rik_pin.timing import PeriodicSpline, configurations_of, joint_coordinates, smooth_loop

CASES = ["pend5_case", "ur5_case", "panda_case", "kinova_case"]


@pytest.mark.parametrize("case", CASES)
def test_spline_is_periodic_to_1e12_in_position_velocity_and_acceleration(case, request):
    arm, loop, qloop = request.getfixturevalue(case)
    spline = smooth_loop(arm, loop, qloop).spline
    ends = np.array([0.0, spline.s_max])
    for order in range(3):
        value = spline(ends, order)
        scale = max(1.0, float(np.max(np.abs(value))))
        assert np.max(np.abs(value[1] - value[0])) <= 1e-12 * scale, order
    # the seam's configurations are the same point of the configuration space
    q_ends = spline.configurations(arm, ends)
    assert arm.distance(q_ends[0], q_ends[1]) < 1e-12
    assert np.all(spline.seam_gap() <= 1e-12 * max(1.0, float(np.max(np.abs(spline.p)))))


@pytest.mark.parametrize("case", CASES)
def test_spline_tracks_the_x_loop_within_tolerance_on_a_fine_grid(case, request):
    arm, loop, qloop = request.getfixturevalue(case)
    smooth = smooth_loop(arm, loop, qloop)
    tolerance = rk.BandOptions().tolerance
    # an independent, finer grid than the refinement's, evaluated with the Python FK
    s = np.linspace(0.0, loop.s_max, 4001)
    errors = arm.tracking_errors(smooth.spline.configurations(arm, s), loop.point(s))
    assert errors.max() <= tolerance
    assert smooth.max_error <= tolerance
    # it passes through every node of the band, which it keeps
    assert set(qloop.s.tolist()) <= set(smooth.spline.s.tolist())
    at_nodes = smooth.spline.configurations(arm, smooth.spline.s)
    gaps = [arm.distance(a, b) for a, b in zip(at_nodes, smooth.q, strict=True)]
    assert max(gaps) < 1e-9


def test_refinement_inserts_nodes_where_the_spline_strays(pend5_case):
    """The out-and-back line turns back at s = 1: a C² path cannot follow the cusp through
    the band's own nodes, so nodes are inserted, clustered at the turn and at the seam."""
    arm, loop, qloop = pend5_case
    bare = PeriodicSpline.through(qloop.s, joint_coordinates(arm, qloop.q), tuple(arm.joint_names))
    assert bare.tracking(arm, loop)[0] > rk.BandOptions().tolerance
    smooth = smooth_loop(arm, loop, qloop)
    assert smooth.inserted > 0
    added = np.setdiff1d(smooth.spline.s, qloop.s)
    distance_to_turn = np.minimum.reduce([added, np.abs(added - 1.0), 2.0 - added])
    assert np.median(distance_to_turn) < 0.1
    # a looser tolerance needs fewer nodes
    loose = smooth_loop(arm, loop, qloop, rk.BandOptions(tolerance=5e-3))
    assert loose.inserted < smooth.inserted


def test_piecewise_linear_loop_is_unchanged(pend5_case):
    arm, loop, qloop = pend5_case
    before = rk.QLoop.from_dict(qloop.to_dict())
    smooth_loop(arm, loop, qloop)
    assert qloop == before


def test_continuous_joints_are_unwrapped(kinova):
    """Across the +-pi cut a continuous joint's coordinate moves on instead of jumping."""
    arm = kinova
    angles = np.zeros(arm.nv)
    path = []
    for a in np.linspace(3.0, 3.4, 5):  # crosses pi
        angles[0] = a
        path.append(arm.configuration_from_angles(angles))
    p = joint_coordinates(arm, np.array(path))
    assert np.allclose(np.diff(p[:, 0]), 0.1)
    back = configurations_of(arm, p)
    assert max(arm.distance(a, b) for a, b in zip(back, path, strict=True)) < 1e-12


def test_winding_joint_gives_a_periodic_derivative():
    """A coordinate gaining 2 pi over the loop: p' and p'' periodic, p(s_max) = p(0) + 2 pi."""
    s = np.linspace(0.0, 1.0, 9)
    p = np.column_stack([2 * np.pi * s + 0.3 * np.sin(2 * np.pi * s), np.cos(2 * np.pi * s)])
    spline = PeriodicSpline.through(s, p, ("a", "b"))
    assert spline.winding[0] == pytest.approx(2 * np.pi)
    assert np.all(spline.seam_gap() < 1e-12)
    fine = np.linspace(0.0, 1.0, 101)
    assert (
        np.max(np.abs(spline(fine)[:, 0] - (2 * np.pi * fine + 0.3 * np.sin(2 * np.pi * fine))))
        < 1e-2
    )


def test_spline_values_compare_and_hash(pend5_case):
    arm, loop, qloop = pend5_case
    a, b = smooth_loop(arm, loop, qloop), smooth_loop(arm, loop, qloop)
    assert a == b and hash(a) == hash(b)
    assert a.spline == b.spline


def test_limit_excess_is_measured_along_the_spline(panda, ur5_case):
    """Panda entries near their limits: the cubic may overshoot between nodes; measured."""
    loop = rk.tool_loop(panda, "rectangle", rk.start_posture(panda), width=0.1, height=0.1)
    entries = rk.sample_entry_configurations(panda, loop.start, 10, np.random.default_rng(0))
    smooth = [
        rk.timing.smooth_loop(panda, loop, q)
        for q in rk.solve_all(panda, loop, entries.configurations)
        if q.converged
    ]
    lower, upper = panda.limits.lower, panda.limits.upper
    for item in smooth:
        s = np.linspace(0.0, loop.s_max, 8001)
        q = item.spline.configurations(panda, s)
        independent = max(0.0, float(np.max(np.maximum(lower - q, q - upper))))
        assert item.limit_excess == pytest.approx(independent, rel=0.05, abs=1e-6)
        assert np.all(item.q >= lower - 1e-12) and np.all(item.q <= upper + 1e-12)  # the nodes
    assert max(item.limit_excess for item in smooth) < 1e-2
    arm, loop, qloop = ur5_case
    assert smooth_loop(arm, loop, qloop).limit_excess == 0.0
