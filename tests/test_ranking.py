"""The one ranking rule (rik_pin._ranking) against a brute-force oracle: Python's sort on
(not eligible, tier, value, index) with tier 0 finite, 1 +-inf, 2 NaN (the documented
"finite, then +-inf, then NaN"), on random keys with ties, NaN and infinities."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rik_pin._ranking import rank_order, ranked

#: Few distinct values, so ties are common; NaN and both infinities included.
VALUES = st.sampled_from([-math.inf, -1.5, 0.0, -0.0, 0.25, 0.25, 3.0, math.inf, math.nan])


def oracle(key: list[float], eligible: list[bool]) -> list[int]:
    """Eligible first; among them finite by value, then -inf, +inf, then NaN; ties by index."""

    def sort_key(i: int) -> tuple:
        value = key[i]
        tier = 2 if math.isnan(value) else 0 if math.isfinite(value) else 1
        return (not eligible[i], tier, 0.0 if tier == 2 else value, i)

    return sorted(range(len(key)), key=sort_key)


@st.composite
def keyed(draw) -> tuple[list[float], list[bool]]:
    n = draw(st.integers(0, 40))
    key = draw(st.lists(st.one_of(VALUES, st.floats(-10, 10)), min_size=n, max_size=n))
    eligible = draw(st.lists(st.booleans(), min_size=n, max_size=n))
    return key, eligible


@settings(max_examples=300, deadline=None)
@given(keyed())
def test_rank_order_is_the_brute_force_order(data):
    key, eligible = data
    order = rank_order(np.array(key, float), np.array(eligible, bool))
    assert order.dtype == np.int64
    assert order.tolist() == oracle(key, eligible)


@settings(max_examples=200, deadline=None)
@given(keyed())
def test_default_eligibility_is_everyone(data):
    key, _ = data
    assert rank_order(np.array(key, float)).tolist() == oracle(key, [True] * len(key))


@settings(max_examples=300, deadline=None)
@given(keyed())
def test_ranked_is_the_eligible_finite_prefix(data):
    key, eligible = data
    full = oracle(key, eligible)
    expected = [i for i in full if eligible[i] and math.isfinite(key[i])]
    got = ranked(np.array(key, float), np.array(eligible, bool)).tolist()
    assert got == expected
    assert got == full[: len(got)]  # a prefix of the full order
    # without eligibility: every finite key, in order
    got_all = ranked(np.array(key, float)).tolist()
    assert got_all == [i for i in oracle(key, [True] * len(key)) if math.isfinite(key[i])]


def test_signed_zero_ties_keep_index_order():
    assert rank_order(np.array([0.0, -0.0, 0.0])).tolist() == [0, 1, 2]


def test_inf_before_nan_and_ineligible_last():
    key = np.array([np.nan, np.inf, 1.0, -np.inf, 0.0])
    eligible = np.array([True, True, True, True, False])
    # -inf is no best value: the finite keys come first, so ranked() is a prefix
    assert rank_order(key, eligible).tolist() == [2, 3, 1, 0, 4]
    assert ranked(key, eligible).tolist() == [2]


def test_the_input_is_not_modified():
    key = np.array([3.0, np.nan, 1.0])
    eligible = np.array([True, False, True])
    rank_order(key, eligible)
    ranked(key, eligible)
    assert np.isnan(key[1]) and key[0] == 3.0 and eligible.tolist() == [True, False, True]


@pytest.mark.parametrize(
    ("key", "eligible"),
    [(np.zeros(3), np.ones(2, bool)), (np.zeros((2, 2)), np.ones((2, 2), bool))],
)
def test_mismatched_or_2d_shapes_are_refused(key, eligible):
    with pytest.raises(ValueError, match="1-D"):
        rank_order(key, eligible)


def test_empty():
    assert rank_order(np.zeros(0)).tolist() == []
    assert ranked(np.zeros(0), np.zeros(0, bool)).tolist() == []
