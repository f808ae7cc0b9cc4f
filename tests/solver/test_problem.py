"""A Problem is checked before any loop is solved: loop dimension, reach, the entry."""

import numpy as np
import pinocchio as pin
import pytest

import rik_pin.solver.band as band_module
import rik_pin.solver.problem as problem_module
import rik_pin.solver.sweep as sweep_module
from rik_pin.errors import (
    DimensionError,
    OffLoopConfigurationError,
    RikError,
    UnreachableTargetError,
)
from rik_pin.loops import circle, line
from rik_pin.solver import BandOptions, Problem, check_entry, check_reach, solve, solve_all


@pytest.fixture()
def no_solving(monkeypatch):
    """Fail the test if Newton or the band runs at all."""

    def forbidden(*args, **kwargs):
        raise AssertionError("Newton or the band ran before the problem was checked")

    monkeypatch.setattr(band_module, "solve_native", forbidden)
    monkeypatch.setattr(sweep_module, "solve_native", forbidden)
    monkeypatch.setattr(problem_module, "newton_solve", forbidden)


def test_a_3d_loop_on_a_planar_arm_is_refused_before_solving(pend5, no_solving):
    loop = line([1.0, 0.0, 0.5], [0.1, 0.1, 0.1])
    with pytest.raises(DimensionError, match=r"3 coordinates.*'xy' \(m = 2\)"):
        Problem(pend5, loop)
    with pytest.raises(DimensionError):
        solve(pend5, loop, np.zeros(5))
    with pytest.raises(DimensionError):  # a sweep checks once and raises, no candidate recorded
        solve_all(pend5, loop, np.zeros((3, 5)))


def test_an_unreachable_loop_is_refused_before_solving(pend5, no_solving):
    loop = line([4.5, 0.0], [1.0, 0.0])  # x(s_max / 2) = (5.5, 0), reach 5
    with pytest.raises(UnreachableTargetError, match=r"leaves the workspace.*reach of 5 m"):
        Problem(pend5, loop)
    with pytest.raises(UnreachableTargetError):
        solve_all(pend5, loop, np.zeros((2, 5)))
    with pytest.raises(UnreachableTargetError):
        check_reach(pend5, circle([4.0, 0.0], 0.6, center=[4.6, 0.0]))  # far side 5.2 m out


def test_a_loop_inside_the_reach_passes(pend5, arm22):
    check_reach(pend5, line([4.0, 0.0], [0.0, 2.0]))  # |(4, 2)| < 5
    check_reach(arm22, line([1.0, 0.0, 0.5], [0.5, 0.5, 0.5]))


def test_a_nan_entry_is_rejected(pend5, no_solving):
    problem = Problem(pend5, line([3.5, 0.1], [0.0, 1.0]))
    with pytest.raises(OffLoopConfigurationError, match="non-finite") as info:
        problem.entry(np.array([0.1, np.nan, 0.0, 0.0, 0.0]))
    assert isinstance(info.value, RikError)


def test_an_entry_of_the_wrong_size_is_rejected(pend5):
    problem = Problem(pend5, line([3.5, 0.1], [0.0, 1.0]))
    with pytest.raises(DimensionError, match=r"\(3,\).*\(5,\)"):
        problem.entry(np.zeros(3))


def test_an_entry_off_the_loop_start_names_the_offset(pend5, no_solving):
    loop = line([3.5, 0.1], [0.0, 1.0])
    with pytest.raises(OffLoopConfigurationError, match=r"x\(0\) = \[3.5, 0.1\]"):
        check_entry(pend5, loop, np.zeros(5))  # the tip is at (5, 0)


def test_an_entry_slightly_off_is_polished_onto_the_start(pend5):
    q_exact = np.array([0.2, -0.3, 0.1, -0.4, 0.5])
    data = pend5.model.createData()
    pin.framesForwardKinematics(pend5.model, data, q_exact)
    tip = data.oMf[pend5.frame_id].translation[:2].copy()
    loop = line(tip, [0.0, 1.0])
    nudged = q_exact + 1e-5
    options = BandOptions()
    polished = check_entry(pend5, loop, nudged, options)
    pin.framesForwardKinematics(pend5.model, data, polished)
    assert np.linalg.norm(data.oMf[pend5.frame_id].translation[:2] - tip) < 1e-10
    assert np.linalg.norm(polished - nudged) < 1e-4
    # an entry already on the start comes back unchanged
    np.testing.assert_array_equal(check_entry(pend5, loop, q_exact), q_exact)
    # beyond entry_tolerance it is refused
    with pytest.raises(OffLoopConfigurationError, match="tolerance 1e-06"):
        check_entry(pend5, loop, q_exact + 1e-3, BandOptions(entry_tolerance=1e-6))
