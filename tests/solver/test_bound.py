"""The band's certified tracking check (``Tracking.BOUND``).

* the tip-acceleration bound C_k (``Arm.acceleration_bound`` natively,
  :func:`rik_pin.reference.bound.acceleration_bound` in Python) is never below the second
  derivative of the tip along random segments, measured by finite differences, on arms
  with revolute, continuous and prismatic joints; it is exact on a straight planar arm;
* the rotation bound (``Arm.rotation_bound``, :func:`rik_pin.reference.bound.rotation_bound`)
  likewise for ||R''||_F;
* one segment's bound (:func:`~rik_pin.reference.bound.segment_bound`) is never below its
  error on a dense grid, across polygon corners, on circles and on pose loops (keyframes);
* every converged loop re-checked on a grid ten times denser than the dense grid of
  ``Tracking.GRID`` is within the tolerance and within its own certified ``max_error``;
* the options: the default, ``faithful()`` keeps the grid, bad values raise;
* the grid rule (``Tracking.GRID``, ``faithful()``) gives the loops it gave before the bound.
"""

import functools

import numpy as np
import pinocchio as pin
import pytest

from rik_pin import loops, reference, solver
from rik_pin.errors import InvalidOptionError, UnknownChoiceError
from rik_pin.kinematics import Arm, load_robot
from rik_pin.reference.bound import (
    acceleration_bound,
    angular_rate_bound,
    curvature_bound,
    rotation_bound,
    samples,
    segment_bound,
)
from rik_pin.solver import BandOptions, Tracking, tracking_error
from rik_pin.solver.native import native_arm, native_loop

ARMS = ("pend5", "arm22", "ur5", "panda", "kinova", "rpr")


def prismatic_arm() -> Arm:
    """A spatial revolute-prismatic-revolute-revolute chain with offset links."""
    model = pin.Model()
    joints = [
        (pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.3]))),
        (pin.JointModelPX(), pin.SE3(pin.rpy.rpyToMatrix(0.2, 0.0, 0.4), np.array([0.1, 0, 0.2]))),
        (pin.JointModelRY(), pin.SE3(np.eye(3), np.array([0.4, 0.1, 0.0]))),
        (pin.JointModelRX(), pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.5, 0.0), np.array([0.3, 0, 0]))),
    ]
    parent = 0
    for i, (joint, placement) in enumerate(joints):
        parent = model.addJoint(parent, joint, placement, f"j{i}")
        model.lowerPositionLimit[model.joints[parent].idx_q] = -1.0
        model.upperPositionLimit[model.joints[parent].idx_q] = 1.0
    model.addFrame(
        pin.Frame("tip", parent, 0, pin.SE3(np.eye(3), np.array([0.2, 0.1, 0.05])), pin.OP_FRAME)
    )
    return Arm(model, "tip", task_map="xyz")


@functools.cache
def arm_of(name: str) -> Arm:
    return prismatic_arm() if name == "rpr" else load_robot(name, task_map="xyz")


def random_configuration(arm: Arm, rng: np.random.Generator) -> np.ndarray:
    return np.asarray(pin.randomConfiguration(arm.model, -np.ones(arm.nq), np.ones(arm.nq)))


def second_derivative(arm: Arm, q_a, q_b, ts, part: str, h=1e-3) -> np.ndarray:
    """||d^2 X / dt^2|| of the tip placement's ``part`` (``translation`` p, ``rotation`` R,
    Frobenius) along interpolate(q_a, q_b, t) by central differences, at ts."""
    out = []
    for t in ts:
        x = [getattr(arm.placement(arm.interpolate(q_a, q_b, t + d)), part) for d in (-h, 0.0, h)]
        out.append(np.linalg.norm((x[0] - 2 * x[1] + x[2]) / h**2))
    return np.array(out)


def tip_second_derivative(arm: Arm, q_a, q_b, ts, h=1e-3) -> np.ndarray:
    """||d^2 p / dt^2|| along interpolate(q_a, q_b, t), at ts."""
    return second_derivative(arm, q_a, q_b, ts, "translation", h)


@pytest.mark.parametrize("name", ARMS)
def test_acceleration_bound_holds_on_random_segments(name):
    """Finite differences never exceed C_k; native and Python give the same C_k."""
    arm = arm_of(name)
    assert native_arm(arm).has_acceleration_bound
    rng = np.random.default_rng(7)
    worst_ratio = 0.0
    for _ in range(40):
        q_a = random_configuration(arm, rng)
        scale = rng.choice([0.05, 0.5, 2.0])
        q_b = arm.integrate(q_a, scale * rng.standard_normal(arm.nv))
        bound = acceleration_bound(arm, q_a, q_b)
        assert native_arm(arm).acceleration_bound(q_a, q_b) == pytest.approx(bound, rel=1e-12)
        measured = tip_second_derivative(arm, q_a, q_b, np.linspace(0.0, 1.0, 21))
        # the difference quotient is within h^2 / 12 sup|p''''| of p''; 1e-6 relative covers it
        assert measured.max() <= bound * (1 + 1e-6) + 1e-9, (name, measured.max(), bound)
        worst_ratio = max(worst_ratio, measured.max() / bound)
    assert worst_ratio > 0.05  # a bound, not a vacuous one


def test_acceleration_bound_is_exact_on_a_straight_planar_arm():
    """One joint turning on the straight pend5: |p''| = v^2 |p - o_i| = v^2 w_i."""
    arm = arm_of("pend5")
    q = np.zeros(arm.nq)
    for i in range(arm.nv):
        v = np.zeros(arm.nv)
        v[i] = 0.3
        bound = acceleration_bound(arm, q, q + v)
        measured = tip_second_derivative(arm, q, q + v, [0.0], h=1e-4)[0]
        assert measured == pytest.approx(bound, rel=1e-5)


def rotation_second_derivative(arm: Arm, q_a, q_b, ts, h=1e-3) -> np.ndarray:
    """||d^2 R / dt^2||_F along interpolate(q_a, q_b, t), at ts."""
    return second_derivative(arm, q_a, q_b, ts, "rotation", h)


@pytest.mark.parametrize("name", ARMS)
def test_rotation_bound_holds_on_random_segments(name):
    """||R''||_F <= sqrt(2) (V^2 + W) (a fixed target: Omega = 0), native and Python."""
    arm = arm_of(name)
    rng = np.random.default_rng(8)
    worst_ratio = 0.0
    for _ in range(40):
        q_a = random_configuration(arm, rng)
        q_b = arm.integrate(q_a, rng.choice([0.05, 0.5, 2.0]) * rng.standard_normal(arm.nv))
        V, W = rotation_bound(arm, q_a, q_b)
        bound = np.sqrt(2) * (V * V + W)
        assert native_arm(arm).rotation_bound(q_a, q_b) == pytest.approx(bound, rel=1e-12)
        measured = rotation_second_derivative(arm, q_a, q_b, np.linspace(0.0, 1.0, 21))
        assert measured.max() <= bound * (1 + 1e-6) + 1e-9, (name, measured.max(), bound)
        worst_ratio = max(worst_ratio, measured.max() / bound)
    assert worst_ratio > 0.05


def test_pose_tasks_use_the_bound():
    panda = load_robot("panda", task_map="pose")
    assert native_arm(panda).has_acceleration_bound
    loop = loops.tool_loop(panda, "line", delta=(0.1, 0, 0))
    assert reference.bound.uses_bound(panda, loop, BandOptions())
    assert not reference.bound.uses_bound(panda, loop, BandOptions(criterion="integral"))
    assert not reference.bound.uses_bound(panda, loop, BandOptions.faithful())


def test_loop_curvature_bound():
    circle = loops.circle([0.5, 0.0, 0.5], 0.25)
    assert curvature_bound(circle) == pytest.approx(4.0, rel=1e-12)
    assert native_loop(circle).curvature_bound == pytest.approx(4.0, rel=1e-12)
    square = loops.rectangle([0.0, 0.0], 1.0, 1.0)
    assert curvature_bound(square) == native_loop(square).curvature_bound == 0.0
    # a pose loop turning by 0.5 rad over its first 0.1 m of a 0.4 m square, back after
    turn = pin.exp3(np.array([0.0, 0.0, 0.5])).reshape(-1)
    pose = loops.PoseLoop(
        loops.rectangle([0.5, 0.0, 0.5], 0.1, 0.1), (0.0, 0.1), (tuple(np.eye(3).flat), tuple(turn))
    )
    assert angular_rate_bound(pose) == pytest.approx(5.0, rel=1e-12)
    assert native_loop(pose).angular_rate_bound == pytest.approx(5.0, rel=1e-12)


SEGMENT_LOOPS = {
    "pend5-square": ("pend5", lambda arm: loops.rectangle([3.0, 0.1], 0.6, 0.6)),
    "pend5-circle": ("pend5", lambda arm: loops.circle([3.0, 0.5], 0.4)),
    "arm22-parallelogram": (
        "arm22",
        lambda arm: loops.parallelogram([1.0, 0.0, 0.5], [0.3, 0.3, 0.3], [0, 0.3, 0]),
    ),
    "kinova-circle": ("kinova", lambda arm: loops.tool_loop(arm, "circle", radius=0.05)),
    "panda-pose-line": ("panda-pose", lambda arm: loops.tool_loop(arm, "line", delta=(0.1, 0, 0))),
    "panda-pose-keyframes": ("panda-pose", lambda arm: turning_loop(arm)),
}


def turning_loop(arm: Arm) -> loops.PoseLoop:
    """A 10 cm tool square whose orientation turns by 0.3 rad about z over its first side."""
    fixed = loops.tool_loop(arm, "rectangle", width=0.1, height=0.1)
    start = np.array(fixed.keyframe_rotations[0]).reshape(3, 3)
    turned = start @ pin.exp3(np.array([0.0, 0.0, 0.3]))
    return loops.PoseLoop(
        fixed.position, (0.0, 0.1), (tuple(start.flat), tuple(turned.flat)), arm.orientation_weight
    )


@pytest.mark.parametrize("case", SEGMENT_LOOPS)
def test_segment_bound_is_never_below_the_dense_error(case):
    """Random segments (across corners too), coarse samples: the bound still holds.

    A large tolerance keeps the rule at its first samples (2 steps and the corners), where
    the chord term C h^2 / 8 carries most of the bound.
    """
    name, make = SEGMENT_LOOPS[case]
    arm = {
        "pend5": lambda: load_robot("pend5"),
        "panda-pose": lambda: load_robot("panda", task_map="pose"),
    }.get(name, lambda: arm_of(name))()
    loop = make(arm)
    options = BandOptions(tolerance=10.0, bound_points=2)
    q0 = solver.sample_entry_configurations(
        arm, loop.start, 1, np.random.default_rng(0)
    ).configurations[0]
    rng = np.random.default_rng(3)
    tight = 0.0
    for _ in range(30):
        s_a, s_b = np.sort(rng.uniform(0.0, loop.s_max, 2))
        q_a = arm.integrate(q0, 0.3 * rng.standard_normal(arm.nv))
        q_b = arm.integrate(q_a, 0.3 * rng.standard_normal(arm.nv))
        e_a, e_b = (
            samples(arm, loop, np.array([s]), q[None])[0] for s, q in ((s_a, q_a), (s_b, q_b))
        )
        error, _, _ = segment_bound(arm, loop, options, s_a, q_a, e_a, s_b, q_b, e_b)
        dense = solver.segment_error(arm, loop, s_a, q_a, s_b, q_b, 4000).max_error
        assert dense <= error.max_error * (1 + 1e-12), (case, s_a, s_b)
        tight = max(tight, dense / error.max_error)
    assert tight > 0.5


#: The study's tasks and the main job's line, solved by the default (bound) band.
TASKS = {
    "pend5-main-job": ("pend5", lambda arm: loops.line([3.5, 0.1], [0, 1])),
    "pend3-task1": ("pend3", lambda arm: loops.line([2, 0.1], [0, 0.5])),
    "arm22-task4": ("arm22", lambda arm: loops.line([1, 0, 0.5], [0.5, 0.5, 0.5])),
    "ur5-square": ("ur5", lambda arm: loops.tool_loop(arm, "rectangle", width=0.1, height=0.1)),
    "kinova-circle": ("kinova", lambda arm: loops.tool_loop(arm, "circle", radius=0.05)),
    "pend5-circle": ("pend5", lambda arm: loops.circle([3.0, 0.5], 0.4)),
    "panda-pose-line": ("panda", lambda arm: loops.tool_loop(arm, "line", delta=(0.1, 0, 0))),
    "panda-pose-keyframes": ("panda", turning_loop),
}


def dense_recheck(arm, loop, result, options) -> float:
    """Largest error on each segment at ten times the grid rule's points (Tracking.GRID)."""
    worst = 0.0
    for k in range(result.node_count - 1):
        ds = result.s[k + 1] - result.s[k]
        points = 10 * max(
            options.points_per_segment, int(np.ceil(options.resolution * ds / loop.s_max))
        )
        part = tracking_error(arm, loop, result.s[k : k + 2], result.q[k : k + 2], points)
        worst = max(worst, part.max_error)
    return worst


@pytest.mark.parametrize("case", TASKS)
def test_converged_bound_loops_pass_a_ten_times_denser_recheck(case):
    name, make = TASKS[case]
    arm = load_robot(name, task_map="pose") if name == "panda" else load_robot(name)
    loop = make(arm)
    options = BandOptions(tolerance=1e-3)
    if name.startswith("pend") or name == "arm22":
        options = options.without_limits()
    entries = solver.sample_entry_configurations(
        arm, loop.start, 12, np.random.default_rng(5)
    ).configurations
    converged = [r for r in solver.solve_all(arm, loop, entries, options) if r.converged]
    assert len(converged) >= 10
    for result in converged:
        dense = dense_recheck(arm, loop, result, options)
        assert dense <= result.max_error * (1 + 1e-12) <= options.tolerance * (1 + 1e-12)


def test_options():
    assert BandOptions().tracking is Tracking.BOUND
    assert BandOptions.faithful().tracking is Tracking.GRID
    assert BandOptions(tracking="grid").tracking is Tracking.GRID
    assert BandOptions().to_dict()["tracking"] == "bound"
    with pytest.raises(UnknownChoiceError, match="bound"):
        BandOptions(tracking="dense")
    with pytest.raises(InvalidOptionError, match="bound_points"):
        BandOptions(bound_points=1)
    with pytest.raises(InvalidOptionError, match="bound_samples"):
        BandOptions(bound_points=8, bound_samples=8)


#: One loop of each kind solved by the build before the bound existed (commit 708bfd2, the
#: default options then being today's with Tracking.GRID): entry, L [rad], max error [m],
#: nodes, Newton iterations. The grid rule must keep giving them (bit for bit on the machine
#: that wrote them; 1e-12 relative allows another CPU's rounding).
GRID_BEFORE = {
    "pend5-no-limits": (
        "pend5",
        lambda arm: loops.line([3.5, 0.1], [0, 1]),
        BandOptions(tracking=Tracking.GRID).without_limits(),
        [-0.5405527798117706, 1.6738942159439496, -2.0855185191358006, 1.7962583683837439,
         -1.0698994461012896],
        (0.6775143040360565, 0.000617955761276497, 17, 77),
    ),
    "pend5-faithful": (
        "pend5",
        lambda arm: loops.line([3.5, 0.1], [0, 1]),
        BandOptions.faithful(),
        [-0.5405527798117706, 1.6738942159439496, -2.0855185191358006, 1.7962583683837439,
         -1.0698994461012896],
        (0.6775143040360565, 0.000617955761276497, 17, 77),
    ),
    "ur5-limits": (
        "ur5",
        lambda arm: loops.tool_loop(arm, "rectangle", width=0.1, height=0.1),
        BandOptions(tracking=Tracking.GRID),
        [-8.459045647590813e-05, -0.5908489818656752, 0.9270823825342083, 0.9608829487308093,
         -1.5693731585917314, 0.4793230103730668],
        (1.4601751123755187, 0.0008600605950272635, 11, 44),
    ),
}  # fmt: skip


@pytest.mark.parametrize("case", GRID_BEFORE)
def test_the_grid_rule_gives_the_loops_of_before(case):
    name, make, options, q0, (length, max_error, nodes, iterations) = GRID_BEFORE[case]
    arm = load_robot(name)
    result = solver.solve(arm, make(arm), np.array(q0), options)
    assert result.converged
    assert (result.node_count, result.newton_iterations) == (nodes, iterations)
    assert result.length_rad == pytest.approx(length, rel=1e-12)
    assert result.max_error == pytest.approx(max_error, rel=1e-12)
