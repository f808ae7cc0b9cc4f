"""Velocity and acceleration limits: from the URDF, the defaults, the options, and the errors."""

import pickle

import numpy as np
import pinocchio as pin
import pytest

import rik_pin as rk
from rik_pin.errors import InvalidOptionError
from rik_pin.timing import ACCELERATION_DEFAULTS, DEFAULT_ACCELERATION, TimingLimits, TimingOptions
from rik_pin.timing.limits import ACCELERATION_OPTION, VELOCITY_OPTION


def test_velocity_limits_come_from_the_urdf(ur5, pend5):
    limits = TimingLimits.for_arm(ur5)
    assert np.array_equal(limits.velocity, np.asarray(ur5.model.velocityLimit))
    assert limits.joint_names == tuple(ur5.joint_names)
    assert np.all(TimingLimits.for_arm(pend5).velocity == 10.0)  # <limit velocity="10.0">


def test_acceleration_defaults_per_arm(pend5, panda, ur5):
    assert np.all(TimingLimits.for_arm(pend5).acceleration == ACCELERATION_DEFAULTS["pend5"])
    panda_defaults = ACCELERATION_DEFAULTS["panda"]
    assert isinstance(panda_defaults, dict)
    expected = [panda_defaults[name] for name in panda.joint_names]
    assert (
        TimingLimits.for_arm(panda).acceleration.tolist()
        == expected
        == [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0]
    )
    assert np.all(TimingLimits.for_arm(ur5).acceleration == DEFAULT_ACCELERATION)


def test_a_reduced_panda_keeps_its_joints_defaults():
    """Locking a joint out of panda leaves the others their own acceleration limits."""
    lock = ["panda_finger_joint1", "panda_finger_joint2", "panda_joint7"]
    arm = rk.load_robot("panda", task_map="xyz", lock=lock)
    limits = TimingLimits.for_arm(arm)
    assert len(limits.acceleration) == 6 and limits.acceleration[1] == 7.5


def test_options_override_scale_and_per_joint(ur5):
    limits = TimingLimits.for_arm(
        ur5, TimingOptions(acceleration=(1, 2, 3, 4, 5, 6), velocity=2.0, velocity_scale=0.5)
    )
    assert np.array_equal(limits.acceleration, [1, 2, 3, 4, 5, 6])
    assert np.all(limits.velocity == 1.0)
    with pytest.raises(rk.errors.DimensionError, match="2 acceleration limits for 6 joints"):
        TimingLimits.for_arm(ur5, TimingOptions(acceleration=(1, 2)))


@pytest.mark.parametrize(
    "kwargs",
    [
        {"velocity_scale": 0.0},
        {"velocity_scale": 1.5},
        {"velocity_scale": float("nan")},
        {"acceleration": -1.0},
        {"acceleration": (1.0, float("inf"))},
        {"velocity": 0.0},
        {"mode": "pause"},
    ],
)
def test_bad_options_are_refused(kwargs):
    with pytest.raises(rk.RikError):
        TimingOptions(**kwargs)


def test_mode_parses_from_its_name():
    assert TimingOptions(mode="continuous").mode is rk.CycleMode.CONTINUOUS
    with pytest.raises(rk.errors.UnknownChoiceError, match="continuous, stop"):
        TimingOptions(mode="pause")


def test_a_zero_velocity_limit_names_the_joint_and_the_option(pend5):
    model = pend5.model.copy()
    velocity = np.array(model.velocityLimit)
    velocity[2] = 0.0
    model.velocityLimit = velocity
    arm = rk.Arm(model, frame="tip", task_map="xy")
    with pytest.raises(rk.errors.MissingLimitError) as caught:
        TimingLimits.for_arm(arm)
    error = caught.value
    assert error.joint == "joint3" and error.kind == "velocity"
    assert "joint3" in str(error) and VELOCITY_OPTION in str(error)
    restored = pickle.loads(pickle.dumps(error))
    assert str(restored) == str(error) and restored.joint == "joint3"
    # given explicitly, the limit is no longer missing
    assert np.all(TimingLimits.for_arm(arm, TimingOptions(velocity=3.0)).velocity == 3.0)
    assert "acceleration" in ACCELERATION_OPTION


def test_limits_compare_hash_and_round_trip(ur5):
    a, b = TimingLimits.for_arm(ur5), TimingLimits.for_arm(ur5)
    assert a == b and hash(a) == hash(b)
    assert TimingLimits.from_dict(a.to_dict()) == a
    assert a.scaled(2.0).acceleration[0] == 4 * a.acceleration[0]
    assert isinstance(pin.Model, type)


# --- the torque margin -------------------------------------------------------------------
@pytest.mark.parametrize("margin", [-0.1, 1.0, 1.5, float("nan"), float("inf"), True, "0.1"])
def test_a_torque_margin_outside_0_1_is_refused(margin):
    with pytest.raises(InvalidOptionError, match="torque_margin"):
        rk.TimingOptions(torque_limits=True, torque_margin=margin)


def test_a_torque_margin_needs_torque_limits():
    with pytest.raises(InvalidOptionError, match="torque_margin have no effect"):
        rk.TimingOptions(torque_margin=0.1)


def test_the_margin_keeps_every_sample_s_torque_below_its_share_of_the_effort():
    """Panda with 8 kg at the tool: timed with a 10 % margin, every 1 kHz sample's RNEA
    torque stays within 0.9 of the URDF effort, and the cycle is slower than without."""
    times, ratios = {}, {}
    for margin in (0.0, 0.1):
        job = rk.SolveJob(
            arm=rk.ArmSpec(robot="panda"),
            loop=rk.LoopSpec("rectangle", "tool", width=0.1, height=0.1),
            entries=rk.SampledEntries(4, seed=0),
            timing=rk.TimingOptions(torque_limits=True, payload=8.0, torque_margin=margin),
        )
        result = rk.run_job(job)
        cycle = result.cycles[result.fastest]
        trajectory = cycle.sample(rate=1000)
        assert trajectory.limits.torque_margin == margin
        times[margin], ratios[margin] = cycle.duration, trajectory.torque_ratio()
    assert ratios[0.1] <= 0.9 * (1 + 1e-3)
    assert ratios[0.0] > 0.9  # without the margin the cycle rides the effort limit
    assert times[0.1] > times[0.0]
