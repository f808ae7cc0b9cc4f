"""Sweeps over entry configurations: order kept, a bad candidate recorded, not raised."""

import time

import numpy as np
import pytest

import rik_pin.solver.sweep as sweep_module
from rik_pin.errors import UnknownChoiceError
from rik_pin.loops import line
from rik_pin.solver import (
    BandOptions,
    Clock,
    Problem,
    StopReason,
    sample_entry_configurations,
    solve,
    solve_all,
    solve_each,
)


@pytest.fixture(scope="module")
def task(pend3):
    loop = line([2.0, 0.1], [0.0, 0.5])
    entries = sample_entry_configurations(pend3, loop.start, 3, np.random.default_rng(4))
    return pend3, loop, entries.configurations


def test_solve_all_is_solve_for_each_entry_in_order(task):
    arm, loop, entries = task
    loops = solve_all(arm, loop, entries[::-1])
    assert len(loops) == 3
    for q0, result in zip(entries[::-1], loops, strict=True):
        assert result == solve(arm, loop, q0)
        np.testing.assert_array_equal(result.q0, q0)


def test_bad_candidates_do_not_stop_the_sweep(task):
    arm, loop, entries = task
    q0 = entries[0]
    candidates = [q0, np.zeros(5), np.zeros(3), np.full(3, np.nan), q0]
    loops = solve_all(arm, loop, candidates)
    assert loops[0].converged and loops[4].converged and loops[0] == loops[4]
    wrong_size, off_loop, not_finite = loops[1], loops[2], loops[3]
    assert wrong_size.status is StopReason.REJECTED and "(5,)" in wrong_size.message
    assert off_loop.status is StopReason.REJECTED and "x(0)" in off_loop.message
    assert not_finite.status is StopReason.REJECTED and "non-finite" in not_finite.message
    for rejected in (wrong_size, off_loop, not_finite):
        assert np.isnan(rejected.length_rad) and rejected.band_steps == 0


def test_an_exception_from_the_kinematics_is_recorded(task, monkeypatch):
    """A chunk whose native call raises is solved again one entry at a time: only the entry
    that raises is rejected, with the reason."""
    arm, loop, entries = task
    real = sweep_module.solve_native

    def exploding(arm, loop, Q, *args, **kwargs):
        if any(np.array_equal(q, entries[1]) for q in np.atleast_2d(Q)):
            raise RuntimeError("pinocchio: something went wrong")
        return real(arm, loop, Q, *args, **kwargs)

    monkeypatch.setattr(sweep_module, "solve_native", exploding)
    problem = Problem(arm, loop, BandOptions())
    out = list(solve_each(problem, entries))
    loops = [result for result, _ in out]
    assert [r.status for r in loops] == [
        StopReason.CONVERGED,
        StopReason.REJECTED,
        StopReason.CONVERGED,
    ]
    assert loops[1].message == "RuntimeError: pinocchio: something went wrong"
    assert out[1][1] == 0.0 and out[0][1] > 0 and out[2][1] > 0
    wrong_size = next(solve_each(problem, [np.zeros(5)]))[0]  # checked before the core
    assert wrong_size.status is StopReason.REJECTED and "(5,)" in wrong_size.message
    swept = solve_all(arm, loop, entries, threads=2)  # the sweep records it the same way
    assert [r.status for r in swept] == [r.status for r in loops]
    assert swept[1].message == loops[1].message


def test_solve_each_yields_loops_and_wall_times(task):
    arm, loop, entries = task
    problem = Problem(arm, loop, BandOptions())
    out = list(solve_each(problem, iter(entries)))
    assert len(out) == 3
    for (result, seconds), q0 in zip(out, entries, strict=True):
        assert result == solve(arm, loop, q0) and seconds > 0.0


def test_solve_each_measures_by_the_clock_asked_for(task):
    """Each loop's seconds come from the core: its thread's CPU time (``cpu``) or the
    elapsed time (``wall``); neither counts the Python around the call, and the CPU time
    of a loop is not more than its elapsed time."""
    arm, loop, entries = task
    problem = Problem(arm, loop, BandOptions())
    assert Clock.parse("cpu") is Clock.CPU and Clock.parse(Clock.WALL) is Clock.WALL
    with pytest.raises(UnknownChoiceError, match="cpu, wall"):
        Clock.parse("gpu")
    many = np.tile(entries, (30, 1))  # two chunks: 64 entries, then 26
    begin = time.perf_counter()
    wall = [seconds for _, seconds in solve_each(problem, many, "wall")]
    elapsed = time.perf_counter() - begin
    cpu = [seconds for _, seconds in solve_each(problem, many, Clock.CPU)]
    assert len(wall) == len(cpu) == len(many)
    assert all(s > 0 for s in wall + cpu)
    assert sum(wall) <= elapsed
    recorded = []
    sweep_module.solve_native(arm, loop, many, BandOptions(), 1, seconds=recorded)
    assert all(c <= w + 2e-3 for c, w in recorded)  # a thread's CPU time within its time
