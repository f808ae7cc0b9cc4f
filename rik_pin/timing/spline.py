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
accelerations per unit of s. :func:`smooth_loop` inserts band nodes (by the band's own Newton
step) where the spline strays from the X-loop by more than the solver's tolerance.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from .._values import ArrayValue
from ..errors import SplineTrackingError
from ..kinematics import Arm
from ..loops import XLoop
from ..solver import BandOptions, QLoop
from ..solver.native import native_arm, native_module, native_newton_options

if TYPE_CHECKING:
    from scipy.interpolate import CubicSpline

#: Points per spline segment of the fine grid on which tracking is checked.
CHECK_POINTS = 16


def joint_coordinates(arm: Arm, q: np.ndarray) -> np.ndarray:
    """Joint coordinates (K, nv) of consecutive configurations (K, nq), unwrapped along them.

    p_0 = difference(neutral, q_0) and p_k+1 = p_k + difference(q_k, q_k+1) [rad or m].
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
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
    def _spline(self) -> CubicSpline:
        from scipy.interpolate import CubicSpline  # scipy.interpolate only when a loop is timed

        ramp = np.outer(self.s / self.s_max, self.winding)
        return CubicSpline(self.s, self.p - ramp, axis=0, bc_type="periodic")

    def __call__(self, s: np.ndarray | float, order: int = 0) -> np.ndarray:
        """p(s) [rad], p'(s) [rad/m] or p''(s) [rad/m²] for ``order`` 0, 1, 2, s in [0, s_max]."""
        s_arr = np.asarray(s, dtype=float)
        out = np.asarray(self._spline(s_arr, order))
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
        ts = np.linspace(0.0, 1.0, points + 1)[1:-1]
        grid = (self.s[:-1, None] + ts[None, :] * np.diff(self.s)[:, None]).ravel()
        errors = tracking_errors(arm, self.configurations(arm, grid), loop.point(grid))
        errors = errors.reshape(len(self.s) - 1, len(ts))
        k = np.argmax(errors, axis=1)
        rows = np.arange(len(k))
        return errors[rows, k], grid.reshape(errors.shape)[rows, k]


def tracking_errors(arm: Arm, configurations: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """||residual|| [m] of each configuration against its target, FK in C++."""
    translations, rotations = native_module().fk_batch(native_arm(arm), configurations, 1)
    residuals = arm.task_map.residuals(np.asarray(translations), np.asarray(rotations), targets)
    return np.sqrt(np.einsum("ni,ni->n", residuals, residuals))


def _newton(
    arm: Arm,
    starts: np.ndarray,
    targets: np.ndarray,
    options: BandOptions,
    anchors: tuple[np.ndarray, np.ndarray],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    out = native_module().newton_batch(
        native_arm(arm), starts, np.ascontiguousarray(targets), [*anchors],
        native_newton_options(options.newton), 1,
    )  # fmt: skip
    return np.asarray(out[0]), np.asarray(out[1], dtype=bool), np.asarray(out[2])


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

    While the largest error on the fine grid (``points`` per segment) exceeds
    ``options.tolerance`` [m], every segment whose error does gets a node at its worst s:
    Newton (eq. 5, the band's step, anchored at the segment's nodes) from the spline's
    configuration there (only segments whose error is no smaller than their neighbours'
    are split in one pass: the spline is global, and a node near a corner of the X-loop
    mends the segments around it too). The native core runs those Newton steps.

    Raises:
        SplineTrackingError: Newton fails at an inserted node, or ``max_inserted`` nodes do not
            bring the error within tolerance (the message gives the error and the s).
    """
    s = list(np.asarray(qloop.s, dtype=float))
    q = [np.asarray(row, dtype=float) for row in qloop.q]
    names = tuple(arm.joint_names)
    inserted = 0
    while True:
        spline = PeriodicSpline.through(np.array(s), joint_coordinates(arm, np.array(q)), names)
        errors, s_at = spline.segment_errors(arm, loop, points)
        worst = int(np.argmax(errors))
        if errors[worst] <= options.tolerance:
            return SmoothLoop(
                spline, np.array(q), float(errors[worst]), float(s_at[worst]), inserted,
                limit_excess(arm, spline, points),
            )  # fmt: skip
        if inserted >= max_inserted:
            raise SplineTrackingError(
                f"the periodic spline strays {errors[worst]:.3g} m from the X-loop at "
                f"s = {s_at[worst]:.6g} after {inserted} inserted nodes "
                f"(tolerance {options.tolerance:g} m)"
            )
        bad = _peaks(errors, options.tolerance)
        starts = spline.configurations(arm, s_at[bad])
        q_nodes = np.array(q)
        anchors = (q_nodes[bad], q_nodes[bad + 1])
        found, converged, residual = _newton(arm, starts, loop.point(s_at[bad]), options, anchors)
        if not np.all(converged):
            k = int(np.argmin(converged))
            raise SplineTrackingError(
                f"Newton did not reach x(s={s_at[bad][k]:.6g}) while refining the periodic "
                f"spline (error {residual[k]:.3g} m)"
            )
        for j, s_star, q_star in reversed(list(zip(bad, s_at[bad], found, strict=True))):
            s.insert(int(j) + 1, float(s_star))
            q.insert(int(j) + 1, np.asarray(q_star))
            inserted += 1


def limit_excess(arm: Arm, spline: PeriodicSpline, points: int = CHECK_POINTS) -> float:
    """Largest excess [rad or m] of a bounded joint beyond its position limits.

    Evaluated along the spline on ``points`` per segment; 0 if the spline stays inside.
    """
    limits = arm.limits
    if len(limits.q_index) == 0:
        return 0.0
    ts = np.linspace(0.0, 1.0, points + 1)[:-1]
    grid = (spline.s[:-1, None] + ts[None, :] * np.diff(spline.s)[:, None]).ravel()
    q = spline.configurations(arm, grid)[:, limits.q_index]
    i = limits.q_index
    excess = np.maximum(limits.lower[i] - q, q - limits.upper[i])
    return float(max(0.0, np.max(excess)))


def _peaks(errors: np.ndarray, tolerance: float) -> np.ndarray:
    """Segments above ``tolerance`` whose error is no smaller than either neighbour's (cyclic)."""
    before, after = np.roll(errors, 1), np.roll(errors, -1)
    return np.flatnonzero((errors > tolerance) & (errors >= before) & (errors >= after))
