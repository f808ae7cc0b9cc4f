"""Closed polygons at unit speed: lines, rectangles, parallelograms and CSV waypoints."""

from __future__ import annotations

import csv
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from ..errors import InvalidLoopError
from .base import LoopKind, XLoop, as_s, as_tuple, number_text, point_text


class _Edges(NamedTuple):
    closed: np.ndarray  # vertices with the first repeated at the end
    edges: np.ndarray
    lengths: np.ndarray
    cumulative: np.ndarray  # arc length at each vertex


@dataclass(frozen=True)
class PolygonLoop(XLoop):
    """Closed polygon through ``vertices`` (the first vertex is x(0)), at unit speed.

    An out-and-back line is the two-vertex polygon [x0, x0 + delta].

    Attributes:
        vertices: the corners [m], one tuple each.
        shape: which shape built it (for records; the geometry is the vertices').
        source: where the vertices came from (the CSV file), or empty.
    """

    vertices: tuple[tuple[float, ...], ...]
    shape: LoopKind = LoopKind.POLYGON
    source: str = ""

    def __post_init__(self) -> None:
        vertices = np.atleast_2d(np.asarray(self.vertices, dtype=float))
        if vertices.ndim != 2 or not np.all(np.isfinite(vertices)):
            raise InvalidLoopError("polygon vertices must be finite numbers, one row per vertex")
        if len(vertices) >= 2 and np.allclose(vertices[0], vertices[-1]):
            vertices = vertices[:-1]
        if len(vertices) < 2:
            raise InvalidLoopError("a polygon loop needs at least two distinct vertices")
        closed = np.vstack([vertices, vertices[:1]])
        if np.any(np.linalg.norm(np.diff(closed, axis=0), axis=1) <= 1e-12):
            raise InvalidLoopError("a polygon loop has two equal consecutive vertices")
        object.__setattr__(self, "vertices", tuple(as_tuple(v) for v in vertices))

    @property
    def kind(self) -> LoopKind:
        """The shape that built it."""
        return self.shape

    @cached_property
    def _geometry(self) -> _Edges:
        vertices = np.array(self.vertices)
        closed = np.vstack([vertices, vertices[:1]])
        edges = np.diff(closed, axis=0)
        lengths = np.linalg.norm(edges, axis=1)
        return _Edges(closed, edges, lengths, np.concatenate([[0.0], np.cumsum(lengths)]))

    @property
    def vertex_array(self) -> np.ndarray:
        """Vertices as an array (K, m) [m]."""
        return np.array(self.vertices)

    @property
    def s_max(self) -> float:
        """Perimeter [m]."""
        return float(self._geometry.cumulative[-1])

    def _edge_index(self, s: np.ndarray) -> np.ndarray:
        g = self._geometry
        k = np.searchsorted(g.cumulative, s, side="right") - 1
        return np.clip(k, 0, len(g.lengths) - 1)

    def point(self, s: np.ndarray | float) -> np.ndarray:
        """Points x(s) [m], shape (len(s), m); x(s_max) equals x(0) exactly."""
        g = self._geometry
        s = as_s(s, self.s_max)
        k = self._edge_index(s)
        t = (s - g.cumulative[k]) / g.lengths[k]
        out = g.closed[k] + t[:, None] * g.edges[k]
        out[s >= self.s_max] = g.closed[0]
        return out

    def tangent(self, s: np.ndarray | float) -> np.ndarray:
        """Unit tangents of the edge containing each s."""
        g = self._geometry
        k = self._edge_index(as_s(s, self.s_max))
        return g.edges[k] / g.lengths[k, None]

    @cached_property
    def _runs(self) -> tuple[np.ndarray, np.ndarray]:
        g = self._geometry
        dirs: list[np.ndarray] = []
        totals: list[float] = []
        for u, length in zip(g.edges / g.lengths[:, None], g.lengths, strict=True):
            for i, d in enumerate(dirs):
                if abs(abs(float(u @ d)) - 1.0) < 1e-9:
                    totals[i] += float(length)
                    break
            else:
                nonzero = u[np.abs(u) > 1e-12]
                dirs.append(u if len(nonzero) == 0 or nonzero[0] > 0 else -u)
                totals.append(float(length))
        return np.array(dirs), np.array(totals) / self.s_max

    @property
    def directions(self) -> np.ndarray:
        """Distinct edge directions up to sign, in order of first appearance."""
        return self._runs[0]

    @property
    def weights(self) -> np.ndarray:
        """Arc-length fraction of each of :attr:`directions`."""
        return self._runs[1]

    def quadrature(self, samples: int = 256) -> tuple[np.ndarray, np.ndarray]:
        """Unit tangent and length [m] of each edge: the exact rule (``samples`` unused)."""
        g = self._geometry
        return g.edges / g.lengths[:, None], g.lengths

    def outline(self) -> str:
        """The shape by its vertices.

        ``line from A to B and back``, ``rectangle 0.5 m by 1 m, corners A, B, C, D``,
        ``12 waypoints of path.csv: A, B, C, ..., L``.
        """
        v = self.vertex_array
        corners = ", ".join(point_text(c) for c in v)
        if self.shape is LoopKind.LINE and len(v) == 2:
            return f"line from {point_text(v[0])} to {point_text(v[1])} and back"
        if self.shape is LoopKind.RECTANGLE and len(v) == 4:
            width = number_text(float(np.linalg.norm(v[1] - v[0])))
            height = number_text(float(np.linalg.norm(v[3] - v[0])))
            return f"rectangle {width} m by {height} m, corners {corners}"
        if self.shape is LoopKind.PARALLELOGRAM and len(v) == 4:
            return f"parallelogram, corners {corners}"
        shown = corners
        if len(v) > 4:
            shown = f"{', '.join(point_text(c) for c in v[:3])}, ..., {point_text(v[-1])}"
        if self.shape is LoopKind.CSV:
            where = f" of {self.source}" if self.source else ""
            return f"{len(v)} waypoints{where}: {shown}"
        return f"polygon through {len(v)} vertices {shown}"

    def parameters(self) -> dict[str, Any]:
        """The vertices, and the shape's own parameters read off them, JSON-ready."""
        v = self.vertex_array
        out: dict[str, Any] = {}
        if self.shape is LoopKind.LINE and len(v) == 2:
            out = {"start": v[0].tolist(), "delta": (v[1] - v[0]).tolist()}
        elif self.shape is LoopKind.PARALLELOGRAM and len(v) == 4:
            out = {
                "start": v[0].tolist(),
                "side1": (v[1] - v[0]).tolist(),
                "side2": (v[3] - v[0]).tolist(),
            }
        elif self.shape is LoopKind.RECTANGLE and len(v) == 4:
            out = {
                "corner": v[0].tolist(),
                "width": float(np.linalg.norm(v[1] - v[0])),
                "height": float(np.linalg.norm(v[3] - v[0])),
            }
        elif self.shape is LoopKind.CSV:
            out = {"path": self.source}
        return out | {"vertices": v.tolist()}


def vector(value: Any, name: str) -> np.ndarray:
    """A finite vector of 2 or more coordinates, or :class:`InvalidLoopError` naming it."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidLoopError(f"{name} must be a vector of numbers, got {value!r}") from None
    if arr.ndim != 1 or len(arr) < 2:
        raise InvalidLoopError(f"{name} must be a vector of 2 or more coordinates, got {value!r}")
    if not np.all(np.isfinite(arr)):
        raise InvalidLoopError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def _same_size(**vectors: np.ndarray) -> None:
    sizes = {name: len(v) for name, v in vectors.items()}
    if len(set(sizes.values())) > 1:
        listed = ", ".join(f"{n} has {s}" for n, s in sizes.items())
        raise InvalidLoopError(f"loop vectors must have the same dimension: {listed}")


def line(start: Any, delta: Any) -> PolygonLoop:
    """Out-and-back line: x(0) = start [m], x(s_max / 2) = start + delta, and back.

    s_max = 2 ||delta||.
    """
    start, delta = vector(start, "start"), vector(delta, "delta")
    _same_size(start=start, delta=delta)
    if np.linalg.norm(delta) <= 0:
        raise InvalidLoopError("line delta must be non-zero")
    return PolygonLoop((as_tuple(start), as_tuple(start + delta)), LoopKind.LINE)


def parallelogram(start: Any, side1: Any, side2: Any) -> PolygonLoop:
    """Parallelogram start -> start+side1 -> start+side1+side2 -> start+side2 -> start [m]."""
    start, side1, side2 = vector(start, "start"), vector(side1, "side1"), vector(side2, "side2")
    _same_size(start=start, side1=side1, side2=side2)
    if np.linalg.matrix_rank(np.vstack([side1, side2]), tol=1e-12) < 2:
        raise InvalidLoopError("parallelogram sides must be linearly independent")
    corners = [start, start + side1, start + side1 + side2, start + side2]
    return PolygonLoop(tuple(as_tuple(c) for c in corners), LoopKind.PARALLELOGRAM)


def rectangle(corner: Any, width: float, height: float) -> PolygonLoop:
    """Axis-aligned rectangle in the (x, y) plane from its lower-left ``corner`` [m].

    Traced corner -> +x by ``width`` [m] -> +y by ``height`` [m] -> back; extra coordinates
    of ``corner`` (z) stay constant.
    """
    corner = vector(corner, "corner")
    if not (np.isfinite(width) and np.isfinite(height) and width > 0 and height > 0):
        raise InvalidLoopError(f"rectangle sides must be positive, got {width} and {height}")
    ex, ey = np.zeros_like(corner), np.zeros_like(corner)
    ex[0], ey[1] = width, height
    corners = [corner, corner + ex, corner + ex + ey, corner + ey]
    return PolygonLoop(tuple(as_tuple(c) for c in corners), LoopKind.RECTANGLE)


def waypoints_csv(path: str | Path, close: bool = False) -> PolygonLoop:
    """Closed polygon through waypoints read from a CSV file, one point [m] per row.

    The file is UTF-8 text; a byte-order mark at its start (as spreadsheet programs write)
    is dropped. A header row of non-numbers is skipped. The last row must repeat the first
    (a closed path), unless ``close`` is True: then an open path is closed back to its first
    point.

    Raises:
        InvalidLoopError: no such file, a row that is not numeric or not finite, rows of
            different lengths, or an open path without ``close``.
    """
    path = Path(path)
    if not path.is_file():
        what = "is a directory, not a CSV file" if path.is_dir() else "not found"
        raise InvalidLoopError(f"waypoint CSV file {what}: {str(path)!r}")
    rows: list[list[float]] = []
    try:
        with path.open(newline="", encoding="utf-8-sig") as handle:
            for i, row in enumerate(csv.reader(handle)):
                cells = [c.strip() for c in row if c.strip()]
                if not cells:
                    continue
                try:
                    values = [float(c) for c in cells]
                except ValueError:
                    if i == 0 and not rows:
                        continue
                    raise InvalidLoopError(f"{path}: row {i + 1} is not numeric: {row!r}") from None
                if not all(np.isfinite(values)):
                    raise InvalidLoopError(f"{path}: row {i + 1} is not finite: {row!r}")
                rows.append(values)
    except UnicodeDecodeError:
        raise InvalidLoopError(f"{path}: not a text CSV file") from None
    if len({len(r) for r in rows}) > 1:
        raise InvalidLoopError(f"{path}: rows have different numbers of coordinates")
    if not rows:
        raise InvalidLoopError(f"{path}: no waypoints")
    if not close and not np.allclose(rows[0], rows[-1]):
        raise InvalidLoopError(
            f"{path}: the path is open (first row {rows[0]}, last row {rows[-1]}); repeat the "
            "first point as the last row, or close it back to the first point (close=True, "
            "--close on the command line)"
        )
    return PolygonLoop(tuple(tuple(r) for r in rows), LoopKind.CSV, source=str(path))
