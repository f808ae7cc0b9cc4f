"""The periodic spline's refinement in Python: the readable form of the native refinement.

:func:`rik_pin.timing.smooth_loop` refines a Q-loop's spline in C++ (``smooth_loop_batch``);
:func:`smooth_loop_reference` runs the same algorithm with Pinocchio's Python kinematics, the
X-loop's own ``point`` and the Python batched Newton (:func:`.newton.newton_solve_batch`), for
the tests that compare the two.
"""

from __future__ import annotations

import numpy as np

from ..errors import SplineTrackingError
from ..kinematics import Arm
from ..loops import XLoop
from ..solver import BandOptions, QLoop
from ..timing.spline import (
    CHECK_POINTS,
    PeriodicSpline,
    SmoothLoop,
    configurations_of,
    joint_coordinates,
)
from .newton import newton_solve_batch


def smooth_loop_reference(
    arm: Arm,
    loop: XLoop,
    qloop: QLoop,
    options: BandOptions = BandOptions(),  # noqa: B008 - frozen, immutable
    points: int = CHECK_POINTS,
    max_inserted: int = 200,
) -> SmoothLoop:
    """The C²-periodic spline of a converged Q-loop, refined until it tracks the X-loop.

    Each round takes the nodes' joint coordinates (:func:`~rik_pin.timing.joint_coordinates`),
    the periodic spline through them (scipy's slope solve) and its tracking error
    ||k(q(s)) - x(s)|| [m] at the ``points`` - 1 inner points of every segment. Once the
    largest error is within ``options.tolerance`` [m] the spline is returned. Otherwise
    every segment whose worst error exceeds the tolerance and is no smaller than either
    neighbour's (cyclically: the spline is global, and a node near a corner of the X-loop
    mends the segments around it too) gets a node at its worst s: Newton (eq. 5, the band's
    step, anchored at the segment's two nodes) from the spline's configuration there.

    Raises:
        SplineTrackingError: Newton fails at an inserted node, or ``max_inserted`` nodes do not
            bring the error within tolerance (the message gives the error and the s).
    """
    s = list(np.asarray(qloop.s, dtype=float))
    q = [np.asarray(row, dtype=float) for row in qloop.q]
    names = tuple(arm.joint_names)
    ts = np.linspace(0.0, 1.0, points + 1)[1:-1]
    inserted = 0
    while True:
        nodes, q_nodes = np.array(s), np.array(q)
        spline = PeriodicSpline.through(nodes, joint_coordinates(arm, q_nodes), names)
        grid = nodes[:-1, None] + ts[None, :] * np.diff(nodes)[:, None]
        p_grid = spline(grid)
        configurations = configurations_of(arm, p_grid.reshape(-1, spline.dof))
        errors = arm.tracking_errors(configurations, loop.point(grid.ravel()))
        errors = errors.reshape(grid.shape)
        rows, worst = np.arange(len(grid)), np.argmax(errors, axis=1)
        error, s_at, p_at = errors[rows, worst], grid[rows, worst], p_grid[rows, worst]
        top = int(np.argmax(error))
        if error[top] <= options.tolerance:
            return SmoothLoop(
                spline, q_nodes, float(error[top]), float(s_at[top]), inserted,
                limit_excess(arm, spline, points),
            )  # fmt: skip
        if inserted >= max_inserted:
            raise SplineTrackingError(
                f"the periodic spline strays {error[top]:.3g} m from the X-loop at "
                f"s = {s_at[top]:.6g} after {inserted} inserted nodes "
                f"(tolerance {options.tolerance:g} m)"
            )
        bad = _peaks(error, options.tolerance)
        found, converged, residual = newton_solve_batch(
            arm, configurations_of(arm, p_at[bad]), loop.point(s_at[bad]), options.newton,
            (q_nodes[bad], q_nodes[bad + 1]),
        )  # fmt: skip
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
