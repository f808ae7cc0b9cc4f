"""The scores in Python: the readable form of ``native/src/scores.cpp``.

:func:`rik_pin.scores.scores_at` computes the Jacobians and the five scores in C++;
:func:`scores_at` takes the Jacobians from Pinocchio's Python bindings and the scores from
the formulas of :mod:`rik_pin.scores.jacobian` (numpy's batched SVD), the one copy of them.

:func:`rik_pin.scores.entry_scores` computes every variant in one native call;
:func:`entry_scores` is the same, step by step: the batched Newton runs of
:func:`~rik_pin.scores.first_band_steps` and :func:`~rik_pin.scores.coarse_band_steps`,
then the scores at each set of nodes.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..kinematics import Arm
from ..loops import XLoop
from ..scores import (
    EntryScores,
    Score,
    Variant,
    coarse_band_steps,
    first_band_steps,
    jacobian_svd,
    score_matrix,
)
from ..solver import BandOptions

#: Scores (N, 5) at stacked configurations (N, nq): :func:`scores_at` or the library's.
ScoresAt = Callable[[Arm, XLoop, np.ndarray], np.ndarray]


def scores_at(arm: Arm, loop: XLoop, configurations: np.ndarray) -> np.ndarray:
    """Every :class:`~rik_pin.scores.Score` at stacked configurations (N, nq), shape (N, 5).

    Rows of non-finite configurations are NaN, as in :func:`rik_pin.scores.scores_at`.
    """
    configurations = np.atleast_2d(np.asarray(configurations, dtype=float))
    out = np.full((len(configurations), len(Score)), np.nan)
    finite = np.all(np.isfinite(configurations), axis=1)
    if np.any(finite):
        J = arm.jacobian_batch(configurations[finite])
        out[finite] = score_matrix(jacobian_svd(J), loop)
    return out


def entry_scores(
    arm: Arm,
    loop: XLoop,
    configurations: np.ndarray,
    variant: Variant | str = Variant.BAND,
    options: BandOptions = BandOptions(),  # noqa: B008 - frozen, immutable
    q_m: np.ndarray | None = None,
    scores: ScoresAt = scores_at,
) -> EntryScores:
    """:func:`rik_pin.scores.entry_scores` one variant at a time (no timings).

    q_m by :func:`~rik_pin.scores.first_band_steps` (unless given), the band's two nodes by
    :func:`~rik_pin.scores.coarse_band_steps` (both batched native Newton), and ``scores``
    at the entries and at each set of nodes (:func:`scores_at` by default, Pinocchio's
    Python bindings and numpy's SVD).
    """
    variant = Variant.parse(variant)
    configurations = np.atleast_2d(np.asarray(configurations, dtype=float))
    at_q0 = scores(arm, loop, configurations)
    if variant is Variant.Q0:
        return EntryScores(configurations, at_q0)
    if q_m is None:
        q_m = first_band_steps(arm, loop, configurations, options)
    q_m = np.asarray(q_m, dtype=float)
    at_qm = scores(arm, loop, q_m)
    at_band = None
    if variant is Variant.BAND:
        coarse = coarse_band_steps(arm, loop, configurations, options, q_m)
        at_band = np.array([scores(arm, loop, coarse.q_first), scores(arm, loop, coarse.q_second)])
    return EntryScores(configurations, at_q0, q_m, at_qm, at_band)
