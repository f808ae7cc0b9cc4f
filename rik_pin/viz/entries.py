"""Which Q-loops to play back, with their labels: the shortest and longest, or chosen ones."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .._ranking import ranked
from ..errors import InvalidOptionError, RikError
from ..solver import QLoop
from ..timing import CandidateTimes, TimedLoop


def _index_range(count: int) -> str:
    return f"0..{count - 1}" if count else "none (there are no candidates)"


class NoConvergedLoopError(RikError, ValueError):
    """No candidate converged, so there is no shortest or longest loop to play back."""

    def __init__(self, count: int):
        self.count = count
        super().__init__(
            f"no converged loop to play back among {count} candidates; choose candidates "
            f"by index instead (valid indices: {_index_range(count)})"
            if count
            else "no loop to play back: there are no candidates"
        )


class UnknownCandidateError(InvalidOptionError, IndexError):
    """A chosen candidate index is not in 0..count - 1."""

    def __init__(self, index: int, count: int):
        self.index = index
        self.count = count
        super().__init__(f"candidate {index} does not exist; valid indices: {_index_range(count)}")


def playback_entries(
    loops: Sequence[QLoop], indices: Sequence[int] | None = None
) -> list[tuple[str, QLoop]]:
    """Labelled entries: the shortest and longest converged loops, or the chosen indices.

    Args:
        loops: the candidates' Q-loops, in candidate order.
        indices: candidates to play back, in this order; ``None`` takes the shortest and
            (if it is another one) the longest converged loop.

    Returns:
        ``(label, loop)`` pairs, labelled e.g. ``"shortest: L = 21.3 deg"`` or
        ``"candidate 4: L = 35.0 deg"``.

    Raises:
        NoConvergedLoopError: ``indices`` is ``None`` and no loop converged.
        UnknownCandidateError: an index is outside 0..len(loops) - 1.
        InvalidOptionError: ``indices`` is empty.
    """
    if indices is None:
        lengths = np.array([r.length_rad for r in loops], float)
        order = ranked(lengths, np.array([r.converged for r in loops], bool))
        if len(order) == 0:
            raise NoConvergedLoopError(len(loops))
        shortest, longest = int(order[0]), int(order[-1])
        chosen = [("shortest", shortest)] + ([("longest", longest)] if longest != shortest else [])
    else:
        if len(indices) == 0:
            raise InvalidOptionError(
                f"no candidates chosen to play back; choose at least one index in "
                f"{_index_range(len(loops))}"
            )
        for i in indices:
            if not 0 <= i < len(loops):
                raise UnknownCandidateError(i, len(loops))
        chosen = [(f"candidate {i}", i) for i in indices]
    return [(f"{name}: L = {loops[i].length_deg:.1f} deg", loops[i]) for name, i in chosen]


def timed_playback_entries(
    loops: Sequence[QLoop], times: CandidateTimes, indices: Sequence[int] | None = None
) -> tuple[list[tuple[str, QLoop]], list[TimedLoop]]:
    """Labelled entries and their timed cycles: the fastest and slowest, or the chosen indices.

    Labels read e.g. ``"fastest: L = 22.3 deg, T = 0.352 s"``.

    Raises:
        NoConvergedLoopError: ``indices`` is ``None`` and no loop was timed.
        UnknownCandidateError: an index is outside 0..len(loops) - 1.
        InvalidOptionError: a chosen candidate has no timed cycle, or ``indices`` is empty.
    """
    if indices is None:
        fast, slow = times.fastest, times.slowest
        if fast is None or slow is None:
            raise NoConvergedLoopError(len(loops))
        chosen = [("fastest", fast)] + ([("slowest", slow)] if slow != fast else [])
    else:
        playback_entries(loops, indices)  # the same checks of the indices
        chosen = [(f"candidate {i}", i) for i in indices]
    entries, cycles = [], []
    for name, i in chosen:
        cycle = times.loops[i]
        if cycle is None:
            timed = [str(k) for k, c in enumerate(times.loops) if c is not None]
            raise InvalidOptionError(
                f"candidate {i} has no timed cycle to play; timed candidates: "
                f"{', '.join(timed) or 'none'}"
            )
        label = f"{name}: L = {loops[i].length_deg:.1f} deg, T = {cycle.duration:.3f} s"
        entries.append((label, loops[i]))
        cycles.append(cycle)
    return entries, cycles
