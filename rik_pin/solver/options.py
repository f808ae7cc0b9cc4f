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


class Tracking(str, Enum):
    """How the band checks a segment's tracking error (see :class:`BandOptions`).

    ``BOUND`` samples each segment coarsely and refines only where a second-order bound on
    the error between samples could exceed the tolerance, so that a converged loop is
    certified at every s; ``GRID`` evaluates it on the paper's dense even grid
    (``points_per_segment``, ``resolution``).
    """

    BOUND = "bound"
    GRID = "grid"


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

    The tracking check (``tracking``): between two nodes (s_a, q_a), (s_b, q_b) the band
    follows q(t) = interpolate(q_a, q_b, t) against x(s_a + t ds), t in [0, 1], ds = s_b -
    s_a, with residual r(t) = x(s_a + t ds) - k(q(t)). ``Tracking.GRID`` (the paper's,
    kept by :meth:`faithful`) evaluates ||r|| on ``points_per_segment`` equal steps (at
    least; ``resolution`` over the loop) and takes the largest as the segment's error.
    ``Tracking.BOUND`` (default) evaluates it at ``bound_points`` equal steps and at the
    loop's corners and bounds it in between: on a sub-interval of width h between samples
    r_1, r_2, ||r(t)|| <= max(||r_1||, ||r_2||) + C h^2 / 8 with C = ds^2 kappa + C_k >=
    sup ||r''||, kappa the loop's curvature bound (0 on a polygon's edges, 1/R on a circle)
    and C_k = sum_{i rev} |v_i| (|v_i| w_i + 2 sum_{j after i} |v_j| w_j) [m] a bound on the
    tip's acceleration (v = difference(q_a, q_b), w_j the reach beyond joint j, 1 for a
    prismatic joint). Sub-intervals whose bound exceeds the tolerance are cut finer (at most
    ``bound_samples`` samples per segment); the segment's error is its largest sub-interval
    bound and s* its worst sample. A converged loop is then within tolerance at every s, not
    only on a grid, and ``QLoop.max_error`` is that certified bound. For the pose task map
    the position part is bounded so and the rotation error through its chordal distance
    c = ||R*^T R - I||_F, with C_R = sqrt(2) ((ds Omega + V)^2 + W) (Omega the loop's
    angular rate between keyframes, which are corners too, V = sum_{i rev} |v_i|, W =
    sum_{i rev} |v_i| sum_{j rev before i} |v_j|), and the angle from phi = 2 asin(c /
    (2 sqrt 2)). The bound needs a chain of revolute (continuous included) and prismatic
    joints and ``Criterion.MAX``; otherwise (other joints, the integral criterion) the band
    uses the grid. Under ``BOUND``, ``QLoop.integral_error`` is the trapezoid over the
    bound's samples, a coarser estimate than the grid's.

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
        tracking: the tracking check, ``Tracking.BOUND`` (default) or ``Tracking.GRID``.
        bound_points: ``BOUND``: equal steps of each segment's first samples (>= 2).
        bound_samples: ``BOUND``: most samples of one segment (>= bound_points + 1); a
            segment whose bound cannot be brought within tolerance by then is split.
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
    tracking: Tracking = Tracking.BOUND
    bound_points: int = 4
    bound_samples: int = 64

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "criterion", parse_choice(Criterion, self.criterion, "stopping criterion")
        )
        object.__setattr__(
            self, "tracking", parse_choice(Tracking, self.tracking, "tracking check")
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
        for name in ("continuation", "continuation_max", "bound_points", "bound_samples"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
                raise InvalidOptionError(f"{name} must be a whole number >= 0, got {value!r}")
        if self.continuation_max < self.continuation:
            raise InvalidOptionError(
                f"continuation_max ({self.continuation_max}) must be at least continuation "
                f"({self.continuation})"
            )
        if self.bound_points < 2 or self.bound_samples < self.bound_points + 1:
            raise InvalidOptionError(
                f"bound_points must be at least 2 and bound_samples at least bound_points + 1, "
                f"got {self.bound_points} and {self.bound_samples}"
            )

    @classmethod
    def faithful(cls, **overrides: Any) -> BandOptions:
        """The paper's band: plain Newton (xi = 1, no step cap, no limits), no continuation.

        Its tracking check is the paper's dense grid (``Tracking.GRID``).
        """
        newton = replace(NewtonOptions(), max_step=None, xi=1.0, joint_limits=False)
        return cls(**{"newton": newton, "continuation": 0, "tracking": Tracking.GRID, **overrides})

    def without_limits(self) -> BandOptions:
        """These options with joint limits ignored, as in the paper."""
        return replace(self, newton=replace(self.newton, joint_limits=False))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready copy of the options."""
        out = asdict(self)
        out["criterion"] = self.criterion.value
        out["tracking"] = self.tracking.value
        return out
