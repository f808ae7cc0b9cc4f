"""Every value pickles and deep-copies at any time, also after native calls.

The solver caches native twins on arms and loops (``_native_arm``, ``_native_loop``); they
must stay out of the pickled state and be rebuilt on first use, so that an arm and a loop
built in one process solve the same Q-loops in another (a Dask worker).
"""

import copy
import os
import pickle

import numpy as np
import pinocchio as pin
import pytest
from distributed import Client, LocalCluster

import rik_pin as rk
from rik_pin.kinematics import ROBOT_DEFAULTS, JointLimits, bundled_urdf, task_map
from rik_pin.loops import LoopFrame, LoopSpec, pose_loop


def round_trips(value):
    """The value through pickle and through deepcopy."""
    return pickle.loads(pickle.dumps(value)), copy.deepcopy(value)


def cached_keys(value) -> list[str]:
    return [k for k in vars(value) if k.startswith("_native")]


def entries(arm, loop, count=3):
    sampled = rk.sample_entry_configurations(arm, loop.start, count, np.random.default_rng(0))
    return sampled.configurations


def assert_same_loop(a: rk.QLoop, b: rk.QLoop) -> None:
    assert a.status is b.status
    assert a.length_rad == pytest.approx(b.length_rad, rel=0, abs=1e-12)
    assert a == b


# --- loops of every kind -------------------------------------------------------------------


def xy_loops(tmp_path):
    csv = tmp_path / "square.csv"
    csv.write_text("x,y\n3.5,0.1\n3.7,0.1\n3.7,0.3\n3.5,0.3\n3.5,0.1\n")
    return {
        "line": rk.line([3.5, 0.1], [0.0, 1.0]),
        "rectangle": rk.rectangle([3.4, 0.1], 0.2, 0.3),
        "parallelogram": rk.parallelogram([3.4, 0.1], [0.2, 0.0], [0.1, 0.2]),
        "polygon": rk.loops.PolygonLoop(((3.5, 0.1), (3.7, 0.2), (3.6, 0.4))),
        "csv": rk.waypoints_csv(csv),
        "circle": rk.circle([3.5, 0.1], 0.2),
    }


@pytest.mark.parametrize("kind", ["line", "rectangle", "parallelogram", "polygon", "csv", "circle"])
def test_xy_loops_round_trip_before_and_after_native_calls(kind, pend5, tmp_path):
    loop = xy_loops(tmp_path)[kind]
    for copied in round_trips(loop):
        assert copied == loop and hash(copied) == hash(loop)
    q0 = entries(pend5, loop, 1)[0]
    first = rk.solve(pend5, loop, q0)
    assert cached_keys(loop) == ["_native_loop"]  # the cache the round trip must drop
    for copied in round_trips(loop):
        assert copied == loop and hash(copied) == hash(loop)
        assert cached_keys(copied) == []
        assert_same_loop(rk.solve(pend5, copied, q0), first)
        assert cached_keys(copied) == ["_native_loop"]  # rebuilt on first use


def test_pose_loops_round_trip_after_native_calls(panda):
    q0 = rk.start_posture(panda)
    fixed = rk.tool_loop(panda, "rectangle", q0, width=0.05, height=0.04)
    rotation = panda.placement(q0).rotation
    turning = pose_loop(
        fixed.position,
        rotation,
        panda.orientation_weight,
        [(0.09, pin.rpy.rpyToMatrix(0.1, 0, 0) @ rotation)],
    )
    for loop in (fixed, turning):
        first = rk.solve(panda, loop, q0)
        assert cached_keys(loop) and cached_keys(loop.position)
        for copied in round_trips(loop):
            assert copied == loop and hash(copied) == hash(loop)
            assert cached_keys(copied) == cached_keys(copied.position) == []
            assert_same_loop(rk.solve(panda, copied, q0), first)


@pytest.mark.parametrize("kind", ["line", "rectangle", "parallelogram", "circle"])
def test_tool_loops_round_trip_after_native_calls(kind, ur5):
    sizes = {
        "line": {"delta": [0.05, 0.0]},
        "rectangle": {"width": 0.05, "height": 0.03},
        "parallelogram": {"side1": [0.05, 0.0], "side2": [0.01, 0.03]},
        "circle": {"radius": 0.03},
    }[kind]
    q0 = rk.start_posture(ur5)
    loop = rk.tool_loop(ur5, kind, q0, **sizes)
    first = rk.solve(ur5, loop, q0)
    for copied in round_trips(loop):
        assert copied == loop
        assert_same_loop(rk.solve(ur5, copied, q0), first)


# --- arms ----------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["pend5", "arm22", "ur5", "panda", "kinova"])
def test_arms_round_trip_before_and_after_native_calls(name, request):
    arm = request.getfixturevalue(name)
    for copied in round_trips(arm):
        assert copied == arm and hash(copied) == hash(arm)
    q0 = rk.start_posture(arm)
    sizes = {"width": 0.05, "height": 0.05}
    loop = rk.tool_loop(arm, "rectangle", q0, **sizes)
    first = rk.solve(arm, loop, q0)
    assert cached_keys(arm) == ["_native_arm"]
    for copied in round_trips(arm):
        assert copied == arm and hash(copied) == hash(arm)
        assert cached_keys(copied) == []
        assert copied._data is not arm._data  # its own pin.Data, rebuilt from the model
        assert np.array_equal(copied.fk(q0), arm.fk(q0))
        assert copied.urdf_file == arm.urdf_file and copied.notes == arm.notes
        assert_same_loop(rk.solve(copied, loop, q0), first)
        assert cached_keys(copied) == ["_native_arm"]


def test_arm_equality_is_by_what_defines_it(pend5, panda):
    assert pend5 == rk.load_robot("pend5") and hash(pend5) == hash(rk.load_robot("pend5"))
    assert pend5 != rk.load_robot("pend3")
    assert pend5 != rk.load_urdf(bundled_urdf("pend5"))  # another source
    assert panda != rk.load_robot("panda", task_map="xyz")
    assert panda != rk.load_robot("panda", task_map="pose", orientation_weight=0.2)
    assert panda != rk.load_robot("panda", task_map="pose", frame="panda_hand")
    fingers = {"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02}
    assert panda != rk.load_robot("panda", task_map="pose", lock=fingers)
    assert pend5 != "pend5"


def test_a_copied_arm_with_locks_keeps_them():
    locked = rk.load_robot("panda", lock={"panda_finger_joint1": 0.01, "panda_finger_joint2": 0.0})
    for copied in round_trips(locked):
        assert copied == locked and copied.locked == locked.locked
        assert copied.model.nq == 7


def test_charts_pickle(kinova, pend5):
    for arm in (kinova, pend5):  # a tangent chart and a Euclidean one
        q = rk.start_posture(arm)
        chart = pickle.loads(pickle.dumps(arm.chart(q)))
        x = chart.x0 + 0.01
        assert np.allclose(chart.to_q(x), arm.chart(q).to_q(x), rtol=0, atol=1e-15)


# --- the other frozen values of kinematics and loops ------------------------------------------


def test_frozen_values_round_trip(pend5, panda):
    values = [
        JointLimits.from_model(panda.model),
        task_map("xy"),
        task_map("pose", 0.3),
        ROBOT_DEFAULTS["panda"],
        rk.ArmSpec(
            robot="panda", task_map=rk.TaskMapKind.POSE, lock=(("panda_finger_joint1", None),)
        ),
        LoopSpec("rectangle", LoopFrame.TOOL, width=0.1, height=0.1),
        LoopSpec("line", start=(1.0, 2.0), delta=(0.0, 1.0)),
        rk.BandOptions(tolerance=1e-4),
    ]
    q0 = entries(pend5, rk.line([3.5, 0.1], [0.0, 1.0]), 1)[0]
    values.append(rk.solve(pend5, rk.line([3.5, 0.1], [0.0, 1.0]), q0))
    for value in values:
        for copied in round_trips(value):
            assert type(copied) is type(value) and copied == value and hash(copied) == hash(value)


# --- a Dask cluster of process workers -------------------------------------------------------


def test_dask_workers_solve_like_the_client(pend5):
    arm = rk.load_robot("pend5")
    loop = rk.line([3.5, 0.1], [0.0, 1.0])
    starts = entries(arm, loop, 6)
    local = [rk.solve(arm, loop, q) for q in starts]  # native twins now cached on both
    assert cached_keys(arm) and cached_keys(loop)
    with (
        LocalCluster(
            n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
        ) as cluster,
        Client(cluster) as client,
    ):
        futures = client.map(lambda q: rk.solve(arm, loop, q), list(starts))
        remote = client.gather(futures)
        pids = set(client.run(os.getpid).values())
    assert len(pids) == 2 and os.getpid() not in pids  # really other processes
    assert len(remote) == len(local)
    for a, b in zip(remote, local, strict=True):
        assert_same_loop(a, b)
