"""The native TOPP-RA against toppra (the oracle, rik_pin.reference.timing) on the same
splines and grids: the cycle time, every sample inside every limit (torque re-checked with an
independent pin.rnea), monotone in the limits, the continuous seam, the named error of a path
infeasible at rest, and the oracle's own profile (its uniform slow-down) against the native."""

import numpy as np
import pinocchio as pin
import pytest

from rik_pin.reference.timing import SplinePath, parametrize, time_path_toppra, timing_grid
from rik_pin.timing import CycleMode, TimingLimits, TimingOptions, smooth_loop
from rik_pin.timing.dynamics import Dynamics
from rik_pin.timing.spline import configurations_of
from rik_pin.timing.topp import TorqueInfeasibleError, time_path_native, time_paths_native
from rik_pin.timing.trajectory import sample_trajectory

CASES = ["pend5_case", "ur5_case", "panda_case"]


def spline_of(case):
    arm, loop, qloop = case
    return smooth_loop(arm, loop, qloop).spline


def toppra_duration(arm, spline, limits, options, tau=None, speed=0.0):
    """toppra's cycle time on the native grid-to-be (no slow-down), from and to ``speed``."""
    import toppra.algorithm
    import toppra.constraint

    constraints = [
        toppra.constraint.JointVelocityConstraint(limits.velocity),
        toppra.constraint.JointAccelerationConstraint(limits.acceleration),
    ]
    if tau is not None:
        data = arm.model.createData()

        def inverse(q, qd, qdd):
            config = configurations_of(arm, np.atleast_2d(q))[0]
            return np.array(pin.rnea(arm.model, data, config, qd, qdd))

        constraints.append(
            toppra.constraint.JointTorqueConstraint(
                inverse,
                np.column_stack([-tau, tau]),
                np.zeros(len(tau)),
                discretization_scheme=toppra.constraint.DiscretizationType.Interpolation,
            )  # fmt: skip
        )
    grid = timing_grid(spline, options)
    instance = toppra.algorithm.TOPPRA(
        constraints, SplinePath(spline), gridpoints=grid, solver_wrapper="seidel",
        parametrizer="ParametrizeConstAccel",
    )  # fmt: skip
    sd = parametrize(instance, speed, options.seam_tolerance)
    assert sd is not None
    return float(np.sum(2.0 * np.diff(grid) / (sd[:-1] + sd[1:])))


def gravity_top(arm, spline):
    """The largest |g_j(q(s))| per joint along the path [N m]."""
    s = np.linspace(0.0, spline.s_max, 200)
    data = arm.model.createData()
    gravity = np.array(
        [pin.computeGeneralizedGravity(arm.model, data, q) for q in spline.configurations(arm, s)]
    )
    return np.max(np.abs(gravity), axis=0)


def torque_limits(arm, spline, fraction):
    """A torque limit per joint: ``fraction`` of the largest gravity torque along the path
    plus that torque (so the dynamic part binds), at least 1 N m."""
    return np.maximum(gravity_top(arm, spline) * (1.0 + fraction), 1.0)


def assert_inside(arm, path, limits, tau=None, tolerance=1e-6):
    for rate in (1000.0, 997.0):
        trajectory = sample_trajectory(path, rate)
        velocity, acceleration = trajectory.limit_ratios()
        assert velocity <= 1 + tolerance and acceleration <= 1 + tolerance
        if tau is not None:
            data = arm.model.createData()
            configs = configurations_of(arm, trajectory.q)
            effort = np.array(
                [
                    pin.rnea(arm.model, data, q, v, a)
                    for q, v, a in zip(configs, trajectory.qd, trajectory.qdd, strict=True)
                ]
            )
            assert np.max(np.abs(effort) / tau) <= 1 + tolerance


@pytest.mark.parametrize("mode", list(CycleMode))
@pytest.mark.parametrize("case", CASES)
def test_native_matches_toppra_and_keeps_every_limit(case, mode, request):
    arm, _, _ = c = request.getfixturevalue(case)
    spline = spline_of(c)
    options = TimingOptions(mode=mode)
    limits = TimingLimits.for_arm(arm, options)
    path = time_path_native(spline, limits, options)
    oracle = toppra_duration(arm, spline, limits, options, speed=path.seam_speed)
    assert abs(path.duration / oracle - 1) <= 5e-3
    assert path.stretch == 1.0
    assert_inside(arm, path, limits)
    assert path.active and path.active[0].kind in ("velocity", "acceleration")
    if mode is CycleMode.CONTINUOUS:
        assert path.seam_speed > 0 and path.sd[0] == path.sd[-1]
        stop = time_path_native(spline, limits, TimingOptions(mode=CycleMode.STOP))
        assert path.duration < stop.duration
    else:
        assert path.sd[0] == 0.0 and path.sd[-1] == 0.0


@pytest.mark.parametrize("case", ["pend5_case", "panda_case"])
def test_torque_limits_match_toppra_and_hold_on_an_independent_rnea(case, request):
    arm, _, _ = c = request.getfixturevalue(case)
    spline = spline_of(c)
    options = TimingOptions()
    limits = TimingLimits.for_arm(arm, options)
    free = time_path_native(spline, limits, options)
    tau = torque_limits(arm, spline, 0.05)
    path = time_path_native(spline, limits, options, arm=arm, torque=tau)
    oracle = toppra_duration(arm, spline, limits, options, tau=tau)
    assert abs(path.duration / oracle - 1) <= 5e-3
    assert path.duration > free.duration  # the torque limits bind
    assert any(a.kind == "torque" for a in path.active)
    assert_inside(arm, path, limits, tau)


@pytest.mark.parametrize("case", CASES)
def test_cycle_time_decreases_when_the_limits_grow(case, request):
    arm, _, _ = c = request.getfixturevalue(case)
    spline = spline_of(c)
    options = TimingOptions()
    limits = TimingLimits.for_arm(arm, options)
    durations = [time_path_native(spline, limits.scaled(f), options).duration for f in (0.5, 1, 2)]
    assert durations[0] > durations[1] > durations[2]
    assert durations[0] / durations[1] == pytest.approx(2.0, rel=1e-3)  # T scales as 1 / f


def test_a_path_infeasible_at_rest_is_a_named_error(panda_case):
    arm, _, _ = panda_case
    spline = spline_of(panda_case)
    options = TimingOptions()
    limits = TimingLimits.for_arm(arm, options)
    tau = torque_limits(arm, spline, 0.05)
    tau[1] = 0.5 * gravity_top(arm, spline)[1]  # joint 2: half its gravity torque
    with pytest.raises(TorqueInfeasibleError) as error:
        time_path_native(spline, limits, options, arm=arm, torque=tau)
    assert error.value.joint == limits.joint_names[1]
    assert 0.0 <= error.value.s <= spline.s_max and error.value.torque > error.value.limit
    assert limits.joint_names[1] in str(error.value)
    # in a batch it is that candidate's result, not a raise
    results = time_paths_native([spline, spline], limits, options, arm=arm, torque=tau)
    assert all(isinstance(r, TorqueInfeasibleError) for r in results)


@pytest.mark.parametrize("mode", list(CycleMode))
@pytest.mark.parametrize("case", ["pend5_case", "ur5_case"])
def test_the_toppra_oracle_slows_down_uniformly_and_agrees_with_the_native(case, mode, request):
    arm, _, _ = c = request.getfixturevalue(case)
    spline = spline_of(c)
    options = TimingOptions(mode=mode)
    limits = TimingLimits.for_arm(arm, options)
    oracle = time_path_toppra(spline, limits, options)
    native = time_path_native(spline, limits, options)
    assert np.array_equal(oracle.grid, timing_grid(spline, options))
    assert oracle.active == () and 1.0 <= oracle.stretch < 1.02
    assert abs(oracle.duration / native.duration - 1) <= 1e-2
    assert_inside(arm, oracle, limits)
    if mode is CycleMode.CONTINUOUS:
        assert oracle.seam_speed > 0 and oracle.sd[0] == oracle.sd[-1]
    else:
        assert oracle.sd[0] == 0.0 and oracle.sd[-1] == 0.0


def test_the_toppra_oracle_keeps_the_torque_limits(pend5_case):
    from rik_pin.errors import TimingError
    from rik_pin.timing import time_path

    arm, _, _ = pend5_case
    spline = spline_of(pend5_case)
    options = TimingOptions(torque_limits=True, effort=(("joint3", 0.5),))
    limits = TimingLimits.for_arm(arm, options)
    dynamics = Dynamics.of(arm, limits)
    oracle = time_path_toppra(spline, limits, options, dynamics)
    native = time_path(spline, limits, options, dynamics)
    assert native.active[0].kind == "torque"
    assert abs(oracle.duration / native.duration - 1) <= 1e-2
    assert_inside(arm, oracle, limits, dynamics.torque)
    for timing in (time_path_toppra, time_path):
        with pytest.raises(TimingError, match="torque limits need the arm's dynamics"):
            timing(spline, limits, options)
