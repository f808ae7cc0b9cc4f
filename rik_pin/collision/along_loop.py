"""Collision checking along a Q-loop: at its nodes and on the interpolated path between them.

Between nodes q_k and q_k+1 the loop is the straight path ``interpolate(q_k, q_k+1, t)``.
A segment whose motion bound (:meth:`~.model.CollisionModel.motion_bound`, the most any
collision point can move) is M_k is checked at n_k = ceil(M_k / step) equal steps in t, so
no point of any link moves more than ``step`` metres between two checks. Each check is one
``pin.computeDistances`` over the tested pairs; the loop collides where the smallest signed
distance is at most ``margin``.

With the mesh verdict (the default) each check is :meth:`~.model.CollisionModel.distance`:
hulls first, and the pairs the hulls find within ``margin`` measured again on their meshes.
What keeps the check along the path conservative is unchanged by the verdict: the checked
points are placed by the motion bound alone (it bounds the meshes' points too, since each
hull, whose bounding box gives the bound, contains its mesh), never by the clearance found,
and the distance used at each point is never more than the mesh distance (a pair apart on
the hulls counts by its hull distance, a lower bound of its mesh distance; a pair touching
on the hulls by its mesh distance). So confirming on meshes removes the hulls' false alarms
and adds no missed contact; a step logic that grew the step from the clearance would have to
use this lower bound, not a mesh distance of some pairs only.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._io import to_json_value
from .._values import ArrayValue
from ..errors import InvalidOptionError
from ..solver import QLoop, StopReason
from .model import CollisionModel


@dataclass(frozen=True)
class CollisionOptions:
    """How finely and how strictly a loop is checked.

    Attributes:
        step: the most any collision point may move between two checks [m] (default 1 cm).
        margin: a pair closer than this counts as a contact [m] (default 0: touching).
        stop_at_contact: stop checking a loop at its first contact (its smallest distance
            is then the one found so far).
    """

    step: float = 0.01
    margin: float = 0.0
    stop_at_contact: bool = True

    def __post_init__(self) -> None:
        if not (isinstance(self.step, (int, float)) and math.isfinite(self.step) and self.step > 0):
            raise InvalidOptionError(
                f"collision step must be a finite positive distance [m], got {self.step!r}"
            )
        if (
            not (isinstance(self.margin, (int, float)) and math.isfinite(self.margin))
            or self.margin < 0
        ):
            raise InvalidOptionError(
                f"collision margin must be a finite distance >= 0 [m], got {self.margin!r}"
            )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready copy."""
        return dataclasses.asdict(self)


@dataclass(frozen=True, eq=False)
class LoopCollisions(ArrayValue):
    """The collision check of one loop.

    Attributes:
        collides: whether some check found a pair within ``margin``.
        min_distance: smallest signed distance over the checks [m] (negative: penetration;
            inf when nothing is tested).
        s_min: the loop parameter s [m] where it was found.
        pair_min: its (body, body) pair.
        contact_s: s [m] of the first contact (NaN if none).
        contact_pair: the pair at the first contact (None if none).
        contact_q: the configuration at the first contact (empty if none).
        checks: configurations checked.
        max_motion: largest motion bound between two consecutive checks [m] (<= step).
        seconds: wall time [s].
    """

    collides: bool
    min_distance: float
    s_min: float
    pair_min: tuple[str, str] | None
    contact_s: float
    contact_pair: tuple[str, str] | None
    contact_q: np.ndarray
    checks: int
    max_motion: float
    seconds: float = field(default=0.0, compare=False)

    @property
    def message(self) -> str:
        """A sentence on the result: the first contact, or the clearance and where."""
        if self.collides and self.contact_pair is not None:
            a, b = self.contact_pair
            return (
                f"collision between {a} and {b} at s = {self.contact_s:.4g} m "
                f"(distance {self.min_distance:.3g} m, {self.checks} checks)"
            )
        if self.pair_min is None:
            return f"no pairs to test ({self.checks} checks)"
        a, b = self.pair_min
        return (
            f"collision-free: closest {a} and {b}, {self.min_distance:.3g} m at "
            f"s = {self.s_min:.4g} m ({self.checks} checks)"
        )

    @classmethod
    def from_dict(cls, record: dict[str, Any]) -> LoopCollisions:
        """Rebuild from :meth:`to_dict` output (a results file's check)."""
        return loop_collisions_from_dict(record)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record (NaN and inf become null)."""
        record = {
            "collides": self.collides,
            "min_distance": self.min_distance,
            "s_min": self.s_min,
            "pair_min": list(self.pair_min) if self.pair_min else None,
            "contact_s": self.contact_s,
            "contact_pair": list(self.contact_pair) if self.contact_pair else None,
            "contact_q": self.contact_q,
            "checks": self.checks,
            "max_motion": self.max_motion,
            "message": self.message,
        }
        return dict(to_json_value(record))


def _pair(value: Any) -> tuple[str, str] | None:
    return None if value is None else (str(value[0]), str(value[1]))


def _float(value: Any) -> float:
    return float("nan") if value is None else float(value)


def loop_collisions_from_dict(record: dict[str, Any]) -> LoopCollisions:
    """Rebuild a :class:`LoopCollisions` from its :meth:`~LoopCollisions.to_dict` record."""
    contact_q = record.get("contact_q")
    min_distance = record.get("min_distance")
    return LoopCollisions(
        collides=bool(record["collides"]),
        min_distance=float("inf") if min_distance is None else float(min_distance),
        s_min=_float(record.get("s_min")),
        pair_min=_pair(record.get("pair_min")),
        contact_s=_float(record.get("contact_s")),
        contact_pair=_pair(record.get("contact_pair")),
        contact_q=np.asarray(contact_q if contact_q is not None else [], dtype=float),
        checks=int(record.get("checks", 0)),
        max_motion=_float(record.get("max_motion")),
    )


def loop_samples(
    model: CollisionModel, s: np.ndarray, q: np.ndarray, step: float
) -> tuple[np.ndarray, np.ndarray, float]:
    """The checked points of a piecewise-linear path.

    Returns their s [m], their configurations and the largest motion bound between two
    consecutive ones [m].

    Every node is checked; segment k gets n_k = max(1, ceil(M_k / step)) equal steps in t.
    """
    arm = model.arm
    s = np.asarray(s, dtype=float)
    q = np.atleast_2d(np.asarray(q, dtype=float))
    s_parts: list[np.ndarray] = []
    q_parts: list[np.ndarray] = []
    largest = 0.0
    for k in range(len(q) - 1):
        bound = model.motion_bound(q[k], q[k + 1])
        n = max(1, math.ceil(bound / step))
        largest = max(largest, bound / n)
        t = np.arange(n) / n
        s_parts.append(s[k] + t * (s[k + 1] - s[k]))
        q_parts.append(arm.interpolate_batch(q[k], q[k + 1], t))
    s_parts.append(s[-1:])
    q_parts.append(q[-1:])
    return np.concatenate(s_parts), np.vstack(q_parts), largest


def check_path(
    model: CollisionModel,
    s: np.ndarray,
    q: np.ndarray,
    options: CollisionOptions = CollisionOptions(),  # noqa: B008 - frozen, immutable
) -> LoopCollisions:
    """Check a path given by nodes (s_k [m], q_k) and straight interpolation between them."""
    begin = time.perf_counter()
    samples_s, samples_q, largest = loop_samples(model, s, q, options.step)
    best, best_at, best_pair = math.inf, float("nan"), -1
    contact = contact_pair = -1
    checks = 0
    for i, config in enumerate(samples_q):
        distance, pair = model.distance(config, options.margin)
        checks += 1
        if distance < best:
            best, best_at, best_pair = distance, float(samples_s[i]), pair
        if contact < 0 and distance <= options.margin:
            contact = i
            contact_pair = pair
            if options.stop_at_contact:
                break
    names = model.pair_names
    found = contact >= 0
    return LoopCollisions(
        collides=found,
        min_distance=float(best),
        s_min=best_at,
        pair_min=names[best_pair] if best_pair >= 0 else None,
        contact_s=float(samples_s[contact]) if found else float("nan"),
        contact_pair=names[contact_pair] if found else None,
        contact_q=samples_q[contact].copy() if found else np.zeros(0),
        checks=checks,
        max_motion=largest,
        seconds=time.perf_counter() - begin,
    )


def check_loop(
    model: CollisionModel,
    loop: QLoop,
    options: CollisionOptions = CollisionOptions(),  # noqa: B008 - frozen, immutable
) -> LoopCollisions:
    """Check a Q-loop at its nodes and along the interpolated path between them."""
    return check_path(model, loop.s, loop.q, options)


def mark_collision(loop: QLoop, result: LoopCollisions) -> QLoop:
    """The loop with status ``collision`` and the contact in its message, if it collides."""
    if not result.collides:
        return loop
    return dataclasses.replace(loop, status=StopReason.COLLISION, message=result.message)


def check_loops(
    model: CollisionModel,
    loops: Sequence[QLoop],
    options: CollisionOptions = CollisionOptions(),  # noqa: B008 - frozen, immutable
) -> tuple[tuple[QLoop, ...], tuple[LoopCollisions | None, ...]]:
    """Check every converged loop.

    Returns the loops (colliding ones marked) and each check (None for a loop that did not
    converge and was not checked).
    """
    marked: list[QLoop] = []
    results: list[LoopCollisions | None] = []
    for loop in loops:
        if not loop.converged:
            marked.append(loop)
            results.append(None)
            continue
        result = check_loop(model, loop, options)
        marked.append(mark_collision(loop, result))
        results.append(result)
    return tuple(marked), tuple(results)
