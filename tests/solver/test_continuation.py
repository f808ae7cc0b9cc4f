"""Continuation: a band step whose Newton run fails is retried from the nearer node through
intermediate targets, on both the native core and the reference.

The zoo's default task stops only at joint limits that continuation cannot get past (see
tests/study/test_zoo.py); a Newton run cut short by its iteration budget is what it
recovers. With 8 Newton iterations, UR5's default square from seed-0 entries 0, 1 and 3
stops with ``newton_failed`` without continuation and converges with it.
"""

import numpy as np
import pytest

from rik_pin import reference, solver
from rik_pin.errors import InvalidOptionError
from rik_pin.job import default_loop
from rik_pin.kinematics import load_robot
from rik_pin.solver import BandOptions, NewtonOptions, StopReason, sample_entry_configurations

from .test_band import SLACK, independent_tracking, pin_length, residual

IMPLEMENTATIONS = {"native": solver, "reference": reference}
#: Newton's budget cut to 8 iterations: a few first band steps of UR5's square need more.
SHORT = BandOptions(newton=NewtonOptions(max_iterations=8))
RECOVERED_ENTRIES = [0, 1, 3]


@pytest.fixture(scope="module")
def ur5_square():
    arm = load_robot("ur5")
    loop = default_loop(arm)
    entries = sample_entry_configurations(arm, loop.start, 10, np.random.default_rng(0))
    return arm, loop, entries.configurations[RECOVERED_ENTRIES]


def test_defaults_and_faithful():
    assert BandOptions().continuation == 4 and BandOptions().continuation_max == 32
    assert BandOptions.faithful().continuation == 0  # the paper's band, the study unchanged
    assert BandOptions.faithful(continuation=2).continuation == 2
    assert BandOptions().without_limits().continuation == 4
    assert BandOptions().to_dict()["continuation"] == 4


@pytest.mark.parametrize(
    "overrides",
    [
        {"continuation": -1},
        {"continuation": 8, "continuation_max": 4},
        {"continuation": 2.5},
        {"continuation": True},
        {"continuation_max": -1},
    ],
)
def test_bad_continuation_options_are_refused(overrides):
    with pytest.raises(InvalidOptionError, match="continuation"):
        BandOptions(**overrides)


@pytest.mark.parametrize("name", sorted(IMPLEMENTATIONS))
def test_continuation_recovers_loops_that_fail_without_it(name, ur5_square):
    band = IMPLEMENTATIONS[name]
    arm, loop, entries = ur5_square
    off = band.solve_all(arm, loop, entries, BandOptions(newton=SHORT.newton, continuation=0))
    on = band.solve_all(arm, loop, entries, SHORT)
    assert [r.status for r in off] == [StopReason.NEWTON_FAILED] * len(entries)
    assert all(r.recovered_steps == 0 for r in off)
    assert [r.status for r in on] == [StopReason.CONVERGED] * len(entries), [r.message for r in on]
    data = arm.model.createData()
    for result in on:
        assert result.recovered_steps >= 1
        assert f"band steps recovered by continuation: {result.recovered_steps}" in result.message
        np.testing.assert_array_equal(result.q[0], result.q[-1])  # closed
        assert result.s[0] == 0.0 and result.s[-1] == loop.s_max
        node_errors = [
            np.linalg.norm(residual(arm, data, q, x))
            for q, x in zip(result.q, result.x, strict=True)
        ]
        assert max(node_errors) < SHORT.newton.tolerance
        worst, _ = independent_tracking(arm, loop, result)  # Pinocchio's FK between nodes
        assert result.max_error <= SHORT.tolerance and worst <= SLACK * SHORT.tolerance
        assert result.length_rad == pytest.approx(pin_length(arm, result.q), rel=1e-12)
        assert np.degrees(result.length_rad) < 360.0  # no jump across the self-motion


@pytest.mark.parametrize("name", sorted(IMPLEMENTATIONS))
def test_a_failed_continuation_says_so_and_keeps_the_first_failure(name, ur5_square):
    band = IMPLEMENTATIONS[name]
    arm, loop, entries = ur5_square
    tight = NewtonOptions(max_iterations=3)
    off = band.solve_all(arm, loop, entries, BandOptions(newton=tight, continuation=0))
    on = band.solve_all(arm, loop, entries, BandOptions(newton=tight))
    for a, b in zip(off, on, strict=True):
        if b.converged:
            continue
        assert b.status == a.status and b.message.startswith(a.message)
        assert "; continuation from s=" in b.message and "steps failed too" in b.message
        assert b.newton_iterations > a.newton_iterations  # the walks' runs are counted
        np.testing.assert_array_equal(b.s, a.s)


def test_continuation_off_is_the_band_without_it(ur5_square):
    """With continuation off, or where no Newton run fails, the loops are identical."""
    arm, loop, entries = ur5_square
    for band in IMPLEMENTATIONS.values():
        on = band.solve_all(arm, loop, entries, BandOptions())
        off = band.solve_all(arm, loop, entries, BandOptions(continuation=0))
        assert all(r.recovered_steps == 0 for r in on)
        assert on == off
