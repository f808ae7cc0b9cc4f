"""Torque limits, the payload and the binding limit: the payload against a hand calculation,
the torques of an exported trajectory against an independent ``pin.rnea``, the limit that
binds in cases built so that one joint must bind, and the native binding limit against a
Python oracle that recomputes every limit's use from the profile (``pin.rnea`` for torque, by
rik_pin.reference.timing.TorqueOracle)."""

import csv
import json

import numpy as np
import pinocchio as pin
import pytest

import rik_pin as rk
from rik_pin import _native
from rik_pin.job.records import from_plain, to_plain
from rik_pin.reference.timing import TorqueOracle
from rik_pin.timing import TimingLimits, TimingOptions, read_trajectory, time_candidates, time_loop
from rik_pin.timing.dynamics import Dynamics, with_payload
from rik_pin.timing.profile import BindingConstraint, LimitKind

G = 9.81


def vertical(arm: rk.Arm) -> rk.Arm:
    """The arm in a vertical plane: gravity along -y, across its z joint axes."""
    model = pin.Model(arm.model)
    model.gravity = pin.Motion(np.array([0.0, -G, 0.0, 0.0, 0.0, 0.0]))
    return rk.Arm(model, arm.frame_name, arm.task_map.kind)


def tip(arm: rk.Arm, q: np.ndarray) -> pin.SE3:
    data = arm.model.createData()
    pin.framesForwardKinematics(arm.model, data, q)
    return data.oMf[arm.model.getFrameId(arm.frame_name)].copy()


def test_payload_keeps_the_kinematics_and_adds_its_weight(pend5):
    arm = vertical(pend5)
    heavy = with_payload(arm, 2.5)
    assert arm.model.inertias[5].mass == pend5.model.inertias[5].mass  # the original untouched
    rng = np.random.default_rng(0)
    for q in rng.uniform(-1, 1, (5, 5)):
        assert np.array_equal(tip(heavy, q).homogeneous, tip(arm, q).homogeneous)
    q = np.zeros(5)  # horizontal: the links along x
    zero = np.zeros(5)
    rise = pin.rnea(heavy.model, heavy.model.createData(), q, zero, zero) - pin.rnea(
        arm.model, arm.model.createData(), q, zero, zero
    )
    x_tip = tip(arm, q).translation[0]
    x_joints = np.arange(5.0)  # joint k at x = k (1 m links)
    assert np.allclose(rise, 2.5 * G * (x_tip - x_joints), rtol=1e-9, atol=1e-9)
    assert with_payload(arm, 0.0) is arm
    with pytest.raises(rk.errors.InvalidOptionError, match="payload"):
        with_payload(arm, -1.0)


def test_effort_limits_from_the_urdf_and_overrides(pend5):
    limits = TimingLimits.for_arm(pend5, TimingOptions(torque_limits=True))
    assert limits.torque.tolist() == [10.0] * 5
    given = TimingOptions(torque_limits=True, effort=(("joint3", 2.0),), payload=1.5)
    limits = TimingLimits.for_arm(pend5, given)
    assert limits.torque.tolist() == [10.0, 10.0, 2.0, 10.0, 10.0] and limits.payload == 1.5
    assert TimingLimits.from_dict(limits.to_dict()) == limits
    assert TimingLimits.for_arm(pend5).torque is None
    with pytest.raises(rk.errors.InvalidOptionError, match=r"'nosuch'; joints of this arm: joint1"):
        TimingLimits.for_arm(pend5, TimingOptions(torque_limits=True, effort=(("nosuch", 1.0),)))
    model = pin.Model(pend5.model)
    model.effortLimit = np.array([10.0, 10.0, 0.0, 10.0, 10.0])
    bare = rk.Arm(model, pend5.frame_name, pend5.task_map.kind)
    with pytest.raises(
        rk.errors.MissingLimitError, match=r"'joint3' has no usable effort.*--effort"
    ):
        TimingLimits.for_arm(bare, TimingOptions(torque_limits=True))
    fixed = TimingOptions(torque_limits=True, effort=(("joint3", 4.0),))
    assert TimingLimits.for_arm(bare, fixed).torque[2] == 4.0


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"torque_limits": True, "effort": (("joint1", 0.0),)}, "positive finite"),
        ({"torque_limits": True, "effort": (("joint1", float("nan")),)}, "positive finite"),
        ({"torque_limits": True, "effort": (("joint1", 1.0), ("joint1", 2.0))}, "more than once"),
        ({"torque_limits": True, "payload": -1.0}, "payload"),
        ({"torque_limits": True, "payload": float("inf")}, "payload"),
        ({"payload": 2.0}, "no effect without torque_limits"),
        ({"effort": (("joint1", 1.0),)}, "no effect without torque_limits"),
    ],
)
def test_bad_torque_options_are_refused(options, match):
    with pytest.raises(rk.errors.InvalidOptionError, match=match):
        TimingOptions(**options)


def test_options_round_trip_through_the_job_records():
    options = TimingOptions(torque_limits=True, effort=(("joint2", 3.5),), payload=2.0)
    assert from_plain(TimingOptions, to_plain(options)) == options
    assert from_plain(TimingOptions, json.loads(json.dumps(options.to_dict()))) == options
    old = {k: v for k, v in to_plain(TimingOptions()).items()}
    for key in ("torque_limits", "effort", "payload"):
        old.pop(key)
    assert from_plain(TimingOptions, old) == TimingOptions()  # a record of before the fields


def test_a_tight_torque_limit_binds_and_slows_the_cycle(pend5_case, tmp_path):
    arm, loop, qloop = pend5_case
    free = time_loop(arm, loop, qloop)
    options = TimingOptions(torque_limits=True, effort=(("joint3", 0.5),))
    tight = time_loop(arm, loop, qloop, options)
    looser = time_loop(
        arm, loop, qloop, TimingOptions(torque_limits=True, effort=(("joint3", 1.0),))
    )
    assert tight.binding.kind == "torque" and tight.binding.joint == "joint3"
    assert tight.binding.label == "j3 torque" and tight.binding.share > 0.3
    assert free.duration < looser.duration < tight.duration
    trajectory = tight.sample(500.0)
    # the torque of every sample by an independent RNEA, within the limit
    model = pin.Model(arm.model)
    data = model.createData()
    tau = np.array(
        [pin.rnea(model, data, q, v, a) for q, v, a in
         zip(trajectory.q, trajectory.qd, trajectory.qdd, strict=True)]
    )  # fmt: skip
    assert np.allclose(trajectory.effort, tau, rtol=1e-12, atol=1e-12)
    assert np.max(np.abs(tau[:, 2])) <= 0.5 * (1 + 1e-6)
    assert np.max(np.abs(tau[:, 2])) >= 0.5 * 0.98  # it does ride the limit
    path = trajectory.write(tmp_path / "cycle.csv")
    lines = path.read_text().splitlines()
    header = next(csv.reader(lines[:1]))
    assert header[0] == "t" and header[-5:] == [f"joint{k}_effort" for k in range(1, 6)]
    table = np.array([[float(v) for v in row] for row in csv.reader(lines[1:])])
    assert np.allclose(table[:, -5:], tau, rtol=1e-12, atol=1e-12)
    again = read_trajectory(path)
    assert again == trajectory and again.binding == tight.binding
    data_json = json.loads(trajectory.write(tmp_path / "cycle.json").read_text())
    assert np.allclose([p["effort"] for p in data_json["points"]], tau, rtol=1e-12)
    assert data_json["rik_pin"]["binding"]["joint"] == "joint3"
    assert read_trajectory(tmp_path / "cycle.json") == trajectory


def test_a_tight_velocity_limit_binds(pend5_case):
    arm, loop, qloop = pend5_case
    velocity = (10.0, 0.05, 10.0, 10.0, 10.0)
    timed = time_loop(arm, loop, qloop, TimingOptions(velocity=velocity))
    assert (timed.binding.joint, timed.binding.kind) == ("joint2", "velocity")
    assert 0 <= timed.binding.s_start < timed.binding.s_end <= loop.s_max
    assert 0 < timed.binding.share <= 1


def test_payload_raises_the_cycle_time_and_at_rest_infeasible_is_a_status(pend5_case):
    arm, loop, qloop = pend5_case
    upright = vertical(arm)
    strong = tuple((f"joint{k}", 200.0) for k in range(1, 6))
    light = TimingOptions(torque_limits=True, effort=strong, payload=0.1)
    heavier = TimingOptions(torque_limits=True, effort=strong, payload=1.0)
    t_light = time_loop(upright, loop, qloop, light).duration
    t_heavy = time_loop(upright, loop, qloop, heavier).duration
    assert t_heavy > t_light
    crushing = TimingOptions(torque_limits=True, effort=strong, payload=50.0)  # >> 200 N m
    with pytest.raises(rk.errors.TimingError, match=r"infeasible even at rest.*joint\d .* at s = "):
        time_loop(upright, loop, qloop, crushing)
    times = time_candidates(upright, loop, [qloop, qloop], crushing)
    assert times.loops == (None, None)
    assert all("infeasible even at rest" in m and "s = " in m for m in times.messages)


def test_dynamics_pickles_without_its_data(pend5):
    import pickle

    dynamics = Dynamics.of(pend5, TimingLimits.for_arm(pend5, TimingOptions(torque_limits=True)))
    assert dynamics._cached_data is None
    q = np.full((2, 5), 0.3)
    first = dynamics.effort(q, q, q)
    assert dynamics._cached_data is not None  # built by the first use
    again = pickle.loads(pickle.dumps(dynamics))
    assert again._cached_data is None  # not pickled: rebuilt on first use
    assert np.array_equal(again.effort(q, q, q), first)
    assert np.array_equal(again.torque, dynamics.torque)


# --- the binding limit against a Python oracle ------------------------------------------------

#: The oracle's limit is active where its use is at least this fraction of the largest use.
ORACLE_ACTIVE = 0.98
ORACLE_SAMPLES = 2  # points per timing-grid segment
KINDS = tuple(LimitKind)  # the oracle's axis 1: velocity, acceleration, torque


def oracle_binding(timed, dynamics=None) -> tuple[str, str, float]:
    """Joint, kind and share of the limit active over the greatest length of the profile,
    recomputed from the profile at ORACLE_SAMPLES points per grid segment (the torque by
    ``TorqueOracle.torque_use``, a Python ``pin.rnea`` per point): the library's computation
    before the native timing reported its active limits."""
    spline, grid, limits, sd = timed.spline, timed.grid, timed.limits, timed.sd
    h = np.diff(grid)
    ts = (np.arange(ORACLE_SAMPLES) + 0.5) / ORACLE_SAMPLES
    i = np.repeat(np.arange(len(grid) - 1), ORACLE_SAMPLES)
    s = (grid[:-1, None] + ts[None, :] * h[:, None]).ravel()
    u = (0.5 * np.diff(sd**2) / h)[i]
    x = np.maximum(sd[i] ** 2 + 2.0 * u * (s - grid[i]), 0.0)
    dp, ddp = spline(s, 1), spline(s, 2)
    uses = np.zeros((len(s), 3, spline.dof))
    uses[:, 0] = np.abs(dp) * np.sqrt(x)[:, None] / limits.velocity
    uses[:, 1] = np.abs(ddp * x[:, None] + dp * u[:, None]) / limits.acceleration
    if dynamics is not None:
        uses[:, 2] = TorqueOracle(dynamics).torque_use(spline, s, x, u)[0]
    active = uses >= ORACLE_ACTIVE * min(float(np.max(uses)), 1.0)
    length = np.tensordot(np.repeat(h / ORACLE_SAMPLES, ORACLE_SAMPLES), active, axes=(0, 0))
    kind, joint = np.unravel_index(int(np.argmax(length)), length.shape)
    share = float(length[kind, joint] / (grid[-1] - grid[0]))
    return limits.joint_names[joint], KINDS[kind], share


@pytest.mark.parametrize(
    ("case", "options"),
    [
        ("pend5_case", TimingOptions()),
        ("ur5_case", TimingOptions()),
        ("panda_case", TimingOptions()),
        ("pend5_case", TimingOptions(torque_limits=True, effort=(("joint3", 0.5),))),
    ],
    ids=["pend5", "ur5", "panda", "pend5-torque"],
)
def test_the_native_binding_is_the_oracles(request, case, options, tmp_path):
    arm, loop, qloop = request.getfixturevalue(case)
    timed = time_loop(arm, loop, qloop, options)
    binding = timed.binding
    assert binding is not None and binding == timed.binding  # from timed.timed.active[0]
    assert (binding.joint, binding.kind) == (
        timed.timed.active[0].joint,
        timed.timed.active[0].kind,
    )
    joint, kind, share = oracle_binding(timed.timed, timed.dynamics)
    assert (binding.joint, binding.kind) == (joint, kind)
    assert 0 < share <= 1 and 0 < binding.share <= 1  # measured differently: not compared
    assert 0 <= binding.s_start <= binding.s_end <= loop.s_max
    assert timed.timed.limits.joint_names[binding.index] == binding.joint
    if options.torque_limits:
        assert (binding.joint, binding.kind) == ("joint3", "torque")
    # the JSON round trip, and an older record with its peak
    assert BindingConstraint.from_dict(json.loads(json.dumps(binding.to_dict()))) == binding
    assert BindingConstraint.from_dict({**binding.to_dict(), "peak": 1.0}) == binding


def test_a_profile_without_active_limits_has_no_binding(pend5_case):
    from dataclasses import replace

    from rik_pin.timing.profile import binding_constraint

    timed = time_loop(*pend5_case).timed
    assert binding_constraint(replace(timed, active=())) is None


def test_limit_kinds_are_one_enum_shown_by_their_names():
    from rik_pin.timing.profile import ActiveLimit

    assert [k.value for k in LimitKind] == ["velocity", "acceleration", "torque", "jerk"]
    assert (
        [f"{k}" for k in LimitKind]
        == [str(k) for k in LimitKind]
        == ["velocity", "acceleration", "torque", "jerk"]
    )
    # the native TOPP-RA's kinds cross by member name: a Python kind for each (jerk is the
    # jerk-limited law's, in Python)
    assert {k.name for k in _native.LimitKind} == {k.name for k in LimitKind} - {"JERK"}
    binding = BindingConstraint("joint3", 2, "torque", 0.25, 1.5, 0.4)
    assert binding.kind is LimitKind.TORQUE
    assert binding.label == "j3 torque"
    assert binding.describe().startswith("the torque limit of joint 'joint3' (active over 40%")
    record = binding.to_dict()
    assert type(record["kind"]) is str and record["kind"] == "torque"
    assert ActiveLimit("acceleration", "joint1", 0.0, 1.0, 1.0).to_dict()["kind"] == "acceleration"
    with pytest.raises(rk.errors.UnknownChoiceError, match="snap"):
        BindingConstraint("joint3", 2, "snap", 0.25, 1.5, 0.4)
    assert BindingConstraint("joint3", 2, "jerk", 0.25, 1.5, 0.4).kind is LimitKind.JERK
