"""The elastic band: closed loops that track the X-loop, checked with Pinocchio directly
(``pin.interpolate`` for L_cont(s), frame placements for k, ``pin.difference`` for L), and
every reason the band can stop.

Every test of the band runs twice, on the native core (``rik_pin.solver``) and on its
Python form (``rik_pin.reference``), so each is checked against the oracles on its own and
not only through its agreement with the other (tests/solver/test_native.py)."""

import json
from dataclasses import FrozenInstanceError, replace

import numpy as np
import pinocchio as pin
import pytest

from rik_pin import reference, solver
from rik_pin.errors import (
    InvalidOptionError,
    OffLoopConfigurationError,
    RikError,
    UnknownChoiceError,
)
from rik_pin.kinematics import Arm, start_posture
from rik_pin.loops import circle, line, parallelogram, rectangle, tool_loop
from rik_pin.solver import (
    BandOptions,
    Criterion,
    NewtonOptions,
    StopReason,
    newton_solve,
    sample_entry_configurations,
)

#: The two implementations of the band, each with solve and solve_all.
IMPLEMENTATIONS = {"native": solver, "reference": reference}


@pytest.fixture(scope="module", params=sorted(IMPLEMENTATIONS))
def band(request):
    """``rik_pin.solver`` or ``rik_pin.reference``: the band under test."""
    return IMPLEMENTATIONS[request.param]


PAPER = BandOptions().without_limits()  # the paper's arms: joint limits ignored
#: The band samples each segment at 16+ points; a finer independent sampling may find a
#: slightly larger maximum between them.
SLACK = 1.01

CASES = {
    "pend3-line": ("pend3", lambda arm: line([2.0, 0.1], [0.0, 0.5])),
    "pend3-rectangle": ("pend3", lambda arm: rectangle([1.7, 0.1], 0.3, 0.6)),
    "pend3-circle": ("pend3", lambda arm: circle([2.0, 0.1], 0.3)),
    "pend5-line": ("pend5", lambda arm: line([2.5, 0.1], [0.0, 2.0])),
    "arm22-line": ("arm22", lambda arm: line([1.0, 0.0, 0.5], [0.5, 0.5, 0.5])),
    "arm22-parallelogram": (
        "arm22",
        lambda arm: parallelogram([1.0, 0.0, 0.5], [0.3, 0.3, 0.3], [0, 0.3, 0]),
    ),
    "kinova-line": ("kinova", lambda arm: tool_loop(arm, "line", delta=(0.1, 0.1, 0.0))),
}


def residual(arm, data, q, x):
    """x - k(q) from Pinocchio's frame placement (pose: position and w log3(R* R^T))."""
    pin.framesForwardKinematics(arm.model, data, q)
    placement = data.oMf[arm.frame_id]
    if arm.target_size == 12:
        rotation_error = pin.log3(x[3:].reshape(3, 3) @ placement.rotation.T)
        return np.concatenate(
            [x[:3] - placement.translation, arm.orientation_weight * rotation_error]
        )
    return x - placement.translation[: arm.m]


def independent_tracking(arm, loop, result, points=64):
    """Max and trapezoid integral of ||x(s) - k(L_cont(s))|| with L_cont from pin.interpolate."""
    data = arm.model.createData()
    worst, integral = 0.0, 0.0
    for k in range(result.node_count - 1):
        ts = np.linspace(0.0, 1.0, points + 1)
        s = result.s[k] + ts * (result.s[k + 1] - result.s[k])
        errors = np.array(
            [
                np.linalg.norm(
                    residual(
                        arm, data, pin.interpolate(arm.model, result.q[k], result.q[k + 1], t), x
                    )
                )
                for t, x in zip(ts, loop.point(s), strict=True)
            ]
        )
        worst = max(worst, float(errors.max()))
        integral += float(np.sum(0.5 * (errors[1:] + errors[:-1]) * np.diff(s)))
    return worst, integral


def pin_length(arm, q):
    return sum(
        np.linalg.norm(pin.difference(arm.model, a, b)) for a, b in zip(q[:-1], q[1:], strict=True)
    )


@pytest.fixture(scope="module")
def solved(request, band):
    """Loops solved from 6 sampled entries of every case, shared by this module's tests."""
    out = {}
    for case, (arm_name, make) in CASES.items():
        arm = request.getfixturevalue(arm_name)
        loop = make(arm)
        entries = sample_entry_configurations(arm, loop.start, 6, np.random.default_rng(11))
        out[case] = (arm, loop, band.solve_all(arm, loop, entries.configurations, PAPER))
    return out


@pytest.mark.parametrize("case", sorted(CASES))
def test_converged_loops_are_closed_and_track(case, solved):
    arm, loop, loops = solved[case]
    converged = [result for result in loops if result.converged]
    assert len(converged) >= 5, [r.message for r in loops]
    data = arm.model.createData()
    for result in converged:
        # closed: the same configuration at s = 0 and s = s_max
        np.testing.assert_array_equal(result.q[0], result.q[-1])
        assert result.s[0] == 0.0 and result.s[-1] == loop.s_max
        assert np.all(np.diff(result.s) > 0)
        np.testing.assert_allclose(result.x, loop.point(result.s))
        # every node is on its own loop point within the Newton tolerance
        node_errors = [
            np.linalg.norm(residual(arm, data, q, x))
            for q, x in zip(result.q, result.x, strict=True)
        ]
        assert max(node_errors) < PAPER.newton.tolerance
        # L_cont tracks the loop between nodes too
        worst, integral = independent_tracking(arm, loop, result)
        assert integral <= PAPER.tolerance * loop.s_max
        assert result.max_error <= PAPER.tolerance
        if reference.bound.uses_bound(arm, loop, PAPER):
            # certified (Tracking.BOUND, the default): max_error bounds every s, no slack
            assert worst <= result.max_error
            # the integral is the trapezoid over the bound's few samples per segment
            assert result.integral_error == pytest.approx(integral, rel=0.15)
        else:
            assert worst <= SLACK * PAPER.tolerance
            assert result.integral_error == pytest.approx(integral, rel=0.05)
        # L = sum ||difference(q_k, q_k+1)||
        assert result.length_rad == pytest.approx(pin_length(arm, result.q), rel=1e-12)
        assert result.length_deg == pytest.approx(np.degrees(result.length_rad))
        assert result.newton_iterations >= result.band_steps == result.node_count - 2


def test_q_m_is_the_first_band_step(solved):
    arm, loop, loops = solved["pend3-line"]
    farthest = np.array([2.0, 0.6])
    for result in loops:
        q0 = result.q0
        first = newton_solve(arm, q0, farthest, PAPER.newton, anchors=(q0, q0))
        np.testing.assert_allclose(result.q_m, first.q, atol=1e-12)
        assert np.linalg.norm(residual(arm, arm.model.createData(), result.q_m, farthest)) < 1e-10
        assert any(np.array_equal(result.q_m, q) for q in result.q)


def test_shorter_loop_for_the_stretched_first_joint(pend3, band):
    # the paper's Fig. 3: an entry where mainly q1 moves gives a short loop; q3 near 0
    # (last links stretched) forces all joints to move a lot
    loop = line([2.0, 0.1], [0.0, 0.2])
    entries = sample_entry_configurations(
        pend3, loop.start, 60, np.random.default_rng(2)
    ).configurations
    lengths = np.array([band.solve(pend3, loop, q).length_rad for q in entries])
    longest, shortest = entries[np.argmax(lengths)], entries[np.argmin(lengths)]
    assert abs(np.cos(longest[2])) > 0.9  # near-singular: last joint almost straight or folded
    assert abs(np.sin(longest[2])) < abs(np.sin(shortest[2]))
    assert lengths.max() > 1.3 * lengths.min()


def test_pose_loops_on_panda_converge_and_track(panda, band):
    q0 = start_posture(panda)
    for loop in (
        tool_loop(panda, "rectangle", width=0.1, height=0.08),
        tool_loop(panda, "circle", radius=0.05),
    ):
        result = band.solve(panda, loop, q0)
        assert result.converged, result.message
        assert loop.dim == 12 and result.x.shape == (result.node_count, 12)
        np.testing.assert_array_equal(result.q[0], result.q[-1])
        worst, integral = independent_tracking(panda, loop, result)
        assert worst <= SLACK * BandOptions().tolerance
        assert integral <= BandOptions().tolerance * loop.s_max
        limits = panda.model
        assert np.all(result.q >= limits.lowerPositionLimit)
        assert np.all(result.q <= limits.upperPositionLimit)
        assert result.length_rad == pytest.approx(pin_length(panda, result.q), rel=1e-12)


# --- why the band stops -------------------------------------------------------------------------


@pytest.fixture(scope="module")
def pend5_task(pend5):
    loop = line([2.5, 0.1], [0.0, 2.0])
    q0 = sample_entry_configurations(pend5, loop.start, 1, np.random.default_rng(1)).configurations[
        0
    ]
    return pend5, loop, q0


def test_node_cap_is_a_result_not_an_exception(pend5_task, band):
    arm, loop, q0 = pend5_task
    result = band.solve(arm, loop, q0, replace(PAPER, max_nodes=6))
    assert result.status is StopReason.NODE_CAP and not result.converged
    assert result.node_count == 6 and result.max_error > 1e-3
    assert "6 nodes" in result.message
    np.testing.assert_array_equal(result.q[0], result.q[-1])  # closed even when abandoned


def test_newton_failure_is_a_result(pend5_task, band):
    arm, loop, q0 = pend5_task
    options = replace(PAPER, newton=replace(PAPER.newton, max_iterations=1))
    result = band.solve(arm, loop, q0, options)
    assert result.status is StopReason.NEWTON_FAILED
    assert "1 iterations" in result.message
    assert np.all(np.isnan(result.q_m))


def test_a_segment_too_short_to_split_stalls(pend5_task, band):
    arm, loop, q0 = pend5_task  # s_max = 4: the first split is at s = 2, the next near 1
    result = band.solve(arm, loop, q0, replace(PAPER, min_segment=1.5))
    assert result.status is StopReason.STALLED
    assert result.node_count == 3 and "cannot be split" in result.message


def tight_pendulum(pend5, limit):
    model = pin.Model(pend5.model)
    model.lowerPositionLimit = np.full(5, -limit)
    model.upperPositionLimit = np.full(5, limit)
    return Arm(model, frame="tip", task_map="xy")


def test_tight_joint_limits_stop_the_band_and_say_which(pend5, band):
    arm = tight_pendulum(pend5, 0.6)
    q0 = np.array([0.1, 0.2, 0.3, 0.2, 0.1])
    loop = line(arm.fk(q0), [-2.0, 0.0])  # folding back needs more than 0.6 rad per joint
    result = band.solve(arm, loop, q0)
    assert result.status is StopReason.JOINT_LIMITS
    assert "inside the joint limits" in result.message and "joint" in result.message
    assert np.all(np.abs(result.q) <= 0.6)
    free = band.solve(arm, loop, q0, BandOptions().without_limits())
    assert free.converged and np.abs(free.q).max() > 0.6


def test_default_joint_limits_are_kept_or_the_loop_says_why(pend5, band):
    loop = line([2.5, 0.1], [0.0, 2.0])
    entries = sample_entry_configurations(pend5, loop.start, 12, np.random.default_rng(0))
    loops = band.solve_all(pend5, loop, entries.configurations)  # limits [-pi, pi] kept
    statuses = {r.status for r in loops}
    assert statuses <= {StopReason.CONVERGED, StopReason.JOINT_LIMITS}
    assert StopReason.CONVERGED in statuses
    for result in loops:
        assert np.all(np.abs(result.q) <= np.pi)
    ignored = band.solve_all(pend5, loop, entries.configurations, PAPER)
    assert all(r.converged for r in ignored)


def test_an_entry_off_the_loop_is_an_error_or_a_rejected_candidate(pend5_task, band):
    arm, loop, q0 = pend5_task
    with pytest.raises(OffLoopConfigurationError, match=r"x\(0\) = \[2.5, 0.1\]"):
        band.solve(arm, loop, np.zeros(5))
    loops = band.solve_all(arm, loop, np.array([np.zeros(5), q0]), PAPER)
    assert loops[0].status is StopReason.REJECTED and "x(0)" in loops[0].message
    assert np.isnan(loops[0].length_rad) and loops[0].band_steps == 0
    assert loops[1].converged


def test_entry_slightly_off_is_polished(pend5_task, band):
    arm, loop, q0 = pend5_task
    result = band.solve(arm, loop, q0 + 1e-5)
    assert result.converged
    assert np.linalg.norm(residual(arm, arm.model.createData(), result.q0, loop.start)) < 1e-10


# --- criteria and variants ----------------------------------------------------------------------


def test_integral_criterion_bounds_the_integral(pend3, band):
    loop = line([2.0, 0.1], [0.0, 0.5])
    q0 = sample_entry_configurations(pend3, loop.start, 1, np.random.default_rng(4)).configurations[
        0
    ]
    options = BandOptions(criterion="integral", tolerance=1e-4)
    assert options.criterion is Criterion.INTEGRAL
    result = band.solve(pend3, loop, q0, options)
    assert result.converged and result.integral_error <= 1e-4
    _, integral = independent_tracking(pend3, loop, result, points=128)
    assert integral <= SLACK * 1e-4
    # the max criterion at a tolerance of 1e-4 m needs more nodes than the integral at 1e-4 m^2
    by_max = band.solve(pend3, loop, q0, BandOptions(tolerance=1e-4))
    assert by_max.converged and by_max.node_count > result.node_count
    with pytest.raises(UnknownChoiceError, match="integral, max"):
        BandOptions(criterion="mean")


def test_faithful_variant_converges(pend3, band):
    loop = line([2.0, 0.1], [0.0, 0.5])
    q0 = sample_entry_configurations(pend3, loop.start, 1, np.random.default_rng(4)).configurations[
        0
    ]
    options = BandOptions.faithful()
    assert options.newton.max_step is None and not options.newton.joint_limits
    result = band.solve(pend3, loop, q0, options)
    assert result.converged
    worst, _ = independent_tracking(pend3, loop, result)
    assert worst <= SLACK * 1e-3


# --- options ------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "bad",
    [
        {"tolerance": 0.0},
        {"tolerance": -1e-3},
        {"tolerance": float("nan")},
        {"entry_tolerance": float("nan")},
        {"min_segment": 0.0},
        {"max_nodes": 2},
        {"max_nodes": float("nan")},
        {"points_per_segment": 1},
        {"resolution": 1},
    ],
)
def test_band_options_reject_bad_values(bad):
    with pytest.raises(InvalidOptionError, match=next(iter(bad))) as info:
        BandOptions(**bad)
    assert isinstance(info.value, RikError)


def test_band_options_are_frozen_hashable_values():
    a, b = (
        BandOptions(tolerance=1e-4, criterion="integral"),
        BandOptions(tolerance=1e-4, criterion=Criterion.INTEGRAL),
    )
    assert a == b and hash(a) == hash(b) and len({a, b, BandOptions()}) == 2
    with pytest.raises(FrozenInstanceError):
        a.tolerance = 1.0  # type: ignore[misc]
    assert BandOptions().without_limits() == BandOptions(newton=NewtonOptions(joint_limits=False))
    record = json.loads(json.dumps(a.to_dict(), allow_nan=False))
    assert record["criterion"] == "integral" and record["newton"]["joint_limits"] is True
    assert BandOptions(**{**record, "newton": NewtonOptions(**record["newton"])}) == a
