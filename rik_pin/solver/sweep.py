"""Solving one loop from many entry configurations; a failed candidate is recorded."""

from __future__ import annotations

import time
from collections.abc import Iterable, Iterator
from enum import Enum
from typing import TypeVar

import numpy as np

from .._enums import parse_choice
from .._progress import Progress
from ..errors import RikError
from ..kinematics import Arm
from ..loops import XLoop
from .native import solve_native
from .options import BandOptions
from .problem import Problem
from .qloop import QLoop

T = TypeVar("T")


class Clock(str, Enum):
    """How a cost in seconds is measured.

    ``wall``: elapsed time (``time.perf_counter``); a pause of the process (another
    program on the core, the OS) counts. ``cpu``: CPU time of the process, every thread
    (``time.process_time``): a pause does not count, so one measurement of a short step
    is not set by whatever else the machine was doing.
    """

    WALL = "wall"
    CPU = "cpu"

    @classmethod
    def parse(cls, value: Clock | str) -> Clock:
        """The member named by ``value``, or an error listing them."""
        return parse_choice(cls, value, "clock")

    def now(self) -> float:
        """The clock's reading [s] (differences of two readings are the cost)."""
        return time.perf_counter() if self is Clock.WALL else time.process_time()


def solve_each(
    problem: Problem, entries: Iterable[np.ndarray], clock: Clock | str = Clock.WALL
) -> Iterator[tuple[QLoop, float]]:
    """Each entry's loop and the seconds of solving it by ``clock``, in order, on one thread.

    The seconds are measured in the native core around that loop alone: its thread's CPU
    time (``cpu``) or the elapsed time (``wall``), without the call's own overhead. The
    entries go to the core :data:`CHUNK` at a time, so the loops come back a chunk at a
    time. A candidate that fails (its entry is rejected: wrong size, not finite, off the
    loop's start; or the kinematics raise) comes back as a ``rejected`` loop with the
    reason and 0 s.
    """
    which = 0 if Clock.parse(clock) is Clock.CPU else 1
    batch: list[tuple[np.ndarray, QLoop | None]] = []
    for item in _checked(problem, entries):
        batch.append(item)
        if len(batch) == CHUNK:
            yield from _timed_chunk(problem, batch, which)
            batch = []
    yield from _timed_chunk(problem, batch, which)


def _timed_chunk(
    problem: Problem, batch: list[tuple[np.ndarray, QLoop | None]], which: int
) -> list[tuple[QLoop, float]]:
    """The loops of one chunk in entry order, with their seconds (0: CPU, 1: wall)."""
    solved, seconds = _solve_valid(problem, [q for q, r in batch if r is None], 1)
    timed = [(loop, took[which]) for loop, took in zip(solved, seconds, strict=True)]
    return _merge([None if r is None else (r, 0.0) for _, r in batch], timed)


def _checked(
    problem: Problem, entries: Iterable[np.ndarray]
) -> Iterator[tuple[np.ndarray, QLoop | None]]:
    """Each entry as (configuration, None), or as (given, its ``rejected`` loop).

    An entry without the arm's size is rejected here, before the core.
    """
    for q0 in entries:
        q = np.asarray(q0, dtype=float)
        try:
            yield problem.arm.check_configuration(q), None
        except RikError as exc:
            yield q, QLoop.rejected(problem.loop, q, str(exc))


def _solve_valid(
    problem: Problem, valid: list[np.ndarray], threads: int | None
) -> tuple[list[QLoop], list[tuple[float, float]]]:
    """The loops of ``valid`` in one native call, with each one's (CPU, wall) seconds.

    If the call raises (an entry the core refuses, the kinematics), each entry is solved on
    its own, so only the one that raises comes back ``rejected``, with the reason and 0 s.
    """
    arm, loop, options = problem.arm, problem.loop, problem.options
    if not valid:
        return [], []
    seconds: list[tuple[float, float]] = []
    try:
        return solve_native(arm, loop, np.array(valid), options, threads, seconds=seconds), seconds
    except (RikError, ValueError, RuntimeError):
        solved: list[QLoop] = []
        seconds = []
        for q in valid:
            try:
                solved += solve_native(arm, loop, q, options, 1, seconds=seconds)
            except RikError as exc:
                solved.append(QLoop.rejected(loop, q, str(exc)))
                seconds.append((0.0, 0.0))
            except (ValueError, RuntimeError) as exc:  # e.g. from Pinocchio
                solved.append(QLoop.rejected(loop, q, f"{type(exc).__name__}: {exc}"))
                seconds.append((0.0, 0.0))
        return solved, seconds


def solve_all(
    arm: Arm,
    loop: XLoop,
    entry_configurations: np.ndarray,
    options: BandOptions = BandOptions(),  # noqa: B008 - frozen, immutable
    progress: bool = False,
    threads: int | None = None,
) -> list[QLoop]:
    """Solve the loop from every entry configuration, in order.

    The problem (dimension, reach) is checked once, before any loop is solved. A candidate
    that fails (its entry is rejected with a :class:`~rik_pin.errors.RikError`, or the
    kinematics raise) is recorded as a ``rejected`` loop with the reason, and the sweep goes
    on. The native core solves ``threads`` entries at once (default: one per core).
    """
    problem = Problem(arm, loop, options)  # dimension and reach, once
    checked = list(_checked(problem, entry_configurations))
    results = [rejected for _, rejected in checked]
    valid = [q for q, rejected in checked if rejected is None]
    solved: list[QLoop] = []
    with Progress(len(valid), "solving loops", "loop", enabled=progress) as bar:
        try:
            for start in range(0, len(valid), CHUNK):
                chunk = valid[start : start + CHUNK]
                solved += _solve_valid(problem, chunk, threads)[0]
                bar.update(len(chunk))
        except KeyboardInterrupt:
            raise SweepInterrupted(_merge(results, solved)) from None
    return _merge(results, solved)


def _merge(rejected: list[T | None], solved: list[T]) -> list[T]:
    """The candidates in entry order, up to the first entry not solved yet.

    ``rejected`` holds each entry's result if it was rejected before the core, else None.
    """
    filled = iter(solved)
    out: list[T] = []
    for result in rejected:
        if result is None:
            result = next(filled, None)
            if result is None:
                break
        out.append(result)
    return out


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C during :func:`solve_all`; ``finished`` holds the loops solved before it.

    The finished loops are the first ``len(finished)`` candidates, in entry order.
    """

    def __init__(self, finished: list[QLoop]) -> None:
        super().__init__(f"interrupted after {len(finished)} loops")
        self.finished = finished


#: Entries per native call between progress-bar updates.
CHUNK = 64
