"""A C²-periodic cubic spline through a Q-loop's nodes, in joint coordinates.

The nodes q_k of a band are mapped to joint coordinates p_k = p(q_0) + v_k, where
v_0 = 0 and v_k+1 = v_k + difference(q_k, q_k+1) [rad or m] (Pinocchio's ``difference``,
so a continuous joint, nq = 2, is unwrapped along the loop and never jumps by 2 pi). Each
coordinate is a periodic cubic spline in the loop parameter s [m] (scipy's
``CubicSpline(bc_type="periodic")``), continuous with its first and second derivatives at
the seam s = 0 = s_max. A continuous joint that winds w turns around the loop gets the
spline of p(s) - 2 pi w s / s_max plus that ramp back, periodic in every derivative.

Configurations are q(s) = integrate(neutral, p(s)); on one-dof joints the tangent
coordinates are exactly the joint angles, so p'(s) and p''(s) are the joint velocities and
accelerations per unit of s. :func:`smooth_loop` (in the native core) inserts band nodes (by
the band's own Newton step) where the spline strays from the X-loop by more than the solver's
tolerance; :func:`rik_pin.reference.spline.smooth_loop_reference` is its Python form.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from .._values import ArrayValue
from ..errors import SplineTrackingError
from ..kinematics import Arm, TaskMapKind
from ..loops import XLoop
from ..solver import BandOptions, QLoop

if TYPE_CHECKING:
    from .._native import SplineResult
from ..solver.native import (
    NativeUnavailableError,
    native_arm,
    native_loop,
    native_module,
    native_newton_options,
)

#: Points per spline segment of the fine grid on which tracking is checked.
CHECK_POINTS = 16


def joint_coordinates(arm: Arm, q: np.ndarray) -> np.ndarray:
    """Joint coordinates (K, nv) of consecutive configurations (K, nq), unwrapped along them.

    p_0 = difference(neutral, q_0) and p_k+1 = p_k + difference(q_k, q_k+1) [rad or m].
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    if arm.is_vector_space:  # difference(a, b) = b - a on every joint, exactly
        start = q[0] - arm.neutral()
        return np.vstack([start, start + np.cumsum(np.diff(q, axis=0), axis=0)])
    steps = [arm.difference(q[k], q[k + 1]) for k in range(len(q) - 1)]
    start = arm.difference(arm.neutral(), q[0])
    return np.vstack([start, start + np.cumsum(np.array(steps).reshape(-1, arm.nv), axis=0)])


def configurations_of(arm: Arm, p: np.ndarray) -> np.ndarray:
    """Configurations (N, nq) of joint coordinates (N, nv): integrate(neutral, p)."""
    p = np.atleast_2d(np.asarray(p, dtype=float))
    if arm.is_vector_space:
        return p.copy()
    neutral = arm.neutral()
    return np.array([arm.integrate(neutral, row) for row in p])


class PeriodicCubic:
    """A C²-periodic piecewise cubic through (x_k, y_k), y[-1] = y[0], evaluated vectorised.

    Breaks ``x`` and coefficients ``c`` (4, K-1, ...), highest power first, as scipy's
    ``CubicSpline(x, y, axis=0, bc_type="periodic")``, with its periodic extrapolation and its
    evaluation arithmetic (the same rounding).
    """

    __slots__ = ("c", "x")

    def __init__(self, x: np.ndarray, c: np.ndarray):
        self.x = x
        self.c = c

    @classmethod
    def through(cls, x: np.ndarray, y: np.ndarray) -> PeriodicCubic:
        """Scipy's coefficients through nodes x (K,) increasing and values y (K, ...).

        The refinement keeps scipy's slope solve: the pend5 out-and-back line is symmetric,
        its seam segments tie to rounding, and only scipy's own rounding keeps the nodes.
        """
        from scipy.interpolate import CubicSpline

        spline = CubicSpline(x, y, axis=0, bc_type="periodic")
        return cls(np.asarray(spline.x, dtype=float), np.asarray(spline.c, dtype=float))

    def local(self, k: np.ndarray, h: np.ndarray, order: int = 0) -> np.ndarray:
        """The derivative ``order`` (0, 1, 2) at h past break k, h and k of one shape."""
        # scipy's PPoly arithmetic, term by term: sum_j c[3 - j - order] h^j (j + order)! / j!
        h = h.reshape(h.shape + (1,) * (self.c.ndim - 2))
        out = np.zeros(np.shape(k) + self.c.shape[2:])
        z: np.ndarray | float = 1.0
        for j in range(4 - order):
            factor = 1.0
            for i in range(j + 1, j + order + 1):
                factor *= i
            out = out + self.c[3 - j - order][k] * z * factor
            z = z * h
        return out

    def __call__(self, s: np.ndarray | float, order: int = 0) -> np.ndarray:
        """Values at s (any shape), wrapped into [x_0, x_K) as scipy's periodic extrapolation."""
        s = np.asarray(s, dtype=float)
        x = self.x
        flat = x[0] + (s.ravel() - x[0]) % (x[-1] - x[0])
        k = np.clip(np.searchsorted(x, flat, side="right") - 1, 0, len(x) - 2)
        out = self.local(k, flat - x[k], order)
        return out.reshape(s.shape + self.c.shape[2:])


@dataclass(frozen=True, eq=False)
class PeriodicSpline(ArrayValue):
    """The C²-periodic cubic spline p(s) through nodes (s_k, p_k) of a closed loop.

    Attributes:
        s: node parameters (K,) [m], increasing from 0 to s_max.
        p: joint coordinates at the nodes (K, nv) [rad or m]; p[-1] - p[0] = ``winding``.
        winding: p(s_max) - p(0) per joint (0, or 2 pi times the turns of a continuous joint).
        joint_names: one name per coordinate.
    """

    s: np.ndarray
    p: np.ndarray
    winding: np.ndarray
    joint_names: tuple[str, ...]

    @classmethod
    def through(cls, s: np.ndarray, p: np.ndarray, joint_names: tuple[str, ...]) -> PeriodicSpline:
        """The spline through nodes (s, p); the closure gap p[-1] - p[0] is the winding."""
        s = np.asarray(s, dtype=float)
        p = np.asarray(p, dtype=float)
        return cls(s=s, p=p, winding=p[-1] - p[0], joint_names=tuple(joint_names))

    @property
    def s_max(self) -> float:
        """Loop parameter at the seam [m]."""
        return float(self.s[-1])

    @property
    def dof(self) -> int:
        """Number of joint coordinates."""
        return int(self.p.shape[1])

    @cached_property
    def _spline(self) -> PeriodicCubic:
        """The periodic part p(s) - ramp as a piecewise cubic (breaks ``x``, coefficients ``c``)."""
        ramp = np.outer(self.s / self.s_max, self.winding)
        return PeriodicCubic.through(self.s, self.p - ramp)

    def __call__(self, s: np.ndarray | float, order: int = 0) -> np.ndarray:
        """p(s) [rad], p'(s) [rad/m] or p''(s) [rad/m²] for ``order`` 0, 1, 2, s in [0, s_max]."""
        s_arr = np.asarray(s, dtype=float)
        out = self._spline(s_arr, order)
        if order == 0:
            return out + np.multiply.outer(s_arr / self.s_max, self.winding)
        if order == 1:
            return out + self.winding / self.s_max
        return out

    def configurations(self, arm: Arm, s: np.ndarray) -> np.ndarray:
        """Configurations q(s) = integrate(neutral, p(s)), shape (len(s), nq)."""
        return configurations_of(arm, self(np.atleast_1d(s)))

    def seam_gap(self) -> np.ndarray:
        """Largest |p^(j)(s_max) - p^(j)(0)| - winding for j = 0, 1, 2 (all ~1e-15 for C²)."""
        ends = np.array([0.0, self.s_max])
        gaps = []
        for order in range(3):
            value = self(ends, order)
            shift = self.winding if order == 0 else 0.0
            gaps.append(float(np.max(np.abs(value[1] - value[0] - shift))))
        return np.array(gaps)

    def tracking(
        self,
        arm: Arm,
        loop: XLoop,
        points: int = CHECK_POINTS,
    ) -> tuple[float, float]:
        """Largest tracking error ||k(q(s)) - x(s)|| [m] on ``points`` per segment, and its s."""
        errors, s_at = self.segment_errors(arm, loop, points)
        k = int(np.argmax(errors))
        return float(errors[k]), float(s_at[k])

    def segment_errors(
        self,
        arm: Arm,
        loop: XLoop,
        points: int = CHECK_POINTS,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Per segment: the largest tracking error [m] on ``points`` inner points, and its s."""
        errors, s_at, _ = _segment_check(arm, loop, self.s, self._spline, self.winding, points)
        return errors, s_at


def _segment_check(
    arm: Arm,
    loop: XLoop,
    s: np.ndarray,
    periodic: PeriodicCubic,
    winding: np.ndarray,
    points: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per segment: the worst tracking error [m] on ``points`` inner points, its s and p(s).

    Every segment's grid at once: p(s) from the segment's own cubic, one native FK batch.
    """
    ts = np.linspace(0.0, 1.0, points + 1)[1:-1]
    grid = s[:-1, None] + ts[None, :] * np.diff(s)[:, None]
    rows = np.broadcast_to(np.arange(len(s) - 1)[:, None], grid.shape)
    p = periodic.local(rows, grid - s[:-1, None]) + np.multiply.outer(grid / s[-1], winding)
    flat_p = p.reshape(-1, p.shape[-1])
    flat = grid.ravel()
    errors = tracking_errors(arm, configurations_of(arm, flat_p), _loop_points(loop, flat))
    errors = errors.reshape(grid.shape)
    k = np.argmax(errors, axis=1)
    at = np.arange(len(k))
    return errors[at, k], grid[at, k], p[at, k]


def _loop_points(loop: XLoop, s: np.ndarray) -> np.ndarray:
    """x(s) by the loop's native twin (the same points to ~1e-19), or in Python without one."""
    try:
        return np.asarray(native_loop(loop).point(np.ascontiguousarray(s)))
    except NativeUnavailableError:
        return np.asarray(loop.point(s))


def _log3_batch(R: np.ndarray) -> np.ndarray:
    """log3 of rotations (N, 3, 3), vectorised; rows within 1e-3 rad of pi by ``pin.log3``."""
    v = 0.5 * np.stack(
        [R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], axis=1
    )
    sin = np.sqrt(np.einsum("ni,ni->n", v, v))
    cos = 0.5 * (np.trace(R, axis1=1, axis2=2) - 1.0)
    theta = np.arctan2(sin, cos)
    small = theta < 1e-4
    factor = np.where(small, 1.0 + theta**2 / 6.0, theta / np.where(small, 1.0, sin))
    out = factor[:, None] * v
    near_pi = np.flatnonzero(theta > np.pi - 1e-3)
    if len(near_pi):
        import pinocchio as pin

        out[near_pi] = [np.asarray(pin.log3(R[i])) for i in near_pi]
    return out


def _residuals(
    arm: Arm, translations: np.ndarray, rotations: np.ndarray, targets: np.ndarray
) -> np.ndarray:
    """The task map's residuals, the pose map's log3 vectorised (its values to ~1e-16)."""
    if arm.kind is not TaskMapKind.POSE:
        return np.asarray(arm.task_map.residuals(translations, rotations, targets))
    wanted = targets[:, 3:].reshape(-1, 3, 3)
    logs = _log3_batch(wanted @ np.transpose(rotations, (0, 2, 1)))
    return np.hstack([targets[:, :3] - translations, arm.orientation_weight * logs])


def tracking_errors(arm: Arm, configurations: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """||residual|| [m] of each configuration against its target, FK in C++."""
    placements = native_module().fk_batch(native_arm(arm), np.ascontiguousarray(configurations), 1)
    residuals = _residuals(arm, np.array(placements.translations), placements.rotations, targets)
    return np.sqrt(np.einsum("ni,ni->n", residuals, residuals))


@dataclass(frozen=True, eq=False)
class SmoothLoop(ArrayValue):
    """A Q-loop's periodic spline, with the nodes that refinement added.

    Attributes:
        spline: the periodic spline through the refined nodes.
        q: configurations at the spline's nodes (K, nq); q[0] = q[-1] = q0.
        max_error: largest tracking error of the spline on the fine grid [m].
        s_at_max: where it is [m of s].
        inserted: nodes inserted beyond the band's own.
        limit_excess: how far [rad or m] the spline leaves the joints' position limits on the
            fine grid, at most (0 inside; the nodes are inside when the band kept the limits,
            the cubic between them may overshoot).
    """

    spline: PeriodicSpline
    q: np.ndarray
    max_error: float
    s_at_max: float
    inserted: int
    limit_excess: float = 0.0


def smooth_loop(
    arm: Arm,
    loop: XLoop,
    qloop: QLoop,
    options: BandOptions = BandOptions(),  # noqa: B008 - frozen, immutable
    points: int = CHECK_POINTS,
    max_inserted: int = 200,
) -> SmoothLoop:
    """The C²-periodic spline of a converged Q-loop, tracking the X-loop within tolerance.

    The native core checks the spline at ``points`` per segment and, while the largest
    error exceeds ``options.tolerance`` [m], inserts a node (the band's Newton step) at the
    worst s of every segment that is a local peak of the error; scipy's slope solve and
    numpy's evaluation are repeated operation by operation.
    :func:`rik_pin.reference.spline.smooth_loop_reference` is the same refinement in Python.

    Raises:
        SplineTrackingError: Newton fails at an inserted node, or ``max_inserted`` nodes do
            not bring the error within tolerance (the message gives the error and the s).
        NativeUnavailableError: the extension cannot be imported, or the loop has no native
            form.
    """
    result = smooth_loops(arm, loop, [qloop], options, points, max_inserted, threads=1)[0][0]
    if isinstance(result, SplineTrackingError):
        raise result
    return result


def smooth_loops(
    arm: Arm,
    loop: XLoop,
    qloops: list[QLoop] | tuple[QLoop, ...],
    options: BandOptions = BandOptions(),  # noqa: B008 - frozen, immutable
    points: int = CHECK_POINTS,
    max_inserted: int = 200,
    threads: int = 0,
) -> list[tuple[SmoothLoop | SplineTrackingError, float]]:
    """:func:`smooth_loop` of every Q-loop in one native call over ``threads`` (0: all cores).

    Returns, per Q-loop, its :class:`SmoothLoop` (or the :class:`SplineTrackingError` it
    would raise) and the seconds its refinement took.
    """
    qloops = list(qloops)
    module, twin_arm, twin_loop = native_module(), native_arm(arm), native_loop(loop)
    results: list[SplineResult] = module.smooth_loop_batch(
        twin_arm, twin_loop,
        [np.ascontiguousarray(q.s, dtype=float) for q in qloops],
        [np.ascontiguousarray(q.q, dtype=float) for q in qloops],
        float(options.tolerance), native_newton_options(options.newton), int(points),
        int(max_inserted), int(threads),
    )  # fmt: skip
    names = tuple(arm.joint_names)
    out: list[tuple[SmoothLoop | SplineTrackingError, float]] = []
    for r in results:
        if r.status is r.status.NEWTON_FAILED:
            out.append((SplineTrackingError(
                f"Newton did not reach x(s={r.fail_s:.6g}) while refining the periodic "
                f"spline (error {r.fail_value:.3g} m)"
            ), r.seconds))  # fmt: skip
            continue
        if r.status is r.status.EXHAUSTED:
            out.append((SplineTrackingError(
                f"the periodic spline strays {r.fail_value:.3g} m from the X-loop at "
                f"s = {r.fail_s:.6g} after {r.inserted} inserted nodes "
                f"(tolerance {options.tolerance:g} m)"
            ), r.seconds))  # fmt: skip
            continue
        start = time.perf_counter()
        s, p = r.s, r.p
        spline = PeriodicSpline(s=s, p=p, winding=p[-1] - p[0], joint_names=names)
        spline.__dict__["_spline"] = PeriodicCubic(s, r.coefs)  # the cubic checked
        smooth = SmoothLoop(spline, r.q, r.max_error, r.s_at_max, r.inserted, r.limit_excess)
        out.append((smooth, r.seconds + time.perf_counter() - start))
    return out
