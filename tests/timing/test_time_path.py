"""The library's timing (time_path, the native TOPP-RA): inside the limits at every sample,
the seam in continuous mode (the largest feasible by toppra's own test), monotone in the
limits, and the cycle's kinematics consistent."""

import numpy as np
import pytest

from rik_pin.timing import CycleMode, TimingLimits, TimingOptions, smooth_loop, time_path
from rik_pin.timing.trajectory import sample_trajectory

CASES = ["pend5_case", "ur5_case", "panda_case", "kinova_case"]


def timed(case, mode=CycleMode.STOP, **limit_options):
    arm, loop, qloop = case
    options = TimingOptions(mode=mode, **limit_options)
    spline = smooth_loop(arm, loop, qloop).spline
    return time_path(spline, TimingLimits.for_arm(arm, options), options)


@pytest.mark.parametrize("mode", list(CycleMode))
@pytest.mark.parametrize("case", CASES)
def test_no_sample_exceeds_a_limit(case, mode, request):
    path = timed(request.getfixturevalue(case), mode)
    for rate in (100.0, 1000.0, 997.0):
        trajectory = sample_trajectory(path, rate)
        velocity, acceleration = trajectory.limit_ratios()
        assert velocity <= 1 + 1e-6 and acceleration <= 1 + 1e-6
    # time-optimal: some limit is reached (up to the tightening between gridpoints)
    assert max(trajectory.limit_ratios()) > 0.97
    assert path.stretch == 1.0  # the native timing tightens stages, it does not slow down


@pytest.mark.parametrize("case", CASES)
def test_stop_mode_rests_at_the_seam_and_continuous_mode_carries_its_velocity(case, request):
    stop = sample_trajectory(timed(request.getfixturevalue(case), CycleMode.STOP), 200.0)
    assert np.all(stop.qd[0] == 0.0) and np.all(stop.qd[-1] == 0.0)
    path = timed(request.getfixturevalue(case), CycleMode.CONTINUOUS)
    assert path.seam_speed > 0
    moving = sample_trajectory(path, 200.0)
    scale = np.max(np.abs(moving.qd))
    assert np.max(np.abs(moving.qd[-1] - moving.qd[0])) <= 1e-8 * scale
    if case != "pend5_case":  # the line turns back at its start: the arm all but stops there
        assert np.max(np.abs(moving.qd[0])) > 1e-2 * scale  # the square's corner: it does not
    assert np.max(np.abs(moving.q[-1] - moving.q[0])) < 1e-12 * max(1.0, np.abs(moving.q).max())
    # not stopping at the seam saves time
    assert path.duration < timed(request.getfixturevalue(case), CycleMode.STOP).duration


def test_a_larger_seam_speed_is_infeasible(pend5_case):
    """The native continuous seam speed is the largest feasible one by toppra's controllable
    sets on the same grid (to the seam search's tolerance)."""
    from rik_pin.reference.timing import seam_feasible, timing_grid, toppra_instance

    path = timed(pend5_case, CycleMode.CONTINUOUS)
    options = TimingOptions(mode=CycleMode.CONTINUOUS)
    instance = toppra_instance(path.spline, timing_grid(path.spline, options), path.limits)
    assert seam_feasible(instance, path.seam_speed)
    assert not seam_feasible(instance, path.seam_speed * (1 + 3 * options.seam_tolerance))


@pytest.mark.parametrize("case", ["pend5_case", "ur5_case"])
def test_cycle_time_decreases_when_the_limits_grow(case, request):
    arm = request.getfixturevalue(case).arm
    base = TimingLimits.for_arm(arm)
    times = []
    for factor in (0.5, 1.0, 2.0):
        path = timed(
            request.getfixturevalue(case),
            acceleration=tuple(base.acceleration * factor),
            velocity=tuple(base.velocity * factor),
        )
        times.append(path.duration)
    assert times[0] > times[1] > times[2]
    # scaling both limits by c (velocity c, acceleration c^2) divides T by c exactly
    quick = timed(
        request.getfixturevalue(case),
        acceleration=tuple(base.acceleration * 4.0),
        velocity=tuple(base.velocity * 2.0),
    )
    assert quick.duration == pytest.approx(times[1] / 2.0, rel=2e-3)
    # only the acceleration grows: still faster, or as fast where velocity binds
    faster = timed(request.getfixturevalue(case), acceleration=tuple(base.acceleration * 2.0))
    assert faster.duration < times[1]
    # a lower velocity scale is slower
    assert timed(request.getfixturevalue(case), velocity_scale=0.1).duration > times[1]


def test_velocities_and_accelerations_are_the_derivatives_of_the_positions(ur5_case):
    """Trapezoid integrals of qdd and qd reproduce qd and q (qdd jumps at the timing grid's
    points, so it is checked integrated rather than differentiated)."""
    trajectory = sample_trajectory(timed(ur5_case, CycleMode.CONTINUOUS), 5000.0)
    t, q, qd, qdd = trajectory.t, trajectory.q, trajectory.qd, trajectory.qdd
    dt = np.diff(t)[:, None]
    from_qdd = qd[0] + np.vstack([0 * qd[:1], np.cumsum(0.5 * (qdd[1:] + qdd[:-1]) * dt, axis=0)])
    from_qd = q[0] + np.vstack([0 * q[:1], np.cumsum(0.5 * (qd[1:] + qd[:-1]) * dt, axis=0)])
    # the trapezoid errs by up to a jump of qdd times dt at each grid point (the native
    # profile's tightened stages jump a little more often than an untightened one)
    assert np.max(np.abs(from_qdd - qd)) < 5e-3 * np.abs(qd).max()
    assert np.max(np.abs(from_qd - q)) < 1e-5


@pytest.mark.parametrize("mode", list(CycleMode))
def test_time_path_keeps_jerk_limits_given_in_the_limits(panda_case, mode):
    """time_path under jerk limits returns the jerk-limited law of its own jerk-free profile,
    whose samples keep the jerk limits (the law's analytic jerk at 1 kHz)."""
    free = timed(panda_case, mode)
    limited = timed(panda_case, mode, jerk_limits=True)
    assert limited.law is not None and free.law is None
    assert limited.jerk_free_duration == free.duration
    t = np.linspace(0.0, limited.duration, int(limited.duration * 1000) + 1)
    assert np.max(np.abs(limited.jerk(t)) / limited.limits.jerk) <= 1.0
