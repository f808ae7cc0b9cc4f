"""Reference layer: the Python form of the algorithms that the native core runs.

The library always solves, projects and scores in C++ (``rik_pin._native``, bridged by
:mod:`rik_pin.solver.native`). This layer keeps the same algorithms as readable numpy and
Pinocchio code, step for step, for the tests that compare the two (``tests/solver/
test_native.py``) and for reading: the band of Algorithms 1 and 2 (:mod:`.band`) with its
certified tracking check (:mod:`.bound`), batched Newton (:mod:`.newton`), the scores at
stacked configurations and every score variant of N entries one step at a time
(:mod:`.scores`), the periodic spline's refinement (:mod:`.spline`) and, in
:mod:`.timing`, toppra as the oracle of the native timing. It holds only what the native
core reimplements; what both sides share (``Problem``, the options, the single Newton run
and its step formula, the tracking error, the score formulas of
:mod:`rik_pin.scores.jacobian`, the spline and the timed profile) it imports. No other layer
imports it. This package does not import :mod:`.timing`, so it imports without toppra (the
test extra); import ``rik_pin.reference.timing`` itself for the oracle.
"""

from . import bound
from .band import TIE, TIE_ABS, decision_margin, solve, solve_all, solve_problem
from .newton import newton_solve_batch, pseudo_inverse_batch
from .scores import entry_scores, scores_at
from .spline import smooth_loop_reference

__all__ = [
    "TIE",
    "TIE_ABS",
    "bound",
    "decision_margin",
    "entry_scores",
    "newton_solve_batch",
    "pseudo_inverse_batch",
    "scores_at",
    "smooth_loop_reference",
    "solve",
    "solve_all",
    "solve_problem",
]
