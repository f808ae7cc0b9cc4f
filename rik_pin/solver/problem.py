"""A repeatable-IK problem: an arm, an X-loop and the solver's options, checked once.

:class:`Problem` checks that the loop's points fit the task map and that the loop stays
inside the arm's reach before any loop is solved; :meth:`Problem.entry` checks and polishes
one entry configuration.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import DimensionError, OffLoopConfigurationError, UnreachableTargetError
from ..kinematics import Arm
from ..loops import XLoop
from .newton import newton_solve
from .options import BandOptions


@dataclass(frozen=True, eq=False)
class Problem:
    """The arm, the loop and the options of one repeatable-IK task, validated.

    Raises:
        DimensionError: the loop's points do not have the task map's target size.
        UnreachableTargetError: the loop leaves the workspace (names the point and reach).
    """

    arm: Arm
    loop: XLoop
    options: BandOptions = field(default_factory=BandOptions)

    def __post_init__(self) -> None:
        arm, loop = self.arm, self.loop
        if loop.dim != arm.target_size:
            raise DimensionError(
                f"the loop's points have {loop.dim} coordinates but the task map "
                f"{arm.kind.value!r} (m = {arm.m}) takes targets of {arm.target_size}"
            )
        check_reach(arm, loop)

    def entry(self, q0: np.ndarray) -> np.ndarray:
        """q0 checked against k(q0) = x(0) within ``entry_tolerance`` and polished by Newton.

        Raises:
            DimensionError: q0 does not have the arm's size.
            OffLoopConfigurationError: ||k(q0) - x(0)|| > ``entry_tolerance``, or q0 is not
                finite, or Newton cannot bring it onto x(0).
        """
        arm, options = self.arm, self.options
        q0 = arm.check_configuration(q0)
        if not np.all(np.isfinite(q0)):
            raise OffLoopConfigurationError(
                f"entry configuration q0 = {q0.tolist()} has non-finite values"
            )
        x0 = self.loop.start
        offset = float(np.linalg.norm(arm.residual(q0, x0)))
        if offset > options.entry_tolerance:
            raise OffLoopConfigurationError(
                f"entry configuration q0 = {np.round(q0, 6).tolist()} puts the tip at "
                f"{np.round(arm.fk(q0)[:3], 6).tolist()}, {offset:.3g} m from the loop start "
                f"x(0) = {np.round(x0[:3], 6).tolist()} (tolerance {options.entry_tolerance:g} m)"
            )
        if offset < options.newton.tolerance:
            return q0
        polished = newton_solve(arm, q0, x0, options.newton, anchors=(q0,))
        if not polished.converged:
            raise OffLoopConfigurationError(
                f"entry configuration q0 = {np.round(q0, 6).tolist()} could not be brought onto "
                f"x(0) = {np.round(x0, 6).tolist()} (error {polished.error:.3g} m)"
            )
        return polished.q


def check_reach(arm: Arm, loop: XLoop) -> None:
    """Raise if a loop point is farther from the arm's first joint than the arm can reach.

    A necessary condition only (the sum of link offsets bounds the reach), so it never
    rejects a loop the arm can follow.

    Raises:
        UnreachableTargetError: the loop leaves the workspace (names the point and the reach).
    """
    base = arm.base_position[: min(3, arm.target_size)]
    positions = loop.even_samples[:, : len(base)]
    distance = np.sqrt(np.einsum("ij,ij->i", positions - base, positions - base))
    k = int(distance.argmax())
    if distance[k] > arm.reach + 1e-9:
        s = np.linspace(0.0, loop.s_max, len(loop.even_samples))
        raise UnreachableTargetError(
            f"the loop leaves the workspace: x(s={s[k]:.4g}) = "
            f"{np.round(positions[k], 4).tolist()} is {distance[k]:.4g} m from the base, "
            f"beyond the arm's reach of {arm.reach:.4g} m"
        )


def check_entry(
    arm: Arm,
    loop: XLoop,
    q0: np.ndarray,
    options: BandOptions = BandOptions(),  # noqa: B008 - frozen, immutable
) -> np.ndarray:
    """:meth:`Problem.entry` of (arm, loop, options)."""
    return Problem(arm, loop, options).entry(q0)
