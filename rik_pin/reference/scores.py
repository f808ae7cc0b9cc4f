"""The scores at stacked configurations in Python: the readable form of ``native/src/scores.cpp``.

:func:`rik_pin.scores.scores_at` computes the Jacobians and the five scores in C++;
:func:`scores_at` takes the Jacobians from Pinocchio's Python bindings and the scores from
the formulas of :mod:`rik_pin.scores.jacobian` (numpy's batched SVD), the one copy of them.
"""

from __future__ import annotations

import numpy as np

from ..kinematics import Arm
from ..loops import XLoop
from ..scores import Score, jacobian_svd, score_matrix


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
