"""The one ranking rule of rik_pin: eligible first, then by the key, stable, NaN last.

Every ranked list (the solve table by L or T, the scores' order, the study's regret, the
shortest/longest and fastest/slowest marks) comes from :func:`rank_order`, so two lists of
the same values never disagree on ties or NaN.
"""

from __future__ import annotations

import numpy as np


def rank_order(key: np.ndarray, eligible: np.ndarray | None = None) -> np.ndarray:
    """Every index: the eligible by the key (finite, then +-inf, then NaN), then the rest.

    Ties keep their index order (a stable sort), so the same values always rank the same.

    Args:
        key: the value to sort by, lower first (N,); +-inf and NaN go last among the
            eligible (-inf, then +inf, then NaN), so the finite keys are a prefix.
        eligible: which indices rank at all (N,) bool; default all.

    Returns:
        The N indices (int64), best first.
    """
    key = np.asarray(key, dtype=float)
    eligible = np.ones(key.shape, bool) if eligible is None else np.asarray(eligible, bool)
    if key.shape != eligible.shape or key.ndim != 1:
        raise ValueError(f"key {key.shape} and eligible {eligible.shape} must be equal 1-D shapes")
    nan = np.isnan(key)
    filled = np.where(nan, np.inf, key)
    # finite (0), then +-inf (1, -inf before +inf), then NaN (2): -inf is not a best value
    tier = np.where(np.isfinite(key), 0, np.where(nan, 2, 1))
    # np.lexsort sorts by the last key first and is stable
    return np.lexsort((filled, tier, ~eligible)).astype(np.int64)


def ranked(key: np.ndarray, eligible: np.ndarray | None = None) -> np.ndarray:
    """Only the eligible indices with a finite key, best first (see :func:`rank_order`)."""
    key = np.asarray(key, dtype=float)
    order = rank_order(key, eligible)
    keep = np.isfinite(key) if eligible is None else np.isfinite(key) & np.asarray(eligible, bool)
    return order[: int(np.count_nonzero(keep))]
