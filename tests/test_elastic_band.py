import json
from dataclasses import replace

import numpy as np
import pytest

from rik_pin import (
    BandOptions,
    DimensionError,
    OffLoopConfigurationError,
    QLoop,
    StopReason,
    UnknownChoiceError,
    circle,
    first_band_step,
    line,
    parallelogram,
    rectangle,
    sample_entry_configurations,
    solve,
    solve_all,
    tracking_error,
)

PAPER = BandOptions().without_limits()  # the paper's pendula: joint limits ignored

CASES = {
    "pend3-line": ("pend3", lambda: line([2.0, 0.1], [0.0, 0.5])),
    "pend3-rectangle": ("pend3", lambda: rectangle([1.7, 0.1], 0.3, 0.6)),
    "pend3-circle": ("pend3", lambda: circle([2.0, 0.1], 0.3)),
    "pend5-line": ("pend5", lambda: line([2.5, 0.1], [0.0, 2.0])),
    "arm22-line": ("arm22", lambda: line([1.0, 0.0, 0.5], [0.5, 0.5, 0.5])),
    "arm22-parallelogram": (
        "arm22",
        lambda: parallelogram([1.0, 0.0, 0.5], [0.3, 0.3, 0.3], [0, 0.3, 0]),
    ),
}


@pytest.fixture(scope="module")
def solved(request):
    """Loops solved from 6 sampled entries of every case, shared by the tests of this module."""
    out = {}
    for case, (arm_name, make) in CASES.items():
        arm = request.getfixturevalue(arm_name)
        loop = make()
        entries = sample_entry_configurations(arm, loop.start, 6, np.random.default_rng(11))
        out[case] = (arm, loop, solve_all(arm, loop, entries.configurations, PAPER))
    return out


@pytest.mark.parametrize("case", sorted(CASES))
def test_converged_loops_are_closed_and_track(case, solved):
    arm, loop, loops = solved[case]
    options = PAPER
    converged = [result for result in loops if result.converged]
    assert len(converged) >= 5, [r.message for r in loops]
    for result in converged:
        # closed: first and last node are the same configuration at s = 0 and s = s_max
        np.testing.assert_array_equal(result.q[0], result.q[-1])
        assert result.s[0] == 0.0 and result.s[-1] == loop.s_max
        assert np.all(np.diff(result.s) > 0)
        # every node tracks its own target within the Newton tolerance
        node_errors = np.linalg.norm(arm.fk_batch(result.q) - loop.point(result.s), axis=1)
        assert node_errors.max() < options.newton.tolerance
        np.testing.assert_allclose(result.x, loop.point(result.s))
        # the band's linear interpolation tracks the loop on a fine grid, independently evaluated
        fine = tracking_error(arm, loop, result.s, result.q, points_per_segment=100)
        assert fine.max_error <= options.tolerance
        assert fine.integral_error <= options.tolerance * loop.s_max
        assert result.max_error <= options.tolerance
        # L is the sum of node distances
        steps = [
            np.linalg.norm(result.q[k + 1] - result.q[k]) for k in range(result.node_count - 1)
        ]
        assert result.length_rad == pytest.approx(sum(steps), rel=1e-12)
        assert result.length_deg == pytest.approx(np.degrees(sum(steps)))
        assert result.newton_iterations >= result.band_steps == result.node_count - 2


def test_q_m_is_the_first_band_step(solved):
    arm, loop, loops = solved["pend3-line"]
    for result in loops:
        np.testing.assert_allclose(
            first_band_step(arm, loop, result.q0, PAPER), result.q_m, atol=1e-12
        )
        np.testing.assert_allclose(arm.fk(result.q_m), [2.0, 0.6], atol=1e-9)
        assert result.q_m.tolist() in result.q.tolist()


def test_same_entries_give_identical_loops(pend5):
    loop = line([3.5, 0.1], [0.0, 1.0])
    a = sample_entry_configurations(pend5, loop.start, 4, np.random.default_rng(5)).configurations
    b = sample_entry_configurations(pend5, loop.start, 4, np.random.default_rng(5)).configurations
    for q_a, q_b in zip(a, b, strict=True):
        first, second = solve(pend5, loop, q_a), solve(pend5, loop, q_b)
        np.testing.assert_array_equal(first.q, second.q)
        assert first.length_rad == second.length_rad


def test_shorter_loop_for_the_stretched_first_joint(pend3):
    # the paper's Fig. 3: an entry where mainly q1 moves gives a short loop; q3 near 0
    # (last links stretched) forces all joints to move a lot
    loop = line([2.0, 0.1], [0.0, 0.2])
    entries = sample_entry_configurations(
        pend3, loop.start, 60, np.random.default_rng(2)
    ).configurations
    loops = [solve(pend3, loop, q) for q in entries]
    lengths = np.array([r.length_rad for r in loops])
    longest = entries[np.argmax(lengths)]
    assert abs(np.cos(longest[2])) > 0.9  # near-singular: the last joint almost straight or folded
    shortest = entries[np.argmin(lengths)]
    assert abs(np.sin(longest[2])) < abs(np.sin(shortest[2]))
    assert lengths.max() > 1.3 * lengths.min()


def test_entry_off_the_loop_start_is_an_error(pend5):
    loop = line([3.5, 0.1], [0.0, 1.0])
    with pytest.raises(OffLoopConfigurationError, match=r"x\(0\) = \[3.5, 0.1\]"):
        solve(pend5, loop, np.zeros(5))


def test_entry_slightly_off_is_polished(pend5):
    loop = line([3.5, 0.1], [0.0, 1.0])
    q0 = sample_entry_configurations(pend5, loop.start, 1, np.random.default_rng(1)).configurations[
        0
    ]
    result = solve(pend5, loop, q0 + 1e-5)
    assert result.converged
    assert np.linalg.norm(pend5.fk(result.q0) - loop.start) < 1e-10


def test_loop_of_wrong_dimension_is_an_error(pend5):
    with pytest.raises(DimensionError, match="m = 2"):
        solve(pend5, line([1.0, 0.0, 0.5], [0.1, 0.1, 0.1]), np.zeros(5))


def test_node_cap_is_a_result_not_an_exception(pend5):
    loop = line([2.5, 0.1], [0.0, 2.0])
    q0 = sample_entry_configurations(pend5, loop.start, 1, np.random.default_rng(1)).configurations[
        0
    ]
    result = solve(pend5, loop, q0, BandOptions(max_nodes=6))
    assert result.status is StopReason.NODE_CAP and not result.converged
    assert result.node_count == 6 and result.max_error > 1e-3
    assert "6 nodes" in result.message


def test_newton_failure_is_a_result(pend5):
    loop = line([2.5, 0.1], [0.0, 2.0])
    q0 = sample_entry_configurations(pend5, loop.start, 1, np.random.default_rng(1)).configurations[
        0
    ]
    options = BandOptions()
    options = replace(options, newton=replace(options.newton, max_iterations=1))
    result = solve(pend5, loop, q0, options)
    assert result.status is StopReason.NEWTON_FAILED
    assert np.all(np.isnan(result.q_m))


def test_faithful_and_integral_variants_converge(pend3):
    loop = line([2.0, 0.1], [0.0, 0.5])
    q0 = sample_entry_configurations(pend3, loop.start, 1, np.random.default_rng(4)).configurations[
        0
    ]
    faithful = solve(pend3, loop, q0, BandOptions.faithful())
    assert faithful.converged and faithful.max_error <= 1e-3
    integral = solve(pend3, loop, q0, BandOptions(criterion="integral", tolerance=1e-4))
    assert integral.converged and integral.integral_error <= 1e-4
    with pytest.raises(UnknownChoiceError, match="integral, max"):
        BandOptions(criterion="mean")


def test_rejected_and_round_trip_through_json(pend3):
    loop = line([2.0, 0.1], [0.0, 0.5])
    q0 = sample_entry_configurations(pend3, loop.start, 1, np.random.default_rng(4)).configurations[
        0
    ]
    loops = solve_all(pend3, loop, np.array([q0, np.zeros(3)]))
    assert loops[0].converged
    assert loops[1].status is StopReason.REJECTED and "x(0)" in loops[1].message
    for result in loops:
        text = json.dumps(result.to_dict(), allow_nan=False)
        back = QLoop.from_dict(json.loads(text))
        np.testing.assert_array_equal(back.q, result.q)
        assert back.status is result.status


def test_joint_limits_are_kept_or_the_loop_says_why(pend5):
    loop = line([2.5, 0.1], [0.0, 2.0])
    entries = sample_entry_configurations(pend5, loop.start, 30, np.random.default_rng(0))
    loops = solve_all(pend5, loop, entries.configurations)  # default: limits [-pi, pi] kept
    statuses = {r.status for r in loops}
    assert statuses <= {StopReason.CONVERGED, StopReason.JOINT_LIMITS}
    assert StopReason.CONVERGED in statuses
    for result in loops:
        assert np.all(result.q >= pend5.lower) and np.all(result.q <= pend5.upper)
        if result.status is StopReason.JOINT_LIMITS:
            assert "inside the joint limits" in result.message and "joint" in result.message
    ignored = solve_all(pend5, loop, entries.configurations, PAPER)
    assert all(r.converged for r in ignored)


def test_a_bad_candidate_does_not_stop_the_sweep(pend3):
    loop = line([2.0, 0.1], [0.0, 0.5])
    q0 = sample_entry_configurations(pend3, loop.start, 1, np.random.default_rng(4)).configurations[
        0
    ]
    loops = solve_all(pend3, loop, [q0, np.zeros(5), q0])  # the middle one has the wrong size
    assert loops[0].converged and loops[2].converged
    assert loops[1].status is StopReason.REJECTED and "(3,)" in loops[1].message
