"""Correlations of L with the scores, regrets of "solve the best k", Table 1 rows, claims."""

import math

import numpy as np
import pytest
from scipy import stats

from rik_pin.scores import Score, Variant
from rik_pin.study import check_claims, correlations, regret_summary, regrets, table1_row


def test_e4_correlates_positively_for_a_short_line(unit_task1):
    # the paper's central finding, on a coarse grid: for R = 0.1, PCC(L, e4) is near +1
    by = {(c.score, c.variant): c for c in correlations(unit_task1)}
    assert by[("e4", "q0")].pearson > 0.9
    assert by[("e4", "0m")].pearson > 0.9
    assert by[("lhat", "0m")].spearman > 0.9
    assert by[("e4", "q0")].count == len(unit_task1.q0)


def test_e4_tracks_l_on_a_real_arm_too(unit_ur5):
    by = {(c.score, c.variant): c for c in correlations(unit_ur5)}
    assert by[("e4", "0m")].pearson > 0.8
    assert all(r.regret >= 1.0 for r in regrets(unit_ur5))


def test_correlations_are_scipys_over_the_converged_loops(make_unit):
    lengths = [10.0, 20.0, np.nan, 30.0, 45.0, 50.0]
    rng = np.random.default_rng(0)
    scores = rng.uniform(1, 2, size=(6, 5))
    scores[0, Score.E3.column] = np.nan  # a NaN score drops that candidate for that score only
    unit = make_unit(lengths, scores)
    rows = {(c.score, c.variant): c for c in correlations(unit)}
    assert set(rows) == {(s.value, v.value) for s in Score for v in Variant}
    keep = np.array([True, True, False, True, True, True])
    L = np.array(lengths)[keep]
    e1 = scores[keep, Score.E1.column]
    assert rows[("e1", "q0")].count == 5
    assert rows[("e1", "q0")].pearson == pytest.approx(stats.pearsonr(L, e1).statistic)
    assert rows[("e1", "band")].spearman == pytest.approx(stats.spearmanr(L, e1).statistic)
    keep[0] = False
    e3 = scores[keep, Score.E3.column]
    assert rows[("e3", "0m")].count == 4
    assert rows[("e3", "0m")].pearson == pytest.approx(
        stats.pearsonr(np.array(lengths)[keep], e3).statistic
    )


@pytest.mark.parametrize("n", [5, 17, 2000])
def test_direct_pearson_and_spearman_are_scipys_with_ties(n):
    from rik_pin.study.statistics import pearson_spearman

    rng = np.random.default_rng(n)
    x = rng.normal(size=n)
    y = 0.3 * x + rng.normal(size=n)
    y[: n // 3] = np.round(y[: n // 3], 1)  # ties, ranked by their average
    x[-(n // 4) :] = x[0]
    r, rho = pearson_spearman(x, y)
    assert r == pytest.approx(stats.pearsonr(x, y).statistic, rel=1e-12, abs=1e-15)
    assert rho == pytest.approx(stats.spearmanr(x, y).statistic, rel=1e-12, abs=1e-15)
    assert pearson_spearman(x, 2 * x + 1) == pytest.approx((1.0, 1.0))


def test_too_few_or_constant_values_give_nan_not_an_error(make_unit):
    few = correlations(make_unit([10.0, 20.0, np.nan, np.nan]))
    assert all(math.isnan(c.pearson) and math.isnan(c.spearman) and c.count == 2 for c in few)
    constant = correlations(make_unit([10.0, 20.0, 30.0], np.ones((3, 5))))
    assert all(math.isnan(c.pearson) and c.count == 3 for c in constant)


def test_regret_is_at_least_one_and_exact_for_full_k(unit_task1):
    n = len(unit_task1.q0)
    rows = regrets(unit_task1, top_k=(1, n))
    assert len(rows) == 3 * len(Score) * 2
    assert all(r.regret >= 1.0 for r in rows)
    full = [r for r in rows if r.k == n]
    assert all(r.regret == 1.0 for r in full)
    assert all(r.time_ratio > 0 for r in rows)


def test_regret_and_time_ratio_by_hand(make_unit):
    lengths = [30.0, 10.0, 20.0, np.nan]
    scores = np.tile(np.array([[1.0], [3.0], [2.0], [0.5]]), (1, 5))  # the NaN loop scores best
    unit = make_unit(lengths, scores, solve_seconds=[1.0, 2.0, 3.0, 4.0])
    rows = {(r.variant, r.score, r.k): r for r in regrets(unit, top_k=(1, 2, 4))}
    # k = 1 picks the unconverged loop (infinite L); k = 2 adds candidate 0 (L = 30)
    assert rows[("q0", "e4", 1)].regret == math.inf
    assert rows[("q0", "e4", 2)].regret == pytest.approx(30.0 / 10.0)
    assert rows[("q0", "e4", 4)].regret == 1.0
    # time: scoring (q0: 0.01 s) + solving the chosen, over solving every candidate (10 s)
    assert rows[("q0", "e4", 2)].time_ratio == pytest.approx((0.01 + 4.0 + 1.0) / 10.0)
    band = unit.timings.total("band")
    assert rows[("band", "e4", 1)].time_ratio == pytest.approx((band + 4.0) / 10.0)


def test_regret_is_taken_among_collision_free_candidates(make_unit):
    """A colliding loop is neither the best nor choosable; an unconverged one still is."""
    lengths = [30.0, np.nan, 10.0, 20.0, np.nan]
    scores = np.tile(np.array([[1.0], [0.5], [2.0], [3.0], [0.7]]), (1, 5))
    status = ("converged", "collision: pre-check: a and b collide at q0", "converged",
              "converged", "node_cap")  # fmt: skip
    unit = make_unit(lengths, scores, status=status)
    assert unit.collided.tolist() == [False, True, False, False, False]
    rows = {(r.variant, r.score, r.k): r for r in regrets(unit, top_k=(1, 2, 3))}
    # by score: 1 (colliding, skipped), 4 (node cap, L = inf), 0 (L = 30), 2 (L = 10)
    assert rows[("q0", "e4", 1)].regret == math.inf
    assert rows[("q0", "e4", 2)].regret == pytest.approx(30.0 / 10.0)
    assert rows[("q0", "e4", 3)].regret == 1.0
    free = make_unit(lengths, scores, status=("converged", "node_cap", *status[2:]))
    assert {r.regret for r in regrets(free, (3,)) if r.score == "e4"} == {3.0}  # 1, 4, 0


def test_table1_row_uses_the_converged_loops(make_unit):
    row = table1_row(make_unit([50.0, np.nan, 70.0, 90.0], task=0, R=3.0))
    assert (row.R, row.entries, row.converged) == (3.0, 4, 3)
    assert (row.min, row.max, row.mean) == (50.0, 90.0, 70.0)
    assert row.std == pytest.approx(20.0)  # sample standard deviation (ddof = 1)
    assert row.as_dict()["entries"] == 4


def test_table1_on_a_coarse_grid(unit_table1):
    row = table1_row(unit_table1)
    assert row.entries == len(unit_table1.q0) and row.converged == row.entries
    assert 0 < row.min <= row.mean <= row.max


def test_regret_summary_takes_the_worst_case_per_rule(make_unit):
    a = make_unit([10.0, 20.0, 30.0], np.tile([[2.0], [1.0], [3.0]], (1, 5)), task=1, R=0.1)
    b = make_unit([10.0, 20.0, 30.0], np.tile([[1.0], [2.0], [3.0]], (1, 5)), task=3, R=0.5)
    rows = regrets(a, (1,)) + regrets(b, (1,))
    summary = regret_summary(rows)
    assert len(summary) == 3 * len(Score)
    rule = next(r for r in summary if (r["score"], r["variant"], r["k"]) == ("e4", "q0", 1))
    assert rule["per_task"][1]["max_regret"] == pytest.approx(2.0)
    assert rule["per_task"][3]["max_regret"] == pytest.approx(1.0)
    assert rule["max_regret"] == pytest.approx(2.0)
    assert regret_summary([]) == []


def test_claims_of_the_coarse_task1_unit(unit_task1):
    claims = check_claims(correlations(unit_task1))
    assert {c["task"] for c in claims} == {1}
    strong = next(c for c in claims if c["claim"].startswith("e4 correlates strongly"))
    assert strong["supported"] is True
    assert strong["numbers"]["median PCC e4 q0"] > 0.9
    assert all(isinstance(c["supported"], bool) for c in claims)
    assert check_claims([]) == []


@pytest.mark.parametrize("n", [1, 2, 9, 500])
def test_average_ranks_are_scipys_rankdata(n):
    from rik_pin.study.statistics import average_ranks

    rng = np.random.default_rng(n)
    values = np.round(rng.normal(size=n), 1)  # many ties
    np.testing.assert_array_equal(average_ranks(values), stats.rankdata(values))
    np.testing.assert_array_equal(average_ranks(np.full(n, 3.0)), stats.rankdata(np.full(n, 3.0)))
