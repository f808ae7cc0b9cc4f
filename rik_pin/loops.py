"""X-loops: closed task-space paths parametrised by arc length.

Every loop has ``point(s)`` for s in [0, s_max] (vectorised), ``tangent(s)`` (unit,
dx/ds), ``start`` = x(0) = x(s_max) and, when it is made of straight runs, the run
``directions`` (unit, up to sign) with their ``weights`` (fraction of arc length along each).
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from .errors import InvalidLoopError, UnknownLoopKindError

#: Loop kinds that :func:`make_loop` builds.
LOOP_KINDS = ("circle", "csv", "line", "parallelogram", "rectangle")


@dataclass(frozen=True)
class XLoop:
    """Base of every X-loop; subclasses give the geometry."""

    kind: str = field(init=False, default="")

    @property
    def dim(self) -> int:
        """Task-space dimension m."""
        return len(self.start)

    @property
    def start(self) -> np.ndarray:
        """x(0) = x(s_max) [m]."""
        return self.point(np.array([0.0]))[0]

    @property
    def s_max(self) -> float:  # pragma: no cover - overridden
        """Total arc length [m]."""
        raise NotImplementedError

    def point(self, s: np.ndarray) -> np.ndarray:  # pragma: no cover - overridden
        """Points x(s) [m], shape (len(s), m)."""
        raise NotImplementedError

    def tangent(self, s: np.ndarray) -> np.ndarray:  # pragma: no cover - overridden
        """Unit tangents dx/ds, shape (len(s), m)."""
        raise NotImplementedError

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

    def parameters(self) -> dict:  # pragma: no cover - overridden
        """JSON-ready parameters that rebuild this loop with :func:`make_loop`."""
        raise NotImplementedError

    def sampled(self, count: int = 400) -> dict:
        """The loop sampled at ``count`` + 1 points (s and x), JSON-ready."""
        s = np.linspace(0.0, self.s_max, count + 1)
        return {"s": s.tolist(), "x": self.point(s).tolist()}

    def describe(self, count: int = 400) -> dict:
        """Kind, parameters, arc length and a sampling of the loop, JSON-ready."""
        return {
            "kind": self.kind,
            "parameters": self.parameters(),
            "s_max": self.s_max,
            "directions": self.directions.tolist(),
            "weights": self.weights.tolist(),
            "sampled": self.sampled(count),
        }


@dataclass(frozen=True)
class PolygonLoop(XLoop):
    """Closed polygon through ``vertices`` (the first vertex is x(0)), at unit speed.

    An out-and-back line is the two-vertex polygon [x0, x0 + delta].
    """

    vertices: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    label: str = "polygon"
    params: tuple = ()

    def __post_init__(self):
        vertices = np.atleast_2d(np.asarray(self.vertices, dtype=float))
        if len(vertices) >= 2 and np.allclose(vertices[0], vertices[-1]):
            vertices = vertices[:-1]
        if len(vertices) < 2:
            raise InvalidLoopError("a polygon loop needs at least two distinct vertices")
        closed = np.vstack([vertices, vertices[:1]])
        edges = np.diff(closed, axis=0)
        lengths = np.linalg.norm(edges, axis=1)
        if np.any(lengths <= 1e-12):
            raise InvalidLoopError("a polygon loop has two equal consecutive vertices")
        object.__setattr__(self, "vertices", vertices)
        object.__setattr__(self, "kind", self.label)
        object.__setattr__(self, "_closed", closed)
        object.__setattr__(self, "_edges", edges)
        object.__setattr__(self, "_lengths", lengths)
        object.__setattr__(self, "_cumulative", np.concatenate([[0.0], np.cumsum(lengths)]))

    @property
    def s_max(self) -> float:
        """Perimeter [m]."""
        return float(self._cumulative[-1])

    def _edge_index(self, s: np.ndarray) -> np.ndarray:
        """Edge of each s (already clipped into [0, s_max])."""
        k = np.searchsorted(self._cumulative, s, side="right") - 1
        return np.minimum(np.maximum(k, 0), len(self._lengths) - 1)

    def point(self, s: np.ndarray) -> np.ndarray:
        """Points x(s) [m], shape (len(s), m); x(s_max) equals x(0) exactly."""
        s = np.minimum(np.maximum(np.atleast_1d(np.asarray(s, dtype=float)), 0.0), self.s_max)
        k = self._edge_index(s)
        t = (s - self._cumulative[k]) / self._lengths[k]
        out = self._closed[k] + t[:, None] * self._edges[k]
        out[s >= self.s_max] = self._closed[0]
        return out

    def tangent(self, s: np.ndarray) -> np.ndarray:
        """Unit tangents of the edge containing each s."""
        s = np.minimum(np.maximum(np.atleast_1d(np.asarray(s, dtype=float)), 0.0), self.s_max)
        k = self._edge_index(s)
        return self._edges[k] / self._lengths[k, None]

    @property
    def directions(self) -> np.ndarray:
        """Distinct edge directions up to sign, in order of first appearance."""
        return self._runs[0]

    @property
    def weights(self) -> np.ndarray:
        """Arc-length fraction of each of :attr:`directions`."""
        return self._runs[1]

    @cached_property
    def _runs(self) -> tuple[np.ndarray, np.ndarray]:
        units = self._edges / self._lengths[:, None]
        dirs: list[np.ndarray] = []
        totals: list[float] = []
        for u, length in zip(units, self._lengths, strict=True):
            for i, d in enumerate(dirs):
                if abs(abs(float(u @ d)) - 1.0) < 1e-9:
                    totals[i] += length
                    break
            else:
                dirs.append(u if _first_nonzero_positive(u) else -u)
                totals.append(float(length))
        return np.array(dirs), np.array(totals) / self.s_max

    def parameters(self) -> dict:
        """Parameters given to the constructor function, JSON-ready."""
        return dict(self.params) | {"vertices": self.vertices.tolist()}


def _first_nonzero_positive(u: np.ndarray) -> bool:
    nz = u[np.abs(u) > 1e-12]
    return bool(nz[0] > 0) if len(nz) else True


@dataclass(frozen=True)
class CircleLoop(XLoop):
    """Circle x(s) = c + r (cos(s/r) u + sin(s/r) v) with orthonormal u, v; x(0) = c + r u."""

    center: np.ndarray = field(default_factory=lambda: np.zeros(2))
    radius: float = 1.0
    u: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0]))
    v: np.ndarray = field(default_factory=lambda: np.array([0.0, 1.0]))

    def __post_init__(self):
        center = np.asarray(self.center, dtype=float)
        u = np.asarray(self.u, dtype=float)
        v = np.asarray(self.v, dtype=float)
        if self.radius <= 0:
            raise InvalidLoopError(f"circle radius must be positive, got {self.radius}")
        if not (u.shape == v.shape == center.shape):
            raise InvalidLoopError("circle center, u and v must have the same dimension")
        if abs(u @ u - 1) > 1e-9 or abs(v @ v - 1) > 1e-9 or abs(u @ v) > 1e-9:
            raise InvalidLoopError("circle axes u and v must be orthonormal")
        object.__setattr__(self, "center", center)
        object.__setattr__(self, "u", u)
        object.__setattr__(self, "v", v)
        object.__setattr__(self, "kind", "circle")

    @property
    def s_max(self) -> float:
        """Circumference 2 pi r [m]."""
        return float(2 * np.pi * self.radius)

    def point(self, s: np.ndarray) -> np.ndarray:
        """Points x(s) [m]; x(s_max) equals x(0) exactly."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        theta = np.where(s >= self.s_max, 0.0, s / self.radius)
        return self.center + self.radius * (
            np.cos(theta)[:, None] * self.u + np.sin(theta)[:, None] * self.v
        )

    def tangent(self, s: np.ndarray) -> np.ndarray:
        """Unit tangents -sin(s/r) u + cos(s/r) v."""
        theta = np.atleast_1d(np.asarray(s, dtype=float)) / self.radius
        return -np.sin(theta)[:, None] * self.u + np.cos(theta)[:, None] * self.v

    def parameters(self) -> dict:
        """Start, radius, center and axes u, v, JSON-ready."""
        return {
            "start": self.start.tolist(),
            "radius": self.radius,
            "center": self.center.tolist(),
            "u": self.u.tolist(),
            "v": self.v.tolist(),
        }


def _vec(x, name: str) -> np.ndarray:
    arr = np.asarray(x, dtype=float)
    if arr.ndim != 1 or len(arr) < 2:
        raise InvalidLoopError(f"{name} must be a vector of 2 or more coordinates, got {x!r}")
    return arr


def line(start, delta) -> PolygonLoop:
    """Out-and-back line: x(0) = start [m], x(s_max/2) = start + delta, back to start.

    s_max = 2 ||delta||.
    """
    start, delta = _vec(start, "start"), _vec(delta, "delta")
    if start.shape != delta.shape:
        raise InvalidLoopError("line start and delta must have the same dimension")
    if np.linalg.norm(delta) <= 0:
        raise InvalidLoopError("line delta must be non-zero")
    return PolygonLoop(
        vertices=np.array([start, start + delta]),
        label="line",
        params=(("start", start.tolist()), ("delta", delta.tolist())),
    )


def parallelogram(start, side1, side2) -> PolygonLoop:
    """Parallelogram start -> start+side1 -> start+side1+side2 -> start+side2 -> start [m]."""
    start, side1, side2 = _vec(start, "start"), _vec(side1, "side1"), _vec(side2, "side2")
    if not (start.shape == side1.shape == side2.shape):
        raise InvalidLoopError("parallelogram start and sides must have the same dimension")
    if np.linalg.matrix_rank(np.vstack([side1, side2]), tol=1e-12) < 2:
        raise InvalidLoopError("parallelogram sides must be linearly independent")
    loop = PolygonLoop(
        vertices=np.array([start, start + side1, start + side1 + side2, start + side2]),
        label="parallelogram",
        params=(("start", start.tolist()), ("side1", side1.tolist()), ("side2", side2.tolist())),
    )
    return loop


def rectangle(corner, width: float, height: float) -> PolygonLoop:
    """Axis-aligned rectangle in the (x, y) plane from its lower-left ``corner`` [m].

    Traced corner -> +x by ``width`` -> +y by ``height`` -> back; extra coordinates of
    ``corner`` (z) stay constant.
    """
    corner = _vec(corner, "corner")
    if width <= 0 or height <= 0:
        raise InvalidLoopError(f"rectangle sides must be positive, got {width} and {height}")
    ex = np.zeros_like(corner)
    ey = np.zeros_like(corner)
    ex[0], ey[1] = width, height
    return PolygonLoop(
        vertices=np.array([corner, corner + ex, corner + ex + ey, corner + ey]),
        label="rectangle",
        params=(("corner", corner.tolist()), ("width", float(width)), ("height", float(height))),
    )


def circle(start, radius: float, center=None) -> CircleLoop:
    """Circle through ``start`` [m] of ``radius`` [m] in the (x, y) plane, counter-clockwise.

    The center defaults to start - radius e_x; extra coordinates stay constant.
    """
    start = _vec(start, "start")
    u = np.zeros_like(start)
    v = np.zeros_like(start)
    if center is None:
        u[0], v[1] = 1.0, 1.0
        center = start - radius * u
    else:
        center = _vec(center, "center")
        offset = start - center
        if abs(np.linalg.norm(offset) - radius) > 1e-9:
            raise InvalidLoopError("circle start is not at distance radius from center")
        u = offset / radius
        v = np.zeros_like(start)
        v[0], v[1] = -u[1], u[0]
        if np.linalg.norm(v) < 1e-12:
            raise InvalidLoopError("circle start must differ from center in the (x, y) plane")
        v /= np.linalg.norm(v)
    return CircleLoop(center=center, radius=float(radius), u=u, v=v)


def waypoints_csv(path: str | Path) -> PolygonLoop:
    """Closed polygon through waypoints read from a CSV file, one point [m] per row.

    A header row of non-numbers is skipped; the loop closes back to the first point.
    """
    path = Path(path)
    if not path.is_file():
        raise InvalidLoopError(f"waypoint CSV file not found: {str(path)!r}")
    rows = []
    with path.open(newline="") as handle:
        for i, row in enumerate(csv.reader(handle)):
            cells = [c.strip() for c in row if c.strip()]
            if not cells:
                continue
            try:
                rows.append([float(c) for c in cells])
            except ValueError:
                if i == 0 and not rows:
                    continue
                raise InvalidLoopError(f"{path}: row {i + 1} is not numeric: {row!r}") from None
    if len({len(r) for r in rows}) > 1:
        raise InvalidLoopError(f"{path}: rows have different numbers of coordinates")
    return PolygonLoop(vertices=np.array(rows), label="csv", params=(("path", str(path)),))


def make_loop(kind: str, **parameters) -> XLoop:
    """Build a loop of ``kind`` (one of :data:`LOOP_KINDS`) from keyword parameters.

    Raises:
        UnknownLoopKindError: ``kind`` is not one of :data:`LOOP_KINDS`.

    """
    builders = {
        "line": line,
        "rectangle": rectangle,
        "parallelogram": parallelogram,
        "circle": circle,
        "csv": waypoints_csv,
    }
    if kind.startswith("pose-") and "position" in parameters:
        keyframes = list(
            zip(parameters["keyframe_s"], parameters["keyframe_rotations"], strict=True)
        )
        position = make_loop(parameters["position_kind"], **parameters["position"])
        return pose_loop(
            position,
            np.array(keyframes[0][1]),
            parameters["orientation_weight"],
            [(s, np.array(r)) for s, r in keyframes[1:]],
        )
    if kind not in builders:
        raise UnknownLoopKindError(kind, LOOP_KINDS)
    if kind in ("line", "rectangle", "parallelogram", "csv") and "vertices" in parameters:
        # a saved polygon is rebuilt from its vertices, whatever built it
        vertices = parameters.pop("vertices")
        return PolygonLoop(
            vertices=np.array(vertices), label=kind, params=tuple(parameters.items())
        )
    if kind == "circle" and "u" in parameters:
        return CircleLoop(
            center=np.array(parameters["center"]),
            radius=float(parameters["radius"]),
            u=np.array(parameters["u"]),
            v=np.array(parameters["v"]),
        )
    return builders[kind](**parameters)


@dataclass(frozen=True)
class PoseLoop(XLoop):
    """A position loop with an orientation: fixed, or following closed keyframes.

    Points are 12-vectors (position [m], rotation row by row), the targets of the ``pose``
    task map. The arc length s is the position loop's. Between keyframes (s_k, R_k) the
    orientation turns along the geodesic R(s) = R_k exp(t log(R_k^T R_k+1)); after the last
    keyframe it returns to the first at s_max. Tangents are (dp/ds, w omega) with omega the
    world angular rate [rad/m] and w = ``orientation_weight`` [m/rad], which must equal the
    arm's so that tangents live in the task Jacobian's units.
    """

    position: XLoop = field(default_factory=lambda: line([0.0, 0.0, 0.0], [0.1, 0.0, 0.0]))
    keyframe_s: tuple[float, ...] = (0.0,)
    keyframe_rotations: tuple[tuple[float, ...], ...] = ((1, 0, 0, 0, 1, 0, 0, 0, 1),)
    orientation_weight: float = 0.1

    def __post_init__(self):
        if self.position.dim != 3:
            raise InvalidLoopError(
                f"a pose loop needs a 3-D position loop, got {self.position.dim}-D"
            )
        s = np.asarray(self.keyframe_s, dtype=float)
        if len(s) != len(self.keyframe_rotations) or len(s) == 0 or s[0] != 0.0:
            raise InvalidLoopError("pose keyframes need one rotation per s, the first at s = 0")
        if np.any(np.diff(s) <= 0) or s[-1] >= self.position.s_max:
            raise InvalidLoopError("pose keyframe s must increase strictly and stay below s_max")
        rotations = np.array(self.keyframe_rotations, dtype=float).reshape(-1, 3, 3)
        for R in rotations:
            if np.abs(R @ R.T - np.eye(3)).max() > 1e-9 or np.linalg.det(R) < 0:
                raise InvalidLoopError("pose keyframe rotations must be rotation matrices")
        object.__setattr__(self, "kind", f"pose-{self.position.kind}")
        closed_s = np.append(s, self.position.s_max)
        closed_r = np.concatenate([rotations, rotations[:1]])
        logs = np.array([_log3(closed_r[k].T @ closed_r[k + 1]) for k in range(len(s))])
        object.__setattr__(self, "_s", closed_s)
        object.__setattr__(self, "_rotations", closed_r)
        object.__setattr__(self, "_logs", logs)

    @property
    def s_max(self) -> float:
        """The position loop's arc length [m]."""
        return self.position.s_max

    @property
    def fixed_orientation(self) -> bool:
        """Whether the orientation never changes."""
        return len(self.keyframe_s) == 1

    def _segment(self, s: np.ndarray):
        s = np.clip(np.atleast_1d(np.asarray(s, dtype=float)), 0.0, self.s_max)
        k = np.clip(np.searchsorted(self._s, s, side="right") - 1, 0, len(self._logs) - 1)
        t = (s - self._s[k]) / (self._s[k + 1] - self._s[k])
        return s, k, t

    def rotation(self, s: np.ndarray) -> np.ndarray:
        """Orientations R(s), shape (len(s), 3, 3)."""
        s, k, t = self._segment(s)
        out = np.array(
            [self._rotations[ki] @ _exp3(ti * self._logs[ki]) for ki, ti in zip(k, t, strict=True)]
        )
        out[s >= self.s_max] = self._rotations[0]
        return out

    def point(self, s: np.ndarray) -> np.ndarray:
        """Targets (len(s), 12): position, then rotation row by row; x(s_max) = x(0) exactly."""
        positions = self.position.point(s)
        return np.hstack([positions, self.rotation(s).reshape(len(positions), 9)])

    def tangent(self, s: np.ndarray) -> np.ndarray:
        """(dp/ds, w omega) for each s, shape (len(s), 6)."""
        s_arr, k, _ = self._segment(s)
        rotations = self.rotation(s_arr)
        rates = np.array(
            [
                R @ self._logs[ki] / (self._s[ki + 1] - self._s[ki])
                for R, ki in zip(rotations, k, strict=True)
            ]
        )
        return np.hstack([self.position.tangent(s_arr), self.orientation_weight * rates])

    @property
    def directions(self) -> np.ndarray:
        """Position run directions padded with zero rotation (fixed orientation only)."""
        if not self.fixed_orientation or not len(self.position.directions):
            return np.zeros((0, 6))
        return np.hstack([self.position.directions, np.zeros((len(self.position.directions), 3))])

    @property
    def weights(self) -> np.ndarray:
        """The position loop's weights (if the orientation is fixed)."""
        return self.position.weights if len(self.directions) else np.zeros(0)

    @cached_property
    def farthest_s(self) -> float:
        """The position loop's farthest point from x(0)."""
        return self.position.farthest_s

    def parameters(self) -> dict:
        """The position loop's kind and parameters, and the orientation keyframes."""
        return {
            "position_kind": self.position.kind,
            "position": self.position.parameters(),
            "keyframe_s": list(self.keyframe_s),
            "keyframe_rotations": [list(r) for r in self.keyframe_rotations],
            "orientation_weight": self.orientation_weight,
        }


def _log3(R: np.ndarray) -> np.ndarray:
    import pinocchio as pin

    return np.asarray(pin.log3(R))


def _exp3(w: np.ndarray) -> np.ndarray:
    import pinocchio as pin

    return np.asarray(pin.exp3(w))


def pose_loop(
    position: XLoop,
    rotation: np.ndarray,
    orientation_weight: float,
    keyframes: Sequence[tuple[float, np.ndarray]] = (),
) -> PoseLoop:
    """A pose loop: ``position`` with the fixed ``rotation``, or with orientation keyframes.

    Args:
        position: 3-D position loop.
        rotation: orientation at s = 0 (3 x 3).
        orientation_weight: the arm's w [m/rad].
        keyframes: further (s [m], rotation) pairs after s = 0; the orientation returns to
            ``rotation`` at s_max.
    """
    s = [0.0] + [float(k[0]) for k in keyframes]
    rotations = [tuple(np.asarray(rotation, dtype=float).ravel())]
    rotations += [tuple(np.asarray(k[1], dtype=float).ravel()) for k in keyframes]
    return PoseLoop(
        position=position,
        keyframe_s=tuple(s),
        keyframe_rotations=tuple(rotations),
        orientation_weight=float(orientation_weight),
    )


#: Loop kinds that :func:`tool_frame_loop` builds.
RELATIVE_KINDS = ("circle", "line", "parallelogram", "rectangle")


def tool_frame_loop(
    kind: str,
    position: np.ndarray,
    rotation: np.ndarray,
    task: str,
    orientation_weight: float = 0.1,
    **parameters,
) -> XLoop:
    """A loop given in the tool's frame, starting at the tool's position.

    Coordinates of ``parameters`` are along the tool's x and y axes (and z for 3-D sides):
    ``line(delta)``, ``rectangle(width, height)`` (in the tool's x-y plane),
    ``parallelogram(side1, side2)``, ``circle(radius)`` (in the tool's x-y plane, centre at
    -radius along tool x). For the ``xy`` task map the tool axes are those of its heading in
    the plane; for ``pose`` the orientation is held at ``rotation``.

    Raises:
        UnknownLoopKindError: ``kind`` is not one of :data:`RELATIVE_KINDS`.
    """
    if kind not in RELATIVE_KINDS:
        raise UnknownLoopKindError(kind, RELATIVE_KINDS)
    position = np.asarray(position, dtype=float)
    rotation = np.asarray(rotation, dtype=float)
    if task == "xy":
        heading = np.arctan2(rotation[1, 0], rotation[0, 0])
        axes = np.array([[np.cos(heading), -np.sin(heading)], [np.sin(heading), np.cos(heading)]])
        origin = position[:2]
    else:
        axes, origin = rotation, position[:3]
    dim = len(origin)

    def world(local) -> np.ndarray:
        local = (
            np.zeros(dim) + np.concatenate([np.asarray(local, dtype=float), np.zeros(dim)])[:dim]
        )
        return axes @ local

    if kind == "line":
        base = line(origin, world(parameters["delta"]))
    elif kind == "rectangle":
        a, b = float(parameters["width"]), float(parameters["height"])
        if a <= 0 or b <= 0:
            raise InvalidLoopError(f"rectangle sides must be positive, got {a} and {b}")
        base = parallelogram(origin, world([a, 0.0]), world([0.0, b]))
        base = PolygonLoop(
            vertices=base.vertices, label="rectangle", params=(("width", a), ("height", b))
        )
    elif kind == "parallelogram":
        base = parallelogram(origin, world(parameters["side1"]), world(parameters["side2"]))
    else:
        radius = float(parameters["radius"])
        if radius <= 0:
            raise InvalidLoopError(f"circle radius must be positive, got {radius}")
        u, v = world([1.0, 0.0]), world([0.0, 1.0])
        base = CircleLoop(center=origin - radius * u, radius=radius, u=u, v=v)
    if task != "pose":
        return base
    return pose_loop(base, rotation, orientation_weight)
