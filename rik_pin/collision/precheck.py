"""A cheap pre-check of entry configurations before any loop is solved.

Every Q-loop from an entry passes through q0 and, for the band's first step, near q_m
(Newton from q0 to the loop point farthest from x(0); the scores' ``0m`` and ``band``
variants compute it anyway). An entry whose q0 or q_m collides gives a colliding loop,
or one that must swerve far from the scored configurations: it is rejected with two
distance queries instead of a band solve and a check along the loop.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np

from .._values import ArrayValue
from ..loops import XLoop
from ..solver import QLoop, StopReason
from .along_loop import CollisionOptions
from .model import CollisionModel


@dataclass(frozen=True, eq=False)
class EntryPrecheck(ArrayValue):
    """Which entries collide at q0 or q_m.

    Attributes:
        colliding: (N,) bool, True where q0 or q_m is within the margin.
        distances: (N,) smallest signed distance over q0 and q_m [m] (q_m skipped where
            its Newton run failed, a NaN row).
        where: per entry, ``q0``, ``q_m`` or ``""`` (the configuration that collides first).
        pairs: per entry, the colliding pair, or None.
        seconds: wall time [s].
    """

    colliding: np.ndarray
    distances: np.ndarray
    where: tuple[str, ...]
    pairs: tuple[tuple[str, str] | None, ...]
    seconds: float = field(default=0.0, compare=False)

    @property
    def rejected(self) -> int:
        """Number of entries rejected (loop solves saved)."""
        return int(np.count_nonzero(self.colliding))

    @property
    def free(self) -> np.ndarray:
        """Indices of the entries that pass."""
        return np.flatnonzero(~self.colliding)

    def reason(self, index: int) -> str:
        """Why entry ``index`` was rejected (empty if it was not)."""
        pair = self.pairs[index]
        if pair is None:
            return ""
        return (
            f"pre-check: {pair[0]} and {pair[1]} collide at {self.where[index]} "
            f"(distance {self.distances[index]:.3g} m); not solved"
        )

    def rejected_loop(self, loop: XLoop, q0: np.ndarray, index: int) -> QLoop:
        """The never-solved loop of a rejected entry, with status ``collision``."""
        rejected = QLoop.rejected(loop, q0, self.reason(index))
        return dataclasses.replace(rejected, status=StopReason.COLLISION)


def precheck_entries(
    model: CollisionModel,
    configurations: np.ndarray,
    q_m: np.ndarray | None = None,
    options: CollisionOptions = CollisionOptions(),  # noqa: B008 - frozen, immutable
) -> EntryPrecheck:
    """Check each entry q0 and its q_m (N, nq) (rows of NaN are skipped) for a contact."""
    begin = time.perf_counter()
    configurations = np.atleast_2d(np.asarray(configurations, dtype=float))
    n = len(configurations)
    colliding = np.zeros(n, dtype=bool)
    distances = np.full(n, np.inf)
    where: list[str] = [""] * n
    pairs: list[tuple[str, str] | None] = [None] * n
    names = model.pair_names
    for i in range(n):
        points = [("q0", configurations[i])]
        if q_m is not None and np.all(np.isfinite(q_m[i])):
            points.append(("q_m", q_m[i]))
        for label, q in points:
            distance, pair = model.distance(q, options.margin)
            distances[i] = min(distances[i], distance)
            if distance <= options.margin:
                colliding[i] = True
                where[i], pairs[i] = label, names[pair]
                distances[i] = distance
                break
    return EntryPrecheck(
        colliding, distances, tuple(where), tuple(pairs), time.perf_counter() - begin
    )
