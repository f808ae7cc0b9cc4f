"""Solving one loop from many entry configurations; a failed candidate is recorded."""

from __future__ import annotations

import time
from collections.abc import Iterable, Iterator
from enum import Enum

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
    cpu = Clock.parse(clock) is Clock.CPU
    batch: list[tuple[np.ndarray, QLoop | None]] = []
    for q0 in entries:
        q = np.asarray(q0, dtype=float)
        try:
            batch.append((problem.arm.check_configuration(q), None))
        except RikError as exc:
            batch.append((q, QLoop.rejected(problem.loop, q, str(exc))))
        if len(batch) == CHUNK:
            yield from _solve_chunk(problem, batch, cpu)
            batch = []
    yield from _solve_chunk(problem, batch, cpu)


def _solve_chunk(
    problem: Problem, batch: list[tuple[np.ndarray, QLoop | None]], cpu: bool
) -> Iterator[tuple[QLoop, float]]:
    """The loops of one chunk in entry order, with their seconds (one native call)."""
    arm, loop, options = problem.arm, problem.loop, problem.options
    valid = [q for q, rejected in batch if rejected is None]
    seconds: list[tuple[float, float]] = []
    if not valid:
        yield from ((rejected, 0.0) for _, rejected in batch if rejected is not None)
        return
    try:
        solved = solve_native(arm, loop, np.array(valid), options, 1, seconds=seconds)
    except (RikError, ValueError, RuntimeError):  # one entry raised: each on its own
        solved, seconds = [], []
        for q in valid:
            try:
                solved += solve_native(arm, loop, q, options, 1, seconds=seconds)
            except RikError as exc:
                solved.append(QLoop.rejected(loop, q, str(exc)))
                seconds.append((0.0, 0.0))
            except (ValueError, RuntimeError) as exc:  # e.g. from Pinocchio
                solved.append(QLoop.rejected(loop, q, f"{type(exc).__name__}: {exc}"))
                seconds.append((0.0, 0.0))
    results, times = iter(solved), iter(seconds)
    for _, rejected in batch:
        if rejected is not None:
            yield rejected, 0.0
            continue
        took = next(times)
        yield next(results), took[0] if cpu else took[1]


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
    Problem(arm, loop, options)  # dimension and reach, once
    results: list[QLoop | None] = []
    valid: list[np.ndarray] = []
    for q0 in entry_configurations:  # wrong sizes are rejected here
        q = np.asarray(q0, dtype=float)
        try:
            valid.append(arm.check_configuration(q))
            results.append(None)
        except RikError as exc:
            results.append(QLoop.rejected(loop, q, str(exc)))
    solved: list[QLoop] = []
    with Progress(len(valid), "solving loops", "loop", enabled=progress) as bar:
        try:
            for start in range(0, len(valid), CHUNK):
                chunk = np.array(valid[start : start + CHUNK])
                solved += solve_native(arm, loop, chunk, options, threads)
                bar.update(len(chunk))
        except KeyboardInterrupt:
            raise SweepInterrupted(_merge(results, solved)) from None
    return _merge(results, solved)


def _merge(rejected: list[QLoop | None], solved: list[QLoop]) -> list[QLoop]:
    """The candidates in entry order, up to the first entry not solved yet."""
    filled = iter(solved)
    out: list[QLoop] = []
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
