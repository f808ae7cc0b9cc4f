"""Choosing the entry configuration by score: rank candidates, or optimise over the manifold.

* :func:`rank_candidates` orders candidates by a score (lower is better: a smaller score is
  fewer radians of joint motion per metre of task motion).
* :func:`optimize_entry` minimises a score over the self-motion manifold
  {q : k(q) = x(0)} with SLSQP (equality constraint k(q) = x(0) with its Jacobian, joint
  limits as bounds) from several starts, then polishes the optimum onto the manifold.

Choosing and solving together (the pre-check, the ``top`` kept, the optimiser's starts) is
the job layer's :func:`~rik_pin.job.run_job`, with a :class:`~rik_pin.job.Choice`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .._ranking import rank_order
from .._values import ArrayValue
from ..errors import InvalidOptionError
from ..kinematics import Arm
from ..loops import XLoop
from ..solver import BandOptions, Clock, NewtonOptions, newton_solve
from .jacobian import Score
from .variants import EntryScores, Variant, entry_scores


@dataclass(frozen=True, eq=False)
class Ranking(ArrayValue):
    """Candidates ordered by one score.

    ``order`` is best first (NaN scores last), ``values`` the score of every candidate and
    ``scores`` all the scores that were computed.
    """

    order: np.ndarray
    values: np.ndarray
    scores: EntryScores
    score: Score
    variant: Variant


def rank_candidates(
    arm: Arm,
    loop: XLoop,
    configurations: np.ndarray,
    score: Score | str = Score.LHAT,
    variant: Variant | str = Variant.Q0,
    options: BandOptions = BandOptions(),  # noqa: B008 - frozen, immutable
) -> Ranking:
    """Candidates ordered by ``score`` of ``variant`` (best first).

    ``0m`` runs the first band step of every candidate to get q_m, ``band`` the three steps
    of a coarse band. Candidates with a NaN score (a band step failed) go last.
    """
    score, variant = Score.parse(score), Variant.parse(variant)
    scores = entry_scores(arm, loop, configurations, variant, options)
    values = scores.column(score, variant)
    return Ranking(rank_order(values), values, scores, score, variant)


@dataclass(frozen=True, eq=False)
class OptimizedEntry(ArrayValue):
    """An entry configuration found by minimising a score over the self-motion manifold.

    Attributes:
        q0: the optimum, on the manifold (||k(q0) - x(0)|| below the Newton tolerance).
        score: its score value.
        start_scores: score of each start configuration.
        starts: the start configurations (S, nq).
        success: whether any start ended on the manifold.
        message: a sentence on the run.
        seconds: time it took [s], by the clock asked for (wall by default).
    """

    q0: np.ndarray
    score: float
    start_scores: np.ndarray
    starts: np.ndarray
    success: bool
    message: str
    seconds: float = field(compare=False)


class _Objective:
    """A score of one entry, and its forward-difference gradient in one native call.

    ``value(q)`` is the score at q (inf where it is not finite). ``gradient(x, to_q, lower,
    upper)`` is SLSQP's own finite-difference gradient over chart coordinates x (scipy's
    2-point rule with absolute step :data:`FD_STEP`, each step flipped where it would leave
    the bounds), but the n shifted points are scored in one native call instead of n; the
    value at x is the one SLSQP asked for just before (remembered), the same values.
    """

    def __init__(
        self, arm: Arm, loop: XLoop, score: Score, variant: Variant, options: BandOptions
    ) -> None:
        self.arm, self.loop, self.score, self.variant = arm, loop, score, variant
        self.options = options
        self._last: tuple[bytes, float] | None = None  # (q's bytes, value at q)

    def values(self, configurations: np.ndarray) -> np.ndarray:
        scores = entry_scores(self.arm, self.loop, configurations, self.variant, self.options)
        values = scores.column(self.score, self.variant)
        return np.where(np.isfinite(values), values, np.inf)

    def value(self, q: np.ndarray) -> float:
        return float(self.values(q[None])[0])

    def at_chart(self, x: np.ndarray, to_q: Callable[[np.ndarray], np.ndarray]) -> float:
        # remembered by q, not x: every start has its own chart (tangent coordinates at it)
        q = to_q(x)
        if self._last is not None and self._last[0] == q.tobytes():
            return self._last[1]
        value = self.value(q)
        self._last = (q.tobytes(), value)
        return value

    def gradient(
        self,
        x: np.ndarray,
        to_q: Callable[[np.ndarray], np.ndarray],
        lower: np.ndarray,
        upper: np.ndarray,
    ) -> np.ndarray:
        h = np.full(len(x), FD_STEP)
        fallback = np.sqrt(np.finfo(float).eps) * np.where(x >= 0, 1.0, -1.0)
        h = np.where((x + h) - x == 0, fallback * np.maximum(1.0, np.abs(x)), h)
        if not np.all(np.isneginf(lower) & np.isposinf(upper)):  # scipy's 1-sided adjustment
            below, above = x - lower, upper - x
            shifted = x + h
            violated = (shifted < lower) | (shifted > upper)
            fitting = np.abs(h) <= np.maximum(below, above)
            h = np.where(violated & fitting, -h, h)
            forward = (above >= below) & ~fitting
            backward = (above < below) & ~fitting
            h = np.where(forward, above, np.where(backward, -below, h))
        points = x + np.diag(h)
        at_x = self.at_chart(x, to_q)  # SLSQP asked for it at x already: remembered
        values = self.values(np.array([to_q(p) for p in points]))
        steps = points[np.arange(len(x)), np.arange(len(x))] - x
        with np.errstate(invalid="ignore"):  # inf - inf where x scores inf: NaN, as scipy's
            gradient: np.ndarray = (values - at_x) / steps
        return gradient


#: Absolute finite-difference step of the score's gradient, in chart coordinates [rad].
FD_STEP = 1e-6


def optimize_entry(
    arm: Arm,
    loop: XLoop,
    starts: np.ndarray,
    score: Score | str = Score.LHAT,
    variant: Variant | str = Variant.Q0,
    options: BandOptions = BandOptions(),  # noqa: B008 - frozen, immutable
    max_iterations: int = 100,
    clock: Clock | str = Clock.WALL,
) -> OptimizedEntry:
    """Minimise ``score`` over {q : k(q) = x(0)} from each start; keep the best.

    SLSQP with the equality constraint e(q) = x(0) - k(q) = 0 (its Jacobian -J from
    Pinocchio), the joint limits as bounds and finite-difference gradients of the score;
    each result is polished onto the manifold by Newton (tolerance of ``options.newton``).
    ``clock`` measures its ``seconds`` (wall, or the process's CPU time).
    """
    score, variant = Score.parse(score), Variant.parse(variant)
    now = Clock.parse(clock).now
    begin = now()
    starts = np.atleast_2d(np.asarray(starts, dtype=float))
    if len(starts) == 0:
        raise InvalidOptionError("optimize_entry needs at least one start configuration")
    x0 = loop.start
    objective = _Objective(arm, loop, score, variant, options)
    polish = NewtonOptions(tolerance=options.newton.tolerance, max_step=0.05)
    best_q, best_value = starts[0], float("inf")
    start_scores = objective.values(starts)
    for q_start in starts:
        reached = _minimize_from(arm, q_start, x0, objective, max_iterations)
        projected = newton_solve(arm, reached, x0, polish)
        if not projected.converged or not arm.limits.contains(projected.q):
            continue
        value = objective.value(projected.q)
        if value < best_value:
            best_q, best_value = projected.q, value
    success = bool(np.isfinite(best_value))
    if not success:
        best_q, best_value = starts[int(np.argmin(start_scores))], float(np.min(start_scores))
        message = "no start converged onto the manifold; returning the best start"
    else:
        message = (
            f"{score.value} ({variant.value}) lowered from {np.min(start_scores):.6g} "
            f"to {best_value:.6g}"
        )
    return OptimizedEntry(
        best_q, float(best_value), start_scores, starts, success, message,
        now() - begin,
    )  # fmt: skip


def _minimize_from(
    arm: Arm,
    q_start: np.ndarray,
    x0: np.ndarray,
    objective: _Objective,
    max_iterations: int,
) -> np.ndarray:
    """SLSQP on {q : k(q) = x0} from ``q_start``; the configuration it ends at.

    The variables are the coordinates of :meth:`~rik_pin.kinematics.Arm.chart` (q itself,
    or the tangent v of q = integrate(q_start, v) when nq != nv), bounded by the limits.
    """
    from scipy.optimize import minimize  # scipy.optimize only when optimising

    chart = arm.chart(q_start)
    x_start, to_q = chart.x0, chart.to_q
    bounds = chart.bounds()
    lower = np.array([-np.inf if b[0] is None else b[0] for b in bounds])
    upper = np.array([np.inf if b[1] is None else b[1] for b in bounds])
    constraint = {
        "type": "eq",
        "fun": lambda x: -arm.residual(to_q(x), x0),
        # the task Jacobian is d k / d v for revolute, prismatic and continuous joints
        "jac": lambda x: arm.jacobian(to_q(x)),
    }
    result = minimize(
        lambda x: objective.at_chart(x, to_q),
        x_start,
        jac=lambda x: objective.gradient(x, to_q, lower, upper),
        method="SLSQP",
        bounds=bounds,
        constraints=[constraint],
        options={"maxiter": max_iterations, "ftol": 1e-10},
    )
    return to_q(result.x)
