"""A job result's order and its shortest, longest, fastest and slowest candidates.

One rule (:func:`rik_pin._ranking.rank_order`: converged first, then by the key, stable,
NaN last) computed once per result, when it is made.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from .._ranking import ranked
from .spec import RankBy

if TYPE_CHECKING:
    from .result import JobResult


def rank_result(result: JobResult) -> JobResult:
    """``result`` with :attr:`~JobResult.order` and the four marks set from its candidates.

    By L (``rank_by`` length): the converged loops, shortest first. By T: the timed loops,
    fastest first, then the converged loops with no cycle, shortest first. ``shortest`` and
    ``fastest`` are the first of their stable order, ``longest`` and ``slowest`` the last, so
    among tied values the first is the lowest candidate index and the last the highest.
    """
    loops = result.candidates
    converged = np.array([c.converged for c in loops], bool)
    lengths = np.array([c.length_rad for c in loops], float)
    times = np.asarray(result.cycle_times, float)
    if len(times) != len(loops):
        times = np.full(len(loops), np.nan)
    by_length = ranked(lengths, converged)
    by_time = ranked(times, converged)
    if result.job.rank_by is RankBy.TIME:
        untimed = by_length[~np.isfinite(times[by_length])]
        order = np.concatenate([by_time, untimed])
    else:
        order = by_length

    def end(indices: np.ndarray, last: bool) -> int | None:
        return None if len(indices) == 0 else int(indices[-1 if last else 0])

    return replace(
        result,
        order=order.astype(np.int64),
        shortest=end(by_length, False),
        longest=end(by_length, True),
        fastest=end(by_time, False),
        slowest=end(by_time, True),
    )
