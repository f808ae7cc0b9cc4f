"""Newton's method for k(q) = x with optimisation in the null space of J (eq. 5 of the paper).

One iteration is

    dq = xi J#(q) e(q) - eta_i (I - J# J) grad f(q),    q <- integrate(q, dq)

with e(q) = x - k(q), J# = J^T (J J^T + lambda^2 I)^-1 (lambda = ``damping``; 0 gives the
paper's pseudo-inverse), f(q) = ||q - q1|| + ||q - q2|| for two anchor configurations (the
band's neighbours), and eta_i = eta * eta_decay**i. The step norm can be capped
(``max_step``). :func:`null_space_step` is this formula, shared by the single run
(:func:`newton_solve`, which polishes entries and reach points) and the Python form of the
batched one (:func:`rik_pin.reference.newton_solve_batch`); the batched runs of the library
are native (:func:`rik_pin.solver.newton_batch`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .._values import ArrayValue
from ..errors import InvalidOptionError
from ..kinematics import Arm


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
        joint_limits: keep bounded joints inside their limits (active set, then clamp).
    """

    tolerance: float = 1e-10
    max_iterations: int = 100
    xi: float = 1.0
    eta: float = 0.1
    eta_decay: float = 0.5
    max_step: float | None = 0.25
    damping: float = 1e-9
    joint_limits: bool = True

    def __post_init__(self) -> None:
        if not (np.isfinite(self.tolerance) and self.tolerance > 0):
            raise InvalidOptionError(f"Newton tolerance must be positive [m], got {self.tolerance}")
        if not self.max_iterations >= 1:  # NaN fails too
            raise InvalidOptionError(
                f"Newton max_iterations must be at least 1, got {self.max_iterations}"
            )
        if self.max_step is not None and not self.max_step > 0:
            raise InvalidOptionError(f"Newton max_step must be positive [rad], got {self.max_step}")
        if not (np.isfinite(self.xi) and self.xi > 0):
            raise InvalidOptionError(f"Newton xi must be a positive number, got {self.xi}")
        for name in ("eta", "damping"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise InvalidOptionError(f"Newton {name} must be a number >= 0, got {value}")
        if not 0 <= self.eta_decay <= 1:
            raise InvalidOptionError(f"Newton eta_decay must be in [0, 1], got {self.eta_decay}")


@dataclass(frozen=True, eq=False)
class NewtonResult(ArrayValue):
    """Outcome of one Newton run: final configuration, success, iterations and error [m]."""

    q: np.ndarray
    converged: bool
    iterations: int
    error: float


def pseudo_inverse(J: np.ndarray, damping: float = 0.0) -> np.ndarray:
    """J# = J^T (J J^T + damping^2 I)^-1, shape (nv, m).

    For m <= 3 the symmetric m x m inverse is taken in closed form (adjugate over
    determinant), several times faster than a LAPACK call at this size; a (near-)singular
    J J^T, or m > 3, goes through the SVD of J, J# = V diag(d / (d^2 + damping^2)) U^T with
    singular values below 1e-12 d_max dropped (``numpy.linalg.pinv`` when damping is 0).
    """
    JJt = J @ J.T
    m = len(JJt)
    if damping:
        JJt = JJt + (damping * damping) * np.eye(m)
    scale = float(np.trace(JJt)) ** m
    inverse: np.ndarray | None = None
    determinant = 0.0
    if m == 2:
        a, b, d = JJt[0, 0], JJt[0, 1], JJt[1, 1]
        determinant = a * d - b * b
        inverse = np.array([[d, -b], [-b, a]])
    elif m == 3:
        r0, r1, r2 = JJt
        inverse = np.array([np.cross(r1, r2), np.cross(r2, r0), np.cross(r0, r1)])
        determinant = float(r0 @ inverse[0])
    if inverse is None or not determinant > 1e-13 * scale:
        return _svd_pseudo_inverse(J, damping)  # m > 3, or (near-)singular
    return J.T @ (inverse / determinant)


def _svd_pseudo_inverse(J: np.ndarray, damping: float) -> np.ndarray:
    """J# from the SVD of J, damped, singular values below 1e-12 d_max dropped."""
    if not damping:
        return np.linalg.pinv(J, rcond=1e-12)
    U, d, Vt = np.linalg.svd(J, full_matrices=False)
    keep = d > 1e-12 * (d[0] if len(d) else 0.0)
    gains = np.where(keep, d / (d * d + damping * damping), 0.0)
    return (Vt.T * gains) @ U.T


def anchor_gradient(arm: Arm, Q: np.ndarray, anchors: Sequence[np.ndarray]) -> np.ndarray:
    """Grad f of f(q) = sum_a ||q - a|| for stacked q (N, nq) and anchors (N, nq) each: (N, nv).

    The tangent difference comes from ``pin.difference``; terms with q = a are dropped.
    """
    grad = np.zeros((len(Q), arm.nv))
    for anchor in anchors:
        if arm.is_vector_space:
            v = Q - anchor
        else:
            v = np.array([arm.difference(a, q) for q, a in zip(Q, anchor, strict=True)])
        norm = np.sqrt(np.einsum("ni,ni->n", v, v))
        ok = norm > 1e-12
        grad[ok] += v[ok] / norm[ok, None]
    return grad


def null_space_step(
    J: np.ndarray,
    J_pinv: np.ndarray,
    error: np.ndarray,
    grad: np.ndarray | None,
    eta: float,
    options: NewtonOptions,
) -> np.ndarray:
    """Eq. (5): dq = xi J# e - eta (g - J# J g), its norm capped at ``max_step`` [rad].

    Works on one run (J (m, nv), e (m,), g (nv,)) or stacked runs (leading axis N).
    """
    dq = options.xi * np.matmul(J_pinv, error[..., None])[..., 0]
    if grad is not None:
        projected = np.matmul(J_pinv, np.matmul(J, grad[..., None]))[..., 0]
        dq = dq - eta * (grad - projected)
    if options.max_step is not None:
        norm = np.sqrt(np.sum(dq * dq, axis=-1, keepdims=True))
        dq = dq * np.where(
            norm > options.max_step, options.max_step / np.maximum(norm, 1e-300), 1.0
        )
    return dq


def _limited_step(
    arm: Arm,
    q: np.ndarray,
    J: np.ndarray,
    error: np.ndarray,
    grad: np.ndarray | None,
    eta: float,
    options: NewtonOptions,
) -> np.ndarray:
    """One step of eq. (5); with joint limits, an active set of blocked joints.

    A joint at a limit whose step would push it further out is frozen (its Jacobian column
    and gradient entry zeroed) and the step is solved again with the other joints.
    """
    frozen = np.zeros(arm.nv, dtype=bool)
    dq = np.zeros(arm.nv)
    for _ in range(arm.nv + 1):
        Jf = np.where(frozen[None, :], 0.0, J) if frozen.any() else J
        g = None if grad is None else np.where(frozen, 0.0, grad)
        dq = null_space_step(Jf, pseudo_inverse(Jf, options.damping), error, g, eta, options)
        if not options.joint_limits:
            return dq
        blocked = arm.limits.blocked(q, dq)
        newly = blocked[~frozen[blocked]]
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
    stacked_anchors = [np.asarray(a, dtype=float)[None] for a in anchors]
    eta = options.eta
    error_norm = np.inf
    for iteration in range(options.max_iterations + 1):
        error, J = arm.residual_jacobian(q, x_target)
        error_norm = float(np.sqrt(error @ error))
        if error_norm < options.tolerance:
            return NewtonResult(q, True, iteration, error_norm)
        if iteration == options.max_iterations:
            break
        use_anchors = bool(stacked_anchors) and eta > 0.0
        grad = anchor_gradient(arm, q[None], stacked_anchors)[0] if use_anchors else None
        dq = _limited_step(arm, q, J, error, grad, eta, options)
        if use_anchors:
            eta *= options.eta_decay
        if not np.all(np.isfinite(dq)):
            break
        q = arm.integrate(q, dq)
        if options.joint_limits:
            q = arm.limits.clamp(q)
    return NewtonResult(q, False, options.max_iterations, error_norm)
