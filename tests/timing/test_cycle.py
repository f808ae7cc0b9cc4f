"""Cycle times of candidates: every converged loop timed, the ranking, and what fails."""

import numpy as np
import pytest

import rik_pin as rk
from rik_pin.timing import CycleMode, TimingOptions, time_candidates


@pytest.mark.parametrize("mode", list(CycleMode))
def test_every_converged_panda_entry_is_timed(panda, mode):
    """Sampled panda entries, including ones whose largest seam speed sits at the edge where
    toppra's forward pass fails (it is retried slightly slower)."""
    loop = rk.tool_loop(panda, "rectangle", rk.start_posture(panda), width=0.1, height=0.1)
    entries = rk.sample_entry_configurations(panda, loop.start, 20, np.random.default_rng(0))
    loops = rk.solve_all(panda, loop, entries.configurations)
    times = time_candidates(panda, loop, loops, TimingOptions(mode=mode))
    converged = np.array([c.converged for c in loops])
    assert converged.sum() >= 15
    assert times.messages == ("",) * len(loops)
    assert np.all(np.isfinite(times.durations[converged]))
    assert np.all(np.isnan(times.durations[~converged]))


def test_ranking_fastest_and_slowest(pend5, pend5_candidates):
    loop, loops = pend5_candidates
    times = time_candidates(pend5, loop, loops)
    durations = times.durations
    order = times.ranking()
    assert [durations[i] for i in order] == sorted(durations[np.isfinite(durations)])
    assert times.fastest == order[0] and times.slowest == order[-1]
    assert durations[times.fastest] < durations[times.slowest]
    assert times.limits == rk.TimingLimits.for_arm(pend5)


def test_unconverged_loops_get_no_time(pend5, pend5_candidates):
    loop, loops = pend5_candidates
    capped = rk.solve(pend5, loop, loops[0].q0, rk.BandOptions(max_nodes=4))
    assert not capped.converged
    times = time_candidates(pend5, loop, [capped, loops[0]])
    assert times.loops[0] is None and times.messages[0] == ""
    assert np.isnan(times.durations[0]) and np.isfinite(times.durations[1])
    assert times.fastest == times.slowest == 1


def test_a_candidate_that_cannot_be_timed_keeps_its_reason(pend5, pend5_candidates):
    """A band whose spline cannot be refined (Newton with one iteration) is reported, the
    others are still timed."""
    loop, loops = pend5_candidates
    hopeless = rk.BandOptions(newton=rk.NewtonOptions(max_iterations=1, tolerance=1e-14))
    times = time_candidates(pend5, loop, loops[:2], band=hopeless)
    assert all("Newton did not reach" in m for m in times.messages)
    assert times.fastest is None and times.ranking() == []


def test_timed_loops_compare_by_value(pend5_case):
    a = rk.time_loop(*pend5_case)
    b = rk.time_loop(*pend5_case)
    assert a == b and hash(a) == hash(b)  # wall-clock seconds are not compared
    assert a.sample(50.0) == b.sample(50.0)
