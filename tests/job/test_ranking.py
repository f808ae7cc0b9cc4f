"""rank_result against direct computations on real results: the order by L or by T (untimed
converged loops after, by L), and the shortest, longest, fastest and slowest candidates."""

from dataclasses import replace

import numpy as np
import pytest

from rik_pin.job import RankBy, rank_result
from rik_pin.solver import StopReason


def by_time(result):
    return rank_result(replace(result, job=replace(result.job, rank_by=RankBy.TIME)))


def lengths(result) -> np.ndarray:
    return np.array([c.length_rad for c in result.candidates])


def expected_marks(result):
    """(shortest, longest, fastest, slowest) by plain min/max over converged candidates;
    ties go to the lower index for the min and to the higher index for the max."""
    converged = [i for i, c in enumerate(result.candidates) if c.converged]
    L = lengths(result)
    T = np.asarray(result.cycle_times, float)
    timed = [i for i in converged if np.isfinite(T[i])]

    def lowest(idx, v):
        return min(idx, key=lambda i: (v[i], i)) if idx else None

    def highest(idx, v):
        return max(idx, key=lambda i: (v[i], i)) if idx else None

    return lowest(converged, L), highest(converged, L), lowest(timed, T), highest(timed, T)


def check(result):
    marks = (result.shortest, result.longest, result.fastest, result.slowest)
    assert marks == expected_marks(result)
    converged = [i for i, c in enumerate(result.candidates) if c.converged]
    L, T = lengths(result), result.cycle_times
    if result.job.rank_by is RankBy.LENGTH:
        assert result.order.tolist() == sorted(converged, key=lambda i: (L[i], i))
    else:
        timed = sorted([i for i in converged if np.isfinite(T[i])], key=lambda i: (T[i], i))
        rest = sorted([i for i in converged if not np.isfinite(T[i])], key=lambda i: (L[i], i))
        assert result.order.tolist() == timed + rest
    assert result.order.dtype == np.int64


def test_plain_by_length(plain):
    check(plain)
    L = lengths(plain)
    assert L[plain.shortest] == L.min() and L[plain.longest] == L.max()
    T = plain.cycle_times
    assert T[plain.fastest] == T.min() and T[plain.slowest] == T.max()


def test_plain_by_time(plain):
    ranked = by_time(plain)
    check(ranked)
    assert ranked.order.tolist() == np.argsort(plain.cycle_times, kind="stable").tolist()
    # the marks do not depend on what the order sorts by
    assert (ranked.shortest, ranked.longest, ranked.fastest, ranked.slowest) == (
        plain.shortest, plain.longest, plain.fastest, plain.slowest
    )  # fmt: skip


def test_collision_result(collision):
    check(collision)
    check(by_time(collision))
    assert len(collision.order) == len(collision.converged) < len(collision.candidates)


def test_untimed_converged_loops_go_last_by_length(plain):
    T = plain.cycle_times.copy()
    untimed = sorted({plain.shortest, 5, 7})
    T[untimed] = np.nan
    result = by_time(replace(plain, cycle_times=T))
    check(result)
    L = lengths(plain)
    assert result.order[-len(untimed) :].tolist() == sorted(untimed, key=lambda i: L[i])
    assert result.order[0] != plain.shortest  # the shortest loop has no T here
    assert result.fastest is not None and np.isfinite(T[result.fastest])


def test_loops_that_did_not_converge_are_not_ranked(plain):
    candidates = list(plain.candidates)
    for i in (plain.shortest, plain.fastest, 0):
        candidates[i] = replace(candidates[i], status=StopReason.NODE_CAP)
    result = rank_result(replace(plain, candidates=tuple(candidates)))
    check(result)
    check(by_time(replace(plain, candidates=tuple(candidates))))
    assert {plain.shortest, plain.fastest, 0}.isdisjoint(result.order.tolist())
    assert result.shortest != plain.shortest and result.fastest != plain.fastest


def test_ties_are_stable(plain):
    candidates = [replace(c, length_rad=1.0) for c in plain.candidates]
    T = np.full(len(candidates), 2.0)
    result = rank_result(replace(plain, candidates=tuple(candidates), cycle_times=T))
    assert result.order.tolist() == list(range(12))
    assert (result.shortest, result.longest) == (0, 11)
    assert (result.fastest, result.slowest) == (0, 11)
    assert by_time(result).order.tolist() == list(range(12))


def test_nothing_converged(plain):
    candidates = tuple(replace(c, status=StopReason.STALLED) for c in plain.candidates)
    result = by_time(replace(plain, candidates=candidates))
    assert result.order.tolist() == []
    assert (result.shortest, result.longest, result.fastest, result.slowest) == (None,) * 4
    with pytest.raises(Exception, match="no loop"):
        result.best()


def test_untimed_result_has_no_time_marks(untimed):
    check(untimed)
    assert untimed.fastest is None and untimed.slowest is None
    assert untimed.shortest is not None


def test_cycle_times_of_another_length_count_as_untimed(plain):
    result = by_time(replace(plain, cycle_times=np.zeros(0)))
    assert (
        result.fastest is None
        and result.order.tolist()
        == rank_result(replace(plain, cycle_times=np.zeros(0))).order.tolist()
    )
