"""Newton's method for k(q) = x with optimisation in the null space of J (eq. 5 of the paper).

One iteration is

    dq = xi J#(q) (x - k(q)) - eta_i (I - J# J) grad f(q),    q <- integrate(q, dq)

with J# = J^T (J J^T + lambda^2 I)^-1 (lambda = ``damping``; 0 gives the paper's
pseudo-inverse), f(q) = ||q - q1|| + ||q - q2|| for two anchor configurations (the band's
neighbours), and eta_i = eta * eta_decay**i. The step norm can be capped (``max_step``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .robot import Arm


@dataclass(frozen=True)
class NewtonOptions:
    """Options of one Newton run.

    Attributes:
        tolerance: stop when ||x - k(q)|| drops below this [m] (the paper's delta).
        max_iterations: give up after this many iterations.
        xi: gain of the task-space step [-]; 1 is the plain Newton step.
        eta: initial gain of the null-space step [rad per unit gradient]; f's gradient has
            norm <= 2, so one null-space step moves at most 2 eta [rad].
        eta_decay: eta_i = eta * eta_decay**i, so the null-space term fades and the task
            error can reach ``tolerance`` [-].
        max_step: cap on ||dq|| per iteration [rad]; ``None`` for no cap (the paper's step).
        damping: lambda of the damped pseudo-inverse [m]; keeps J# finite at singularities.

    """

    tolerance: float = 1e-10
    max_iterations: int = 100
    xi: float = 1.0
    eta: float = 0.1
    eta_decay: float = 0.5
    max_step: float | None = 0.25
    damping: float = 1e-9
    joint_limits: bool = True


class NewtonResult(NamedTuple):
    """Outcome of one Newton run: final configuration, success, iterations and error [m]."""

    q: np.ndarray
    converged: bool
    iterations: int
    error: float


def pseudo_inverse(J: np.ndarray, damping: float = 0.0) -> np.ndarray:
    """J# = J^T (J J^T + damping^2 I)^-1, shape (nv, m).

    For m <= 3 the symmetric m x m inverse is taken in closed form (adjugate over
    determinant), which is several times faster than a LAPACK call at this size; a
    (near-)singular J J^T, or m > 3, goes through the SVD-based ``numpy.linalg.pinv``.
    """
    JJt = J @ J.T
    m = len(JJt)
    if damping:
        JJt = JJt + (damping * damping) * np.eye(m)
    scale = float(np.trace(JJt)) ** m
    if m == 2:
        a, b, d = JJt[0, 0], JJt[0, 1], JJt[1, 1]
        determinant = a * d - b * b
        inverse = np.array([[d, -b], [-b, a]])
    elif m == 3:
        r0, r1, r2 = JJt
        inverse = np.array([np.cross(r1, r2), np.cross(r2, r0), np.cross(r0, r1)])
        determinant = r0 @ inverse[0]
    else:
        determinant, inverse = 0.0, None
    if inverse is None or not determinant > 1e-13 * scale:
        return np.linalg.pinv(J, rcond=1e-12)  # m > 3, or (near-)singular: SVD-based
    return J.T @ (inverse / determinant)


def _anchor_gradient(arm: Arm, q: np.ndarray, anchors: Sequence[np.ndarray]) -> np.ndarray:
    """Gradient of f(q) = sum ||q - a|| in the tangent space; terms at q = a are dropped."""
    grad = np.zeros(arm.nv)
    for anchor in anchors:
        v = q - anchor if arm.is_vector_space else arm.difference(anchor, q)
        norm = np.sqrt(v @ v)
        if norm > 1e-12:
            grad += v / norm
    return grad


def _step(
    arm: Arm,
    q: np.ndarray,
    J: np.ndarray,
    error: np.ndarray,
    grad: np.ndarray | None,
    eta: float,
    options: NewtonOptions,
) -> np.ndarray:
    """One step of eq. (5), capped; with joint limits, an active set of blocked joints.

    A joint at a limit whose step would push it further out is frozen (its Jacobian column
    and gradient entry zeroed) and the step is solved again with the other joints.
    """
    frozen = np.zeros(arm.nv, dtype=bool)
    blockable = arm.bounded_joint_rows if options.joint_limits else None
    for _ in range(arm.nv + 1):
        Jf = J if not frozen.any() else np.where(frozen[None, :], 0.0, J)
        J_pinv = pseudo_inverse(Jf, options.damping)
        dq = options.xi * (J_pinv @ error)
        if grad is not None:
            g = np.where(frozen, 0.0, grad)
            dq -= eta * (g - J_pinv @ (Jf @ g))
        if options.max_step is not None:
            step = float(np.sqrt(dq @ dq))
            if step > options.max_step:
                dq *= options.max_step / step
        if blockable is None:
            return dq
        v_index, q_index = blockable
        value = q[q_index]
        pushing = ((value <= arm.lower[q_index] + 1e-12) & (dq[v_index] < 0)) | (
            (value >= arm.upper[q_index] - 1e-12) & (dq[v_index] > 0)
        )
        newly = v_index[pushing & ~frozen[v_index]]
        if len(newly) == 0:
            return dq
        frozen[newly] = True
    return dq


def newton_solve(
    arm: Arm,
    q_start: np.ndarray,
    x_target: np.ndarray,
    options: NewtonOptions = NewtonOptions(),  # noqa: B008 - frozen, immutable
    anchors: Sequence[np.ndarray] = (),
) -> NewtonResult:
    """Run eq. (5) from ``q_start`` towards k(q) = ``x_target``.

    Args:
        arm: the arm.
        q_start: initial configuration (nq,).
        x_target: target vector (``arm.target_size``,) [m].
        options: Newton options.
        anchors: configurations q1, q2 of f(q) = sum ||q - a||; empty for no null-space term.

    Returns:
        NewtonResult; ``converged`` is False when the iteration cap was hit or the step
        became non-finite.

    """
    q = np.array(q_start, dtype=float)
    x_target = np.asarray(x_target, dtype=float)
    eta = options.eta
    error_norm = np.inf
    for iteration in range(options.max_iterations + 1):
        error, J = arm.residual_jacobian(q, x_target)
        error_norm = float(np.sqrt(error @ error))
        if error_norm < options.tolerance:
            return NewtonResult(q, True, iteration, error_norm)
        if iteration == options.max_iterations:
            break
        grad = _anchor_gradient(arm, q, anchors) if anchors and eta > 0.0 else None
        dq = _step(arm, q, J, error, grad, eta, options)
        if grad is not None:
            eta *= options.eta_decay
        if not np.all(np.isfinite(dq)):
            break
        q = arm.integrate(q, dq)
        if options.joint_limits:
            q = arm.clamp(q)
    return NewtonResult(q, False, options.max_iterations, error_norm)


def newton_solve_batch(
    arm: Arm,
    q_start: np.ndarray,
    x_target: np.ndarray,
    options: NewtonOptions = NewtonOptions(),  # noqa: B008 - frozen, immutable
    anchors: Sequence[np.ndarray] = (),
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`newton_solve` for N starts at once, with batched linear algebra.

    Each run follows exactly the iteration of :func:`newton_solve` (a run stops changing
    once its error is below the tolerance), so the results agree with N single calls. The
    batched path covers Euclidean configuration spaces, position task maps and no joint
    limits; anything else runs :func:`newton_solve` once per start.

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
    anchors = [np.asarray(a, dtype=float) for a in anchors]
    if not arm.is_vector_space or arm.task == "pose" or options.joint_limits:
        results = [
            newton_solve(arm, Q[i], targets[i], options, [a[i] for a in anchors]) for i in range(n)
        ]
        return (
            np.array([r.q for r in results]),
            np.array([r.converged for r in results]),
            np.array([r.error for r in results]),
        )
    active = np.ones(n, dtype=bool)
    converged = np.zeros(n, dtype=bool)
    errors = np.full(n, np.inf)
    eta = options.eta
    identity = np.eye(arm.m) * options.damping**2
    for iteration in range(options.max_iterations + 1):
        index = np.flatnonzero(active)
        if len(index) == 0:
            break
        X, J = arm.fk_jacobian_batch(Q[index])
        E = targets[index] - X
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
        JJt = J @ np.transpose(J, (0, 2, 1)) + identity
        J_pinv = np.transpose(np.linalg.solve(JJt, J), (0, 2, 1))  # (k, nv, m)
        dq = options.xi * np.einsum("nij,nj->ni", J_pinv, E)
        if anchors and eta > 0.0:
            grad = np.zeros_like(dq)
            for anchor in anchors:
                v = Q[index] - anchor[index]
                length = np.sqrt(np.einsum("ni,ni->n", v, v))
                ok = length > 1e-12
                grad[ok] += v[ok] / length[ok, None]
            JG = np.einsum("nij,nj->ni", J, grad)
            dq -= eta * (grad - np.einsum("nij,nj->ni", J_pinv, JG))
            eta *= options.eta_decay
        if options.max_step is not None:
            step = np.sqrt(np.einsum("ni,ni->n", dq, dq))
            scale = np.where(
                step > options.max_step, options.max_step / np.maximum(step, 1e-300), 1.0
            )
            dq *= scale[:, None]
        finite = np.all(np.isfinite(dq), axis=1)
        active[index[~finite]] = False
        Q[index[finite]] += dq[finite]
    return Q, converged, errors
