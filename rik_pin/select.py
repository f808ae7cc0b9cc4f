"""Choosing the entry configuration by score: rank candidates, or optimise over the manifold.

* :func:`rank_candidates` orders candidates by a score (lower is better: a smaller score is
  fewer radians of joint motion per metre of task motion);
  :func:`select_and_solve` solves only the best ``top_k`` and keeps the shortest loop.
* :func:`optimize_entry` minimises a score over the self-motion manifold
  {q : k(q) = x(0)} with SLSQP (equality constraint k(q) = x(0) with its Jacobian, joint
  limits as bounds) from several starts, then polishes the optimum onto the manifold.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from .elastic_band import BandOptions, QLoop, solve
from .errors import RikError, UnknownChoiceError, UnknownScoreError
from .loops import XLoop
from .metrics import SCORES, VARIANTS, entry_scores, jacobian_svd, score_matrix
from .newton import NewtonOptions, newton_solve
from .robot import Arm


def _check(score: str, variant: str) -> None:
    if score not in SCORES:
        raise UnknownScoreError(score, SCORES)
    if variant not in VARIANTS:
        raise UnknownChoiceError("score variant", variant, VARIANTS)


def rank_candidates(
    arm: Arm,
    loop: XLoop,
    configurations: np.ndarray,
    score: str = "lhat",
    variant: str = "q0",
    options: BandOptions = BandOptions(),  # noqa: B008 - frozen, immutable
) -> tuple[np.ndarray, np.ndarray]:
    """Candidate indices ordered by ``score`` (best first) and the score values.

    ``variant='0m'`` runs the first band step of every candidate to get q_m, ``'band'`` the
    three steps of a coarse band. Candidates with a NaN score (a band step failed) go last.
    """
    _check(score, variant)
    q_m = None if variant != "q0" else np.full_like(np.atleast_2d(configurations), np.nan)
    band = variant == "band"
    scores = entry_scores(arm, loop, configurations, q_m, options, band).column(score, variant)
    order = np.argsort(np.where(np.isnan(scores), np.inf, scores), kind="stable")
    return order, scores


@dataclass(frozen=True)
class Selection:
    """Outcome of choosing by score and solving the best ``top_k`` candidates.

    Attributes:
        order: all candidate indices, best score first.
        scores: score of every candidate.
        solved: indices of the candidates that were solved (the first ``top_k`` of ``order``).
        loops: their loops, in the order of ``solved``.
        chosen: index (into the candidates) of the shortest converged loop among ``solved``,
            or -1 if none converged.
        seconds: wall time of scoring and solving [s].

    """

    order: np.ndarray
    scores: np.ndarray
    solved: np.ndarray
    loops: tuple[QLoop, ...]
    chosen: int
    seconds: float

    @property
    def best_loop(self) -> QLoop:
        """The chosen loop (raises if no solved candidate converged)."""
        if self.chosen < 0:
            raise RikError("no selected candidate converged")
        return self.loops[list(self.solved).index(self.chosen)]


def select_and_solve(
    arm: Arm,
    loop: XLoop,
    configurations: np.ndarray,
    score: str = "lhat",
    variant: str = "q0",
    top_k: int = 1,
    options: BandOptions = BandOptions(),  # noqa: B008 - frozen, immutable
) -> Selection:
    """Rank candidates by ``score`` and solve only the best ``top_k``."""
    start = time.perf_counter()
    order, scores = rank_candidates(arm, loop, configurations, score, variant, options)
    solved = order[: max(1, top_k)]
    loops = tuple(solve(arm, loop, configurations[i], options) for i in solved)
    converged = [(r.length_rad, int(i)) for i, r in zip(solved, loops, strict=True) if r.converged]
    chosen = min(converged)[1] if converged else -1
    return Selection(order, scores, solved, loops, chosen, time.perf_counter() - start)


@dataclass(frozen=True)
class OptimizedEntry:
    """An entry configuration found by minimising a score over the self-motion manifold.

    Attributes:
        q0: the optimum, on the manifold (||k(q0) - x(0)|| below the Newton tolerance).
        score: its score value.
        start_scores: score of each start configuration.
        starts: the start configurations (S, nq).
        success: whether any start ended on the manifold.
        message: a sentence on the run.
        seconds: wall time [s].

    """

    q0: np.ndarray
    score: float
    start_scores: np.ndarray
    starts: np.ndarray
    success: bool
    message: str
    seconds: float


def _score_function(arm: Arm, loop: XLoop, score: str, variant: str, options: BandOptions):
    column = SCORES.index(score)

    def value(q: np.ndarray) -> float:
        if variant == "q0":
            return float(score_matrix(jacobian_svd(arm.jacobian(q)), loop)[0, column])
        scores = entry_scores(arm, loop, q[None], options=options, band=variant == "band")
        result = float(scores.column(score, variant)[0])
        return result if np.isfinite(result) else float("inf")

    return value


def optimize_entry(
    arm: Arm,
    loop: XLoop,
    starts: np.ndarray,
    score: str = "lhat",
    variant: str = "q0",
    options: BandOptions = BandOptions(),  # noqa: B008 - frozen, immutable
    max_iterations: int = 100,
) -> OptimizedEntry:
    """Minimise ``score`` over {q : k(q) = x(0)} from each start; keep the best.

    SLSQP with the equality constraint k(q) - x(0) = 0 (its Jacobian from Pinocchio), the
    joint limits as bounds and finite-difference gradients of the score; each result is
    polished onto the manifold by Newton (tolerance of ``options.newton``).
    """
    _check(score, variant)
    begin = time.perf_counter()
    starts = np.atleast_2d(np.asarray(starts, dtype=float))
    x0 = loop.start
    objective = _score_function(arm, loop, score, variant, options)
    lower = np.where(np.isfinite(arm.lower), arm.lower, None)
    upper = np.where(np.isfinite(arm.upper), arm.upper, None)
    bounds = list(zip(lower, upper, strict=True)) if arm.is_vector_space else None
    constraint = {
        "type": "eq",
        "fun": lambda q: arm.fk(q) - x0,
        "jac": lambda q: arm.jacobian(q),
    }
    polish = NewtonOptions(tolerance=options.newton.tolerance, max_step=0.05)
    best_q, best_value = starts[0], float("inf")
    start_scores = np.array([objective(q) for q in starts])
    for q_start in starts:
        result = minimize(
            objective,
            q_start,
            method="SLSQP",
            bounds=bounds,
            constraints=[constraint],
            options={"maxiter": max_iterations, "ftol": 1e-10, "eps": 1e-6},
        )
        projected = newton_solve(arm, result.x, x0, polish)
        if not projected.converged or (bounds and not arm.within_limits(projected.q)):
            continue
        value = objective(projected.q)
        if value < best_value:
            best_q, best_value = projected.q, value
    success = np.isfinite(best_value)
    if not success:
        best_q, best_value = starts[int(np.argmin(start_scores))], float(np.min(start_scores))
        message = "no start converged onto the manifold; returning the best start"
    else:
        message = f"{score} ({variant}) lowered from {np.min(start_scores):.6g} to {best_value:.6g}"
    return OptimizedEntry(
        q0=best_q,
        score=float(best_value),
        start_scores=start_scores,
        starts=starts,
        success=bool(success),
        message=message,
        seconds=time.perf_counter() - begin,
    )
