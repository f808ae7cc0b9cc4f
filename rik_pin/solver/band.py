"""Elastic-band repeatable inverse kinematics (Algorithms 1 and 2 of the paper).

The band is a list of nodes (s_k, q_k), starting as the one-point loop
((0, q0), (s_max, q0)); each step finds the loop point worst tracked by the linear
interpolation of the nodes, runs Newton (eq. 5) there with the null-space term pulling
towards its two neighbours, and inserts the result, until the tracking error is within
tolerance. The result is closed by construction. The native core runs it
(``native/src/band.cpp``); :mod:`rik_pin.reference.band` is the same algorithm in Python,
step by step, with the details.
"""

from __future__ import annotations

import numpy as np

from ..errors import OffLoopConfigurationError
from ..kinematics import Arm
from ..loops import XLoop
from .native import solve_native
from .options import BandOptions
from .problem import Problem
from .qloop import QLoop, StopReason


def solve(
    arm: Arm,
    loop: XLoop,
    q0: np.ndarray,
    options: BandOptions = BandOptions(),  # noqa: B008 - frozen, immutable
) -> QLoop:
    """Solve the repeatable IK task for ``loop`` from the entry configuration ``q0``.

    Args:
        arm: the arm.
        loop: the X-loop, of the arm's target size.
        q0: entry configuration with k(q0) = x(0) (within ``options.entry_tolerance``).
        options: solver options.

    Returns:
        QLoop; a loop that does not converge carries its reason in ``status``.

    Raises:
        DimensionError: q0 or the loop does not match the arm.
        UnreachableTargetError: the loop leaves the workspace.
        OffLoopConfigurationError: q0 is not on the loop's start.
    """
    Problem(arm, loop, options)
    result = solve_native(arm, loop, arm.check_configuration(q0)[None], options, threads=1)[0]
    if result.status is StopReason.REJECTED:  # the native entry check
        raise OffLoopConfigurationError(result.message)
    return result
