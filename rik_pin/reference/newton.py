"""Batched Newton (eq. 5) in Python: the readable form of ``native/src/newton.cpp``'s batch.

:func:`rik_pin.solver.newton_batch` runs N Newton runs in C++; :func:`newton_solve_batch`
runs the same iteration with numpy's batched linear algebra, one step formula
(:func:`rik_pin.solver.null_space_step`) shared with the single run
(:func:`rik_pin.solver.newton_solve`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..kinematics import Arm
from ..solver import NewtonOptions, anchor_gradient, newton_solve, null_space_step


def pseudo_inverse_batch(J: np.ndarray, damping: float = 0.0) -> np.ndarray:
    """J# of stacked Jacobians (N, m, nv) -> (N, nv, m), by batched solves of J J^T."""
    JJt = J @ np.transpose(J, (0, 2, 1)) + np.eye(J.shape[1]) * damping**2
    return np.transpose(np.linalg.solve(JJt, J), (0, 2, 1))


def newton_solve_batch(
    arm: Arm,
    q_start: np.ndarray,
    x_target: np.ndarray,
    options: NewtonOptions = NewtonOptions(),  # noqa: B008 - frozen, immutable
    anchors: Sequence[np.ndarray] = (),
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`newton_solve` for N starts at once, with batched kinematics and linear algebra.

    Each run follows the iteration of :func:`newton_solve` (a run stops changing once its
    error is below the tolerance), so the results agree with N single calls up to rounding.
    With joint limits (an active set per run) it runs :func:`newton_solve` once per start.

    Args:
        arm: the arm.
        q_start: starts (N, nq).
        x_target: one target vector for all, or one per start (N, target_size) [m].
        options: Newton options.
        anchors: anchor configurations of f, each (N, nq).

    Returns:
        Final configurations (N, nq), convergence mask (N,), final errors (N,) [m].
    """
    Q = np.array(np.atleast_2d(q_start), dtype=float)
    n = len(Q)
    targets = np.broadcast_to(np.asarray(x_target, dtype=float), (n, arm.target_size))
    anchor_rows = [np.asarray(a, dtype=float) for a in anchors]
    if options.joint_limits:
        results = [
            newton_solve(arm, Q[i], targets[i], options, [a[i] for a in anchor_rows])
            for i in range(n)
        ]
        return (
            np.array([r.q for r in results]).reshape(n, arm.nq),
            np.array([r.converged for r in results], dtype=bool),
            np.array([r.error for r in results], dtype=float),
        )
    active = np.ones(n, dtype=bool)
    converged = np.zeros(n, dtype=bool)
    errors = np.full(n, np.inf)
    eta = options.eta
    for iteration in range(options.max_iterations + 1):
        index = np.flatnonzero(active)
        if len(index) == 0:
            break
        E, J = arm.residuals_jacobians_batch(Q[index], targets[index])
        norms = np.sqrt(np.einsum("ni,ni->n", E, E))
        errors[index] = norms
        done = norms < options.tolerance
        converged[index[done]] = True
        active[index[done]] = False
        if iteration == options.max_iterations:
            break
        keep = ~done
        index, J, E = index[keep], J[keep], E[keep]
        if len(index) == 0:
            break
        use_anchors = bool(anchor_rows) and eta > 0.0
        grad = (
            anchor_gradient(arm, Q[index], [a[index] for a in anchor_rows]) if use_anchors else None
        )
        dq = null_space_step(J, pseudo_inverse_batch(J, options.damping), E, grad, eta, options)
        if use_anchors:
            eta *= options.eta_decay
        finite = np.all(np.isfinite(dq), axis=1)
        active[index[~finite]] = False
        rows = index[finite]
        if arm.is_vector_space:
            Q[rows] += dq[finite]
        else:
            Q[rows] = [arm.integrate(q, v) for q, v in zip(Q[rows], dq[finite], strict=True)]
    return Q, converged, errors
