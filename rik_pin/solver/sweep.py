"""Solving one loop from many entry configurations; a failed candidate is recorded."""

from __future__ import annotations

import time
from collections.abc import Iterable, Iterator

import numpy as np

from ..errors import RikError
from ..kinematics import Arm
from ..loops import XLoop
from .band import solve_problem
from .native import Backend, solve_native
from .options import BandOptions
from .problem import Problem
from .qloop import QLoop


def solve_each(
    problem: Problem, entries: Iterable[np.ndarray], backend: Backend | str = Backend.NATIVE
) -> Iterator[tuple[QLoop, float]]:
    """Each entry's loop and the wall time of solving it [s], in order.

    A candidate that fails (its entry is rejected with a :class:`~rik_pin.errors.RikError`, or
    the kinematics raise) comes back as a ``rejected`` loop with the reason.
    """
    native = Backend.parse(backend) is Backend.NATIVE
    for q0 in entries:
        begin = time.perf_counter()
        if native:
            loop = solve_native(problem.arm, problem.loop, q0, problem.options, threads=1)[0]
            yield loop, time.perf_counter() - begin
            continue
        try:
            result = solve_problem(problem, q0)
        except RikError as exc:
            result = QLoop.rejected(problem.loop, q0, str(exc))
        except (ValueError, RuntimeError, np.linalg.LinAlgError) as exc:  # e.g. from Pinocchio
            result = QLoop.rejected(problem.loop, q0, f"{type(exc).__name__}: {exc}")
        yield result, time.perf_counter() - begin


def solve_all(
    arm: Arm,
    loop: XLoop,
    entry_configurations: np.ndarray,
    options: BandOptions = BandOptions(),  # noqa: B008 - frozen, immutable
    progress: bool = False,
    backend: Backend | str = Backend.NATIVE,
    threads: int | None = None,
) -> list[QLoop]:
    """Solve the loop from every entry configuration, in order.

    The problem (dimension, reach) is checked once, before any loop is solved. A candidate
    that fails (its entry is rejected with a :class:`~rik_pin.errors.RikError`, or the
    kinematics raise) is recorded as a ``rejected`` loop with the reason, and the sweep goes
    on. The native backend solves ``threads`` entries at once (default: one per core).
    """
    from tqdm.auto import tqdm  # tqdm only when solving

    problem = Problem(arm, loop, options)
    if Backend.parse(backend) is Backend.PYTHON:
        entries = tqdm(
            entry_configurations, desc="solving loops", unit="loop", disable=not progress
        )
        done: list[QLoop] = []
        try:
            for result, _ in solve_each(problem, entries, Backend.PYTHON):
                done.append(result)
        except KeyboardInterrupt:
            raise SweepInterrupted(done) from None
        return done
    results: list[QLoop | None] = []
    valid: list[np.ndarray] = []
    for q0 in entry_configurations:  # wrong sizes are rejected here, as the Python band does
        q = np.asarray(q0, dtype=float)
        try:
            valid.append(arm.check_configuration(q))
            results.append(None)
        except RikError as exc:
            results.append(QLoop.rejected(loop, q, str(exc)))
    solved: list[QLoop] = []
    with tqdm(total=len(valid), desc="solving loops", unit="loop", disable=not progress) as bar:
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
