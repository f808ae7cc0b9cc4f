"""Jerk-limited cycles (rik_pin.timing.jerk), checked on the exported file itself.

The checks do not use the time law: they read the trajectory file back and differentiate
its positions by finite differences at the export rate, as a controller would."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import rik_pin as rk
from rik_pin.errors import InvalidOptionError, MissingJerkLimitError
from rik_pin.timing import TimingLimits, TimingOptions, read_trajectory
from rik_pin.timing.limits import JERK_DEFAULTS

RATE = 1000.0


@pytest.fixture(scope="module", params=["continuous", "stop"])
def panda_cycle(request, tmp_path_factory):
    mode = request.param
    job = rk.SolveJob(
        arm=rk.ArmSpec(robot="panda"),
        loop=rk.LoopSpec("rectangle", "tool", width=0.1, height=0.1),
        entries=rk.SampledEntries(6, seed=0),
        timing=TimingOptions(mode=mode, jerk_limits=True),
    )
    result = rk.run_job(job)
    cycle = result.cycles[result.fastest]
    path = tmp_path_factory.mktemp(mode) / "cycle.csv"
    cycle.sample(rate=RATE).write(path)
    return mode, cycle, read_trajectory(path)


def _differences(q: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return np.diff(q, 1, 0) / dt, np.diff(q, 2, 0) / dt**2, np.diff(q, 3, 0) / dt**3


def _positions_around(mode: str, q: np.ndarray) -> np.ndarray:
    """The file's positions with the seam inside: the cycle run twice (continuous), or at
    rest before and after (stop)."""
    if mode == "continuous":
        assert np.allclose(q[0], q[-1], atol=1e-12)  # the last sample is the next cycle's first
        return np.vstack([q[:-1], q])
    return np.vstack([np.repeat(q[:1], 3, 0), q, np.repeat(q[-1:], 3, 0)])


def test_the_file_keeps_franka_s_jerk_velocity_and_acceleration_limits(panda_cycle):
    mode, cycle, trajectory = panda_cycle
    limits = trajectory.limits
    dt = np.diff(trajectory.t)
    assert np.allclose(dt, 1 / RATE, rtol=0, atol=1e-9)  # uniform, seam included
    velocity, acceleration, jerk = _differences(_positions_around(mode, trajectory.q), 1 / RATE)
    franka = np.array(list(JERK_DEFAULTS["panda"].values()))
    assert np.max(np.abs(jerk) / franka) <= 1.02
    assert np.max(np.abs(velocity) / limits.velocity) <= 1.0
    assert np.max(np.abs(acceleration) / limits.acceleration) <= 1.0
    assert cycle.timed.jerk_free_duration is not None
    assert cycle.duration / cycle.timed.jerk_free_duration <= 1.25


def test_a_stop_cycle_starts_and_ends_at_rest(panda_cycle):
    mode, _, trajectory = panda_cycle
    if mode != "stop":
        pytest.skip("continuous cycles pass the seam in motion")
    for end in (0, -1):
        assert np.all(trajectory.qd[end] == 0) and np.all(np.abs(trajectory.qdd[end]) < 1e-9)
    # from rest at zero acceleration, the first step moves at most j dt^3 / 6
    velocity, _, _ = _differences(trajectory.q, 1 / RATE)
    bound = 1.02 * trajectory.limits.jerk / RATE**2 / 6
    assert np.all(np.abs(velocity[[0, -1]]) <= bound + 1e-12)


def test_the_velocity_and_acceleration_columns_are_the_positions_derivatives(panda_cycle):
    _, _, trajectory = panda_cycle
    # with the jerk |q'''| <= j, Taylor bounds the central differences' errors: dt^2 j / 6
    # for the velocity and dt j / 3 for the acceleration
    q, dt, j = trajectory.q, 1 / RATE, 1.02 * trajectory.limits.jerk
    central_v = (q[2:] - q[:-2]) / (2 * dt)
    central_a = (q[2:] - 2 * q[1:-1] + q[:-2]) / dt**2
    assert np.all(np.abs(trajectory.qd[1:-1] - central_v) <= dt**2 * j / 6 + 1e-9)
    assert np.all(np.abs(trajectory.qdd[1:-1] - central_a) <= dt * j / 3 + 1e-9)


def test_jerk_limits_make_the_cycle_smoother_than_without():
    job = rk.SolveJob(
        arm=rk.ArmSpec(robot="panda"),
        loop=rk.LoopSpec("rectangle", "tool", width=0.1, height=0.1),
        entries=rk.SampledEntries(3, seed=0),
        timing=TimingOptions(mode="stop"),
    )
    result = rk.run_job(job)
    trajectory = result.cycles[result.fastest].sample(rate=RATE)
    _, _, jerk = _differences(_positions_around("stop", trajectory.q), 1 / RATE)
    franka = np.array(list(JERK_DEFAULTS["panda"].values()))
    assert np.max(np.abs(jerk) / franka) > 1.5  # the jerk-free cycle breaks them


@pytest.mark.parametrize("value", [-1.0, 0.0, float("nan"), float("inf"), (1.0, -2.0)])
def test_bad_jerk_limits_are_refused_by_name(value):
    with pytest.raises(InvalidOptionError, match="jerk limit"):
        TimingOptions(jerk=value)


def test_an_arm_without_defaults_names_the_arms_that_have_them():
    arm = rk.load_robot("ur5")
    with pytest.raises(MissingJerkLimitError, match="ur5.*arms with defaults: panda") as caught:
        TimingLimits.for_arm(arm, TimingOptions(jerk_limits=True))
    again = pickle.loads(pickle.dumps(caught.value))
    assert str(again) == str(caught.value) and again.joint == caught.value.joint
    limits = TimingLimits.for_arm(arm, TimingOptions(jerk=500.0))
    assert limits.jerk is not None and np.all(limits.jerk == 500.0)
    assert TimingLimits.from_dict(limits.to_dict()) == limits


def test_a_job_asking_jerk_limits_of_such_an_arm_fails_before_any_work():
    job = rk.SolveJob(
        arm=rk.ArmSpec(robot="ur5"),
        entries=rk.SampledEntries(5, seed=0),
        timing=TimingOptions(jerk_limits=True),
    )
    with pytest.raises(MissingJerkLimitError):
        rk.run_job(job)


def test_jerk_and_torque_limits_with_a_margin_hold_together(tmp_path):
    """Panda, 8 kg at the tool, 10 % torque margin and Franka's jerk limits: every 1 kHz
    sample of the file keeps both (RNEA torque at most 0.9 of the effort)."""
    job = rk.SolveJob(
        arm=rk.ArmSpec(robot="panda"),
        loop=rk.LoopSpec("rectangle", "tool", width=0.1, height=0.1),
        entries=rk.SampledEntries(3, seed=0),
        timing=TimingOptions(torque_limits=True, payload=8.0, torque_margin=0.1, jerk_limits=True),
    )
    result = rk.run_job(job)
    cycle = result.cycles[result.fastest]
    trajectory = cycle.sample(rate=RATE)
    ratio = trajectory.torque_ratio()
    assert ratio is not None and ratio <= 0.9 * (1 + 1e-3)
    _, _, jerk = _differences(_positions_around("stop", trajectory.q), 1 / RATE)
    assert np.max(np.abs(jerk) / trajectory.limits.jerk) <= 1.02
