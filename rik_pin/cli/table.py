"""The ranked table that ``rik-pin solve`` prints: one row per converged loop, then the others.

Extra columns (the cycle time T, the collision clearance) are :class:`Column` values, so each
feature adds its column without a copy of the table.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np

from ..solver import SolveRun
from ..timing import CandidateTimes


class Column(NamedTuple):
    """One extra column: its header, its width and the cell of candidate ``index``."""

    header: str
    width: int
    cell: Callable[[int], str]


def time_column(times: np.ndarray) -> Column:
    """The cycle time T [s] of each candidate (``-`` where untimed)."""
    return Column("T [s]", 8, lambda i: f"{times[i]:.3f}" if np.isfinite(times[i]) else "-")


def print_table(
    run: SolveRun,
    show: int,
    times: CandidateTimes | None = None,
    order: list[int] | None = None,
    columns: Sequence[Column] = (),
    converged: str = "converged",
) -> None:
    """Ranked table of the converged loops (by L, or ``order``), then the others.

    ``times`` adds the cycle time T [s] of each candidate after L (``-`` where untimed) and
    marks its fastest and slowest; ``columns`` go after ``nodes``; ``converged`` names what the last
    line counts (e.g. ``converged and collision-free``).
    """
    order = run.ranking() if order is None else order
    first = [time_column(times.durations)] if times is not None else []  # T next to L
    extra = list(columns)
    fastest = None if times is None else times.fastest
    slowest = None if times is None else times.slowest
    after_l = "".join(f" {c.header:>{c.width}}" for c in first)
    heads = "".join(f" {c.header:>{c.width}}" for c in extra)
    print(
        f"\n{'rank':>4} {'cand':>5} {'L [deg]':>9}{after_l} {'max err [m]':>12} {'nodes':>6}{heads}"
        "  status"
    )
    rows: list[tuple[int, int] | None] = list(enumerate(order))
    if len(rows) > 2 * show:
        rows = rows[:show] + [None] + rows[-show:]
    for row in rows:
        if row is None:
            print(f"{'...':>4}")
            continue
        rank, index = row
        c = run.candidates[index]
        named = [("shortest", run.shortest), ("longest", run.longest)]
        named += [("fastest", fastest), ("slowest", slowest)]
        marks = [name for name, i in named if i == index]
        mark = f"  <- {', '.join(marks)}" if marks else ""
        near = "".join(f" {col.cell(index):>{col.width}}" for col in first)
        cells = "".join(f" {col.cell(index):>{col.width}}" for col in extra)
        print(
            f"{rank + 1:>4} {index:>5} {c.length_deg:>9.2f}{near} {c.max_error:>12.2e} "
            f"{c.node_count:>6}{cells}  {c.status.value}{mark}"
        )
    near_dashes = "".join(f" {'-':>{col.width}}" for col in first)
    dashes = "".join(f" {'-':>{col.width}}" for col in extra)
    for index, c in enumerate(run.candidates):
        if not c.converged:
            print(
                f"{'-':>4} {index:>5} {'-':>9}{near_dashes} {'-':>12} {c.node_count:>6}{dashes}  "
                f"{c.status.value}: {c.message}"
            )
    print(f"\n{len(order)} of {len(run.candidates)} loops {converged}")
