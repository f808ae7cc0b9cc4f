"""The X-loop base: a closed task-space path x(s) parametrised by arc length s [m].

Every loop has ``point(s)`` for s in [0, s_max] (vectorised), ``tangent(s)`` (unit, dx/ds),
``start`` = x(0) = x(s_max) and, when it is made of straight runs, the run ``directions``
(unit, up to sign) with their ``weights`` (fraction of arc length along each). Loops are
frozen dataclasses of tuples: they compare and hash as values, and they pickle and deep-copy
at any time (the native twin the solver caches on a loop is left out and rebuilt on use).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from enum import Enum
from functools import cached_property
from typing import Any

import numpy as np

from .._values import without_caches


class LoopKind(str, Enum):
    """Shapes of X-loops, by their names in files and on the command line."""

    CIRCLE = "circle"
    CSV = "csv"
    LINE = "line"
    PARALLELOGRAM = "parallelogram"
    POLYGON = "polygon"
    RECTANGLE = "rectangle"


class XLoop(ABC):
    """Base of every X-loop; subclasses give the geometry."""

    def __getstate__(self) -> dict[str, Any]:
        """The pickled state: the fields and computed values, without native handles."""
        return without_caches(self.__dict__)

    @property
    @abstractmethod
    def kind(self) -> LoopKind:
        """The loop's shape."""

    @property
    def record_kind(self) -> str:
        """The kind as written in results files."""
        return self.kind.value

    @property
    @abstractmethod
    def s_max(self) -> float:
        """Total arc length [m]."""

    @abstractmethod
    def point(self, s: np.ndarray | float) -> np.ndarray:
        """Points x(s) [m], shape (len(s), m); x(s_max) equals x(0) exactly."""

    @abstractmethod
    def tangent(self, s: np.ndarray | float) -> np.ndarray:
        """Unit tangents dx/ds, shape (len(s), m)."""

    @abstractmethod
    def parameters(self) -> dict[str, Any]:
        """JSON-ready parameters that rebuild this loop (:func:`~.records.loop_from_record`)."""

    @cached_property
    def dim(self) -> int:
        """Size of a point (task-space dimension m; 12 for a pose loop)."""
        return len(self._cached_start)

    @property
    def start(self) -> np.ndarray:
        """x(0) = x(s_max) [m] (a copy: the loop is immutable)."""
        return self._cached_start.copy()

    @cached_property
    def _cached_start(self) -> np.ndarray:
        return self.point(np.array([0.0]))[0]

    @property
    def directions(self) -> np.ndarray:
        """Unit directions of the straight runs (one row each, up to sign); empty if curved."""
        return np.zeros((0, self.dim))

    @property
    def weights(self) -> np.ndarray:
        """Fraction of arc length along each of :attr:`directions` (sums to 1)."""
        return np.zeros(0)

    @cached_property
    def farthest_s(self) -> float:
        """Arc length of the loop point farthest from x(0) (on a fine grid) [m]."""
        s = np.linspace(0.0, self.s_max, 2001)
        return float(s[np.argmax(np.linalg.norm(self.point(s) - self.start, axis=1))])

    @cached_property
    def even_samples(self) -> np.ndarray:
        """x(s) at 256 evenly spaced s from 0 to s_max [m] (for cheap whole-loop checks)."""
        return self.point(np.linspace(0.0, self.s_max, 256))

    def quadrature(self, samples: int = 256) -> tuple[np.ndarray, np.ndarray]:
        """Unit tangents t_k and weights w_k [m]: integral g(x'(s)) ds ~ sum_k w_k g(t_k).

        The midpoint rule on ``samples`` nodes; polygons override it with the exact rule.
        """
        s = (np.arange(samples) + 0.5) * self.s_max / samples
        return self.tangent(s), np.full(samples, self.s_max / samples)

    def sampled(self, count: int = 400) -> dict[str, Any]:
        """The loop sampled at ``count`` + 1 points (s and x), JSON-ready."""
        s = np.linspace(0.0, self.s_max, count + 1)
        return {"s": s.tolist(), "x": self.point(s).tolist()}

    def summary(self) -> str:
        """The loop as a person reads it, with units: its shape, where it lies, its length.

        E.g. ``line from (3.5, 0.1) to (3.5, 1.1) and back, s_max = 2 m`` (points in the
        task space's metres, to 0.1 mm).
        """
        return f"{self.outline()}, s_max = {number_text(self.s_max)} m"

    def outline(self) -> str:
        """The shape and where it lies, without its length (:meth:`summary` adds it)."""
        return f"{self.record_kind} through {point_text(self.start)}"

    def describe(self, count: int = 400) -> dict[str, Any]:
        """Kind, parameters, arc length and a sampling of the loop, JSON-ready."""
        return {
            "kind": self.record_kind,
            "parameters": self.parameters(),
            "s_max": self.s_max,
            "directions": self.directions.tolist(),
            "weights": self.weights.tolist(),
            "sampled": self.sampled(count),
        }


def as_s(s: np.ndarray | float, s_max: float) -> np.ndarray:
    """S as a 1-D float array clipped into [0, s_max]."""
    return np.clip(np.atleast_1d(np.asarray(s, dtype=float)), 0.0, s_max)


def as_tuple(vector: Any) -> tuple[float, ...]:
    """A vector as a tuple of floats (for frozen, hashable loop fields)."""
    return tuple(float(v) for v in np.asarray(vector, dtype=float).ravel())


def number_text(value: float) -> str:
    """A number in 4 significant digits, rounding errors (below 1e-12) shown as 0."""
    value = float(value)
    return f"{0.0 if abs(value) < 1e-12 else value:.4g}"


def point_text(point: Any, decimals: int = 4) -> str:
    """A point or vector as ``(x, y, ...)``, each coordinate to ``decimals`` places.

    Four places are 0.1 mm for a point in metres; a zero has no sign.
    """
    values = (round(float(v), decimals) for v in np.asarray(point, dtype=float).ravel())
    return "(" + ", ".join(f"{v + 0.0:g}" for v in values) + ")"
