"""Options of the elastic-band solver."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from enum import Enum
from typing import Any

import numpy as np

from .._enums import parse_choice
from ..errors import InvalidOptionError
from .newton import NewtonOptions


class Criterion(str, Enum):
    """What the band's tolerance bounds."""

    INTEGRAL = "integral"
    MAX = "max"


@dataclass(frozen=True)
class BandOptions:
    """Options of the elastic-band solver.

    The default Newton step is capped at ``newton.max_step`` = 0.25 rad per iteration and
    keeps bounded joints inside their limits (``newton.joint_limits``; a loop that cannot
    stay inside stops with ``joint_limits``); :meth:`without_limits` ignores them, as the
    paper does. Plain Newton (xi = 1, no cap, the paper's eq. 5) sometimes jumps across the
    self-motion manifold from a poor start and returns a closed loop thousands of degrees
    long; the cap keeps each inserted node on the branch of its neighbours at the cost of a
    few extra iterations. :meth:`faithful` gives the uncapped variant.

    When Newton fails at s* (it does not converge, or the joint limits stop it), the band
    tries continuation before it gives up: from the nearer neighbouring node (s_n, q_n) it
    walks the targets x(s_n + t (s* - s_n)) for t = 1/k, 2/k, ..., 1, each Newton run (with
    the step's anchors) started from the previous solution, k = ``continuation`` and doubled
    after each failed walk up to ``continuation_max``; the last solution is inserted as the
    node at s*. :attr:`QLoop.recovered_steps` counts the band steps it saved. It only runs
    where the band would otherwise stop, so a loop that converges without it is unchanged.
    :meth:`faithful` turns it off.

    Attributes:
        tolerance: stop when the tracking error is below this: [m] for ``Criterion.MAX``
            (largest pointwise ||x(s) - k(L_cont(s))||), [m^2] for ``INTEGRAL`` (eq. 4).
        criterion: ``MAX`` (default; bounds the integral too: integral <= max * s_max) or
            ``INTEGRAL`` (the paper's Step 4).
        newton: options of each Newton run (eq. 5); its tolerance is the paper's delta [m].
        max_nodes: give up when the band has this many nodes.
        points_per_segment: tracking error is evaluated at this many equal steps inside each
            band segment (at least); the error of a segment is smooth between nodes.
        resolution: the whole loop is evaluated on at least this many points.
        min_segment: a segment shorter than this [m] in s is not split again (stalled).
        entry_tolerance: an entry configuration with ||k(q0) - x(0)|| above this [m] is
            rejected; below it, q0 is first polished by Newton to ``newton.tolerance``.
        continuation: intermediate targets (Newton runs) of the first continuation walk
            when Newton fails at s*; 0 turns continuation off (the paper's band).
        continuation_max: the walk's count is doubled after each failed walk while it is at
            most this; at least ``continuation``.
    """

    tolerance: float = 1e-3
    criterion: Criterion = Criterion.MAX
    newton: NewtonOptions = field(default_factory=NewtonOptions)
    max_nodes: int = 2000
    points_per_segment: int = 16
    resolution: int = 256
    min_segment: float = 1e-7
    entry_tolerance: float = 1e-3
    continuation: int = 4
    continuation_max: int = 32

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "criterion", parse_choice(Criterion, self.criterion, "stopping criterion")
        )
        for name in ("tolerance", "entry_tolerance", "min_segment"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise InvalidOptionError(f"{name} must be a positive number, got {value}")
        for name, least in (("max_nodes", 3), ("points_per_segment", 2), ("resolution", 2)):
            if not float(getattr(self, name)) >= least:  # NaN fails too
                raise InvalidOptionError(
                    f"{name} must be at least {least}, got {getattr(self, name)}"
                )
        for name in ("continuation", "continuation_max"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
                raise InvalidOptionError(f"{name} must be a whole number >= 0, got {value!r}")
        if self.continuation_max < self.continuation:
            raise InvalidOptionError(
                f"continuation_max ({self.continuation_max}) must be at least continuation "
                f"({self.continuation})"
            )

    @classmethod
    def faithful(cls, **overrides: Any) -> BandOptions:
        """The paper's band: plain Newton (xi = 1, no step cap, no limits), no continuation."""
        newton = replace(NewtonOptions(), max_step=None, xi=1.0, joint_limits=False)
        return cls(**{"newton": newton, "continuation": 0, **overrides})

    def without_limits(self) -> BandOptions:
        """These options with joint limits ignored, as in the paper."""
        return replace(self, newton=replace(self.newton, joint_limits=False))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready copy of the options."""
        out = asdict(self)
        out["criterion"] = self.criterion.value
        return out
