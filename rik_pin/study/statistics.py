"""Statistics of the study: correlations of L with the scores, regrets, Table 1 rows.

Correlations are Pearson's and Spearman's, computed directly with scipy's formulas (the
tests compare them with ``scipy.stats``, which takes about 1 s to import).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from .._ranking import rank_order
from ..scores import Score, Variant
from .runner import UnitResult


@dataclass(frozen=True)
class Correlation:
    """Pearson and Spearman coefficients between L and one score over the converged loops."""

    task: int
    R: float
    score: str
    variant: str
    pearson: float
    spearman: float
    count: int

    def as_dict(self) -> dict[str, Any]:
        """The fields, JSON-ready."""
        return asdict(self)


def correlations(unit: UnitResult) -> list[Correlation]:
    """Correlation of L with every score and variant for one unit."""
    rows = []
    for variant in Variant:
        table = unit.scores(variant)
        for score in Score:
            values = table[:, score.column]
            mask = unit.converged & np.isfinite(values) & np.isfinite(unit.length_deg)
            pearson, spearman = _coefficients(unit.length_deg[mask], values[mask])
            rows.append(
                Correlation(
                    unit.task,
                    unit.R,
                    score.value,
                    variant.value,
                    pearson,
                    spearman,
                    int(mask.sum()),
                )  # fmt: skip
            )
    return rows


@dataclass(frozen=True)
class Regret:
    """Outcome of "score every candidate, solve the best k" for one unit.

    ``regret`` = L(shortest of the k solved) / L(shortest of all); ``time_ratio`` = time of
    scoring and solving the k over the time of solving every candidate.
    """

    task: int
    R: float
    score: str
    variant: str
    k: int
    regret: float
    time_ratio: float

    def as_dict(self) -> dict[str, Any]:
        """The fields, JSON-ready."""
        return asdict(self)


def regrets(unit: UnitResult, top_k: Sequence[int] = (1, 5)) -> list[Regret]:
    """Regret and time ratio of every score, variant and k for one unit.

    When collisions were checked, the k best-scored are chosen among the candidates the
    check did not set aside, and the shortest loop is the shortest collision-free one.
    """
    rows = []
    eligible = ~unit.collided
    finite_lengths = np.where(unit.converged, unit.length_deg, np.inf)
    best = float(np.min(finite_lengths))
    solve_all = float(np.sum(unit.solve_seconds))
    for variant in Variant:
        table = unit.scores(variant)
        scoring = unit.timings.total(variant)
        for score in Score:
            column = table[:, score.column]
            order = rank_order(np.where(np.isfinite(column), column, np.nan), eligible)
            for k in top_k:
                chosen = order[:k]
                length = float(np.min(finite_lengths[chosen]))
                seconds = scoring + float(np.sum(unit.solve_seconds[chosen]))
                rows.append(
                    Regret(
                        unit.task,
                        unit.R,
                        score.value,
                        variant.value,
                        k,
                        length / best,
                        seconds / solve_all,
                    )  # fmt: skip
                )
    return rows


#: The ``against`` of a :class:`TimeCorrelation` with the Q-loop length.
LENGTH = "length"


@dataclass(frozen=True)
class TimeCorrelation:
    """Pearson and Spearman coefficients between the cycle time T and a score or L.

    ``against`` is a score's name (with ``variant``) or :data:`LENGTH` (variant ``""``).
    """

    task: int
    R: float
    against: str
    variant: str
    pearson: float
    spearman: float
    count: int

    def as_dict(self) -> dict[str, Any]:
        """The fields, JSON-ready."""
        return asdict(self)


def _coefficients(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    if len(a) >= 3 and np.ptp(a) > 0 and np.ptp(b) > 0:
        return pearson_spearman(a, b)
    return float("nan"), float("nan")


def time_correlations(unit: UnitResult) -> list[TimeCorrelation]:
    """Correlation of T with L and with every score and variant (empty if untimed)."""
    if unit.cycle_time is None:
        return []
    T = unit.cycle_time
    timed = unit.converged & np.isfinite(T)
    mask = timed & np.isfinite(unit.length_deg)
    rows = [
        TimeCorrelation(
            unit.task,
            unit.R,
            LENGTH,
            "",
            *_coefficients(T[mask], unit.length_deg[mask]),
            int(mask.sum()),
        )  # fmt: skip
    ]
    for variant in Variant:
        table = unit.scores(variant)
        for score in Score:
            values = table[:, score.column]
            mask = timed & np.isfinite(values)
            rows.append(
                TimeCorrelation(
                    unit.task,
                    unit.R,
                    score.value,
                    variant.value,
                    *_coefficients(T[mask], values[mask]),
                    int(mask.sum()),
                )  # fmt: skip
            )
    return rows


@dataclass(frozen=True)
class TimeRegret:
    """What choosing the entry by a score (or by L) costs in cycle time, for one unit.

    ``seconds`` = T(fastest of the k chosen) - T(fastest of all) [s]; ``ratio`` = the same
    as a quotient. ``chooser`` is a score's name (with ``variant``) or :data:`LENGTH`
    (the k shortest loops, after solving every one).
    """

    task: int
    R: float
    chooser: str
    variant: str
    k: int
    seconds: float
    ratio: float

    def as_dict(self) -> dict[str, Any]:
        """The fields, JSON-ready."""
        return asdict(self)


def time_regrets(unit: UnitResult, top_k: Sequence[int] = (1, 5)) -> list[TimeRegret]:
    """Cycle-time regret of every score, variant and k, and of choosing by L (empty if untimed)."""
    if unit.cycle_time is None:
        return []
    T = np.where(unit.converged & np.isfinite(unit.cycle_time), unit.cycle_time, np.inf)
    best = float(np.min(T))
    if not np.isfinite(best):
        return []
    choosers: list[tuple[str, str, np.ndarray]] = [
        (LENGTH, "", np.where(unit.converged, unit.length_deg, np.inf))
    ]
    for variant in Variant:
        table = unit.scores(variant)
        for score in Score:
            column = table[:, score.column]
            choosers.append(
                (score.value, variant.value, np.where(np.isfinite(column), column, np.nan))
            )
    rows = []
    for name, variant_name, values in choosers:
        order = rank_order(values)
        for k in top_k:
            chosen = float(np.min(T[order[:k]]))
            rows.append(
                TimeRegret(unit.task, unit.R, name, variant_name, k, chosen - best, chosen / best)
            )
    return rows


@dataclass(frozen=True)
class Table1Row:
    """One row of Table 1: R [m], entries, min / max / mean / std of L [deg], converged."""

    R: float
    entries: int
    min: float
    max: float
    mean: float
    std: float
    converged: int

    def as_dict(self) -> dict[str, Any]:
        """The fields, JSON-ready."""
        return asdict(self)


def table1_row(unit: UnitResult) -> Table1Row:
    """Statistics of L over the converged loops of a Table 1 unit."""
    L = unit.length_deg[unit.converged]
    return Table1Row(
        unit.R,
        len(unit.length_deg),
        float(L.min()),
        float(L.max()),
        float(L.mean()),
        float(L.std(ddof=1)),
        int(unit.converged.sum()),
    )


def pearson_spearman(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Pearson's r and Spearman's rho of two samples (neither constant).

    r = sum(dx dy) / (||dx|| ||dy||) with dx, dy the deviations from the means (scipy's
    pearsonr formula, clipped to [-1, 1]); rho is r of the ranks, ties ranked by their
    average (:func:`average_ranks`), as scipy's spearmanr. Computed directly: scipy's
    functions cost about 1 ms of checks per call, and a study makes thousands.
    """

    def pearson(a: np.ndarray, b: np.ndarray) -> float:
        da, db = a - a.mean(), b - b.mean()
        r = float(np.dot(da / np.linalg.norm(da), db / np.linalg.norm(db)))
        return max(-1.0, min(1.0, r))

    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    return pearson(x, y), pearson(average_ranks(x), average_ranks(y))


def average_ranks(values: np.ndarray) -> np.ndarray:
    """Ranks 1..n of finite values, tied values sharing their average rank.

    As ``scipy.stats.rankdata(values, method="average")``: sort stably, number the runs of
    equal values, and give each run the mean of the ranks it spans.
    """
    values = np.asarray(values, dtype=float).ravel()
    order = np.argsort(values, kind="mergesort")
    ordered = values[order]
    starts = np.r_[True, ordered[1:] != ordered[:-1]]
    run = np.cumsum(starts) - 1  # which run of equal values each sorted value is in
    bounds = np.r_[np.flatnonzero(starts), len(values)]  # first index of each run, then n
    ranks = np.empty(len(values))
    ranks[order] = 0.5 * (bounds[run] + bounds[run + 1] + 1)
    return ranks
