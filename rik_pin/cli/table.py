"""The ranked table that ``rik-pin solve`` prints: one row per converged loop, then the others.

Extra columns (the collision clearance) are :class:`Column` values, so each feature adds its
column without a copy of the table. Rows follow the job result's own order.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np

from ..job import OPTIMUM, JobResult


class Column(NamedTuple):
    """One extra column: its header, its width and the cell of candidate ``index``."""

    header: str
    width: int
    cell: Callable[[int], str]


def time_column(times: np.ndarray) -> Column:
    """The cycle time T [s] of each candidate (``-`` where untimed)."""
    return Column("T [s]", 8, lambda i: f"{times[i]:.3f}" if np.isfinite(times[i]) else "-")


def binding_column(result: JobResult) -> Column:
    """The limit that binds each candidate's cycle (``j3 torque``).

    ``not timed`` where a converged loop has no cycle (a warning above the table gives the
    reason), else ``-``.
    """

    def cell(i: int) -> str:
        binding = result.bindings[i] if i < len(result.bindings) else None
        if binding is not None:
            return binding.label
        messages = result.timing_messages
        return "not timed" if i < len(messages) and messages[i] else "-"

    return Column("binds", 16, cell)


def entry_column(result: JobResult) -> Column:
    """The entry each candidate was solved from (``opt``: the optimised entry)."""

    def cell(i: int) -> str:
        entry = int(result.entry_index[i])
        return "opt" if entry == OPTIMUM else str(entry)

    return Column("entry", 5, cell)


def print_table(
    result: JobResult,
    show: int,
    columns: Sequence[Column] = (),
    converged: str = "converged",
) -> None:
    """Ranked table of the converged loops (in the result's order), then the others.

    A timed result adds the cycle time T [s] of each candidate after L (``-`` where untimed)
    and the limit that binds it (``binds``);
    a result whose candidates are not entries 0, 1, ... adds the entry of each; ``columns``
    go after ``nodes``; ``converged`` names what the last line counts (e.g. ``converged and
    collision-free``).
    """
    loops = result.candidates
    first = [time_column(result.cycle_times)] if result.timed else []  # T next to L
    if result.timed and result.bindings:
        first.append(binding_column(result))
    named = (
        [] if np.array_equal(result.entry_index, np.arange(len(loops))) else [entry_column(result)]
    )
    who = "".join(f" {c.header:>{c.width}}" for c in named)  # the entry next to its candidate
    extra = list(columns)
    marks_of: dict[int, list[str]] = {}
    for name in ("shortest", "longest", "fastest", "slowest"):
        index = getattr(result, name)
        if index is not None:
            marks_of.setdefault(index, []).append(name)
    after_l = "".join(f" {c.header:>{c.width}}" for c in first)
    heads = "".join(f" {c.header:>{c.width}}" for c in extra)
    head = f"{'rank':>4} {'cand':>5}{who} {'L [deg]':>9}{after_l} {'max err [m]':>12}"
    print(f"\n{head} {'nodes':>6}{heads}  status")
    rows: list[tuple[int, int] | None] = list(enumerate(int(i) for i in result.order))
    if len(rows) > 2 * show:
        rows = rows[:show] + [None] + rows[-show:]
    for row in rows:
        if row is None:
            print(f"{'...':>4}")
            continue
        rank, index = row
        c = loops[index]
        marks = marks_of.get(index, [])
        mark = f"  <- {', '.join(marks)}" if marks else ""
        entry = "".join(f" {col.cell(index):>{col.width}}" for col in named)
        near = "".join(f" {col.cell(index):>{col.width}}" for col in first)
        cells = "".join(f" {col.cell(index):>{col.width}}" for col in extra)
        print(
            f"{rank + 1:>4} {index:>5}{entry} {c.length_deg:>9.2f}{near} {c.max_error:>12.2e} "
            f"{c.node_count:>6}{cells}  {c.status.value}{mark}"
        )
    dashes = "".join(f" {'-':>{col.width}}" for col in extra)
    for index, c in enumerate(loops):
        if not c.converged:
            entry = "".join(f" {col.cell(index):>{col.width}}" for col in named)
            near = "".join(f" {'-':>{col.width}}" for col in first)
            print(
                f"{'-':>4} {index:>5}{entry} {'-':>9}{near} {'-':>12} {c.node_count:>6}{dashes}  "
                f"{c.status.value}: {c.message}"
            )
    print(f"\n{len(result.order)} of {len(loops)} loops {converged}")
