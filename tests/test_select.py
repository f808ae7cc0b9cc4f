import numpy as np
import pytest

from rik_pin import UnknownScoreError, line, pendulum_grid, solve
from rik_pin.metrics import entry_scores
from rik_pin.select import optimize_entry, rank_candidates, select_and_solve


@pytest.fixture(scope="module")
def task(pend5):
    loop = line([3.5, 0.1], [0.0, 0.5])
    return pend5, loop, pendulum_grid(pend5, loop.start, 45.0)


def test_rank_orders_by_score(task):
    arm, loop, Q = task
    order, scores = rank_candidates(arm, loop, Q, "e4", "q0")
    assert np.all(np.diff(scores[order]) >= 0)
    np.testing.assert_allclose(scores, entry_scores(arm, loop, Q).column("e4", "q0"))


def test_select_solves_only_the_best_k(task):
    arm, loop, Q = task
    selection = select_and_solve(arm, loop, Q, "lhat", "0m", top_k=3)
    assert len(selection.loops) == 3
    np.testing.assert_array_equal(selection.solved, selection.order[:3])
    lengths = [r.length_rad for r in selection.loops]
    assert selection.best_loop.length_rad == min(lengths)
    # choosing by the 0+m predicted length lands close to the best of all candidates
    best = min(solve(arm, loop, q).length_rad for q in Q)
    assert selection.best_loop.length_rad <= 1.05 * best


def test_optimizer_stays_on_the_manifold_and_lowers_the_score(task):
    arm, loop, Q = task
    order, scores = rank_candidates(arm, loop, Q, "lhat", "q0")
    result = optimize_entry(arm, loop, Q[order[:2]], "lhat", "q0")
    assert result.success
    assert np.linalg.norm(arm.fk(result.q0) - loop.start) < 1e-9
    assert arm.within_limits(result.q0)
    assert result.score <= scores[order[0]] + 1e-12


def test_unknown_score_lists_choices(task):
    arm, loop, Q = task
    with pytest.raises(UnknownScoreError, match="e1, e2, e3, e4, lhat"):
        rank_candidates(arm, loop, Q, "manipulability")
