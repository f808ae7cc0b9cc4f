"""The order of a job's candidates and its shortest, longest, fastest and slowest candidates.

One rule (:func:`rik_pin._ranking.rank_order`: converged first, then by the key, stable,
NaN last), computed once per result, when it is made (:func:`~rik_pin.job.rank_result`
sets it on a :class:`~rik_pin.job.JobResult`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .._ranking import ranked
from .._values import ArrayValue
from ..solver import QLoop
from .spec import RankBy


@dataclass(frozen=True, eq=False)
class CandidateOrder(ArrayValue):
    """The ranked candidates and the four marks (None where no candidate qualifies).

    Attributes:
        order: the converged candidates, ranked (int64).
        shortest, longest: candidates with the shortest and longest converged loop.
        fastest, slowest: candidates with the shortest and longest cycle time.
    """

    order: np.ndarray
    shortest: int | None
    longest: int | None
    fastest: int | None
    slowest: int | None


def order_candidates(
    candidates: Sequence[QLoop], cycle_times: np.ndarray, rank_by: RankBy
) -> CandidateOrder:
    """The order of ``candidates`` by ``rank_by``, and their marks.

    By L (``rank_by`` length): the converged loops, shortest first. By T: the timed loops,
    fastest first, then the converged loops with no cycle, shortest first. Cycle times of
    another length than the candidates count as none. ``shortest`` and ``fastest`` are the
    first of their stable order, ``longest`` and ``slowest`` the last, so among tied values
    the first is the lowest candidate index and the last the highest.
    """
    converged = np.array([c.converged for c in candidates], bool)
    lengths = np.array([c.length_rad for c in candidates], float)
    times = np.asarray(cycle_times, float)
    if len(times) != len(candidates):
        times = np.full(len(candidates), np.nan)
    by_length = ranked(lengths, converged)
    by_time = ranked(times, converged)
    if rank_by is RankBy.TIME:
        untimed = by_length[~np.isfinite(times[by_length])]
        order = np.concatenate([by_time, untimed])
    else:
        order = by_length

    def end(indices: np.ndarray, last: bool) -> int | None:
        return None if len(indices) == 0 else int(indices[-1 if last else 0])

    return CandidateOrder(
        order=order.astype(np.int64),
        shortest=end(by_length, False),
        longest=end(by_length, True),
        fastest=end(by_time, False),
        slowest=end(by_time, True),
    )


__all__ = ["CandidateOrder", "order_candidates"]
