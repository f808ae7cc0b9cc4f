"""Circles x(s) = c + r (cos(s/r) u + sin(s/r) v), parametrised by arc length."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InvalidLoopError
from .base import LoopKind, XLoop, as_tuple, number_text, point_text
from .polygon import vector


@dataclass(frozen=True)
class CircleLoop(XLoop):
    """Circle of ``radius`` [m] about ``center`` [m] in the plane of orthonormal ``u``, ``v``.

    x(0) = center + radius u; the circle turns from u towards v.
    """

    center: tuple[float, ...]
    radius: float
    u: tuple[float, ...]
    v: tuple[float, ...]

    def __post_init__(self) -> None:
        center, u, v = (np.asarray(x, dtype=float) for x in (self.center, self.u, self.v))
        if not (np.isfinite(self.radius) and self.radius > 0):
            raise InvalidLoopError(f"circle radius must be positive, got {self.radius}")
        if not (u.shape == v.shape == center.shape) or center.ndim != 1:
            raise InvalidLoopError("circle center, u and v must be vectors of the same dimension")
        if abs(u @ u - 1) > 1e-9 or abs(v @ v - 1) > 1e-9 or abs(u @ v) > 1e-9:
            raise InvalidLoopError("circle axes u and v must be orthonormal")
        for name, value in (("center", center), ("u", u), ("v", v)):
            object.__setattr__(self, name, as_tuple(value))
        object.__setattr__(self, "radius", float(self.radius))

    @property
    def kind(self) -> LoopKind:
        """``circle``."""
        return LoopKind.CIRCLE

    @property
    def s_max(self) -> float:
        """Circumference 2 pi r [m]."""
        return float(2 * np.pi * self.radius)

    def point(self, s: np.ndarray | float) -> np.ndarray:
        """Points x(s) [m]; x(s_max) equals x(0) exactly."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        theta = np.where(s >= self.s_max, 0.0, s / self.radius)
        u, v = np.array(self.u), np.array(self.v)
        return np.array(self.center) + self.radius * (
            np.cos(theta)[:, None] * u + np.sin(theta)[:, None] * v
        )

    def tangent(self, s: np.ndarray | float) -> np.ndarray:
        """Unit tangents -sin(s/r) u + cos(s/r) v."""
        theta = np.atleast_1d(np.asarray(s, dtype=float)) / self.radius
        return -np.sin(theta)[:, None] * np.array(self.u) + np.cos(theta)[:, None] * np.array(
            self.v
        )

    def outline(self) -> str:
        """``circle of radius 0.05 m about C in the x-y plane, from P``.

        The plane is named by its axes u, v when they are not coordinate axes.
        """
        axes = [_axis_name(self.u), _axis_name(self.v)]
        if None not in axes:
            plane = f"in the {axes[0]}-{axes[1]} plane"
        else:
            plane = f"in the plane of u = {point_text(self.u)} and v = {point_text(self.v)}"
        return (
            f"circle of radius {number_text(self.radius)} m about {point_text(self.center)} "
            f"{plane}, from {point_text(self.start)}"
        )

    def parameters(self) -> dict[str, Any]:
        """Start, radius, center and axes u, v, JSON-ready."""
        return {
            "start": self.start.tolist(),
            "radius": self.radius,
            "center": list(self.center),
            "u": list(self.u),
            "v": list(self.v),
        }


def _axis_name(vector: tuple[float, ...]) -> str | None:
    """``x``, ``-y``, ... for a (signed) coordinate axis of up to 3-D space, else None."""
    v = np.asarray(vector, dtype=float)
    i = int(np.argmax(np.abs(v)))
    if len(v) > 3 or abs(abs(v[i]) - 1.0) > 1e-9:
        return None
    return ("-" if v[i] < 0 else "") + "xyz"[i]


def circle(start: Any, radius: float, center: Any = None) -> CircleLoop:
    """Circle through ``start`` [m] of ``radius`` [m] in the (x, y) plane, counter-clockwise.

    The center defaults to start - radius e_x; extra coordinates stay constant.
    """
    start = vector(start, "start")
    if not (np.isfinite(radius) and radius > 0):
        raise InvalidLoopError(f"circle radius must be positive, got {radius}")
    u, v = np.zeros_like(start), np.zeros_like(start)
    if center is None:
        u[0], v[1] = 1.0, 1.0
        return CircleLoop(as_tuple(start - radius * u), float(radius), as_tuple(u), as_tuple(v))
    c = vector(center, "center")
    offset = start - c
    if abs(np.linalg.norm(offset) - radius) > 1e-9:
        raise InvalidLoopError("circle start is not at distance radius from center")
    u = offset / radius
    v[0], v[1] = -u[1], u[0]
    if np.linalg.norm(v) < 1e-12:
        raise InvalidLoopError("circle start must differ from center in the (x, y) plane")
    return CircleLoop(as_tuple(c), float(radius), as_tuple(u), as_tuple(v / np.linalg.norm(v)))
