"""Whole-loop reachability: whether the arm can put its tool on every point of an X-loop.

:func:`check_loop_reach` runs before any candidate is solved. At evenly spaced arc lengths s
(plus the point farthest from x(0)) it finds the smallest IK residual ||x(s) - k(q)|| [m]
inside the joint limits:

1. a sweep along s, each sample warm-started from the previous sample's solution by a few
   Newton iterations (a reachable loop converges in two or three per sample);
2. where Newton fails, a bounded least-squares IK (``scipy.optimize.least_squares``, trust
   region reflective, on q itself, or on the tangent v of q = integrate(q_ref, v) when the
   configuration space is not a vector space) gives the best residual near the warm start;
3. failed samples are retried warm-started backwards from the next reachable sample (the
   loop is closed), then from random configurations drawn from an explicit, seeded
   ``numpy.random.Generator``; a restart that succeeds seeds its neighbours again.

Unlike :func:`~.problem.check_reach` (a necessary condition from the sum of link offsets),
this finds loops that joint limits or the arm's geometry put partly out of reach.
:func:`shrink_until_reachable` halves a loop spec until the check passes.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from .._values import ArrayValue
from ..errors import InvalidOptionError
from ..kinematics import Arm, start_posture
from ..loops import LoopSpec, XLoop
from .native import newton_batch
from .newton import NewtonOptions

#: Default IK residual [m] below which a loop point counts as reached. Far above what
#: Newton reaches on a reachable point (~1e-12 m), far below the band's default tracking
#: tolerance (``BandOptions().tolerance`` = 1e-3 m): a point missed by more than 0.1 mm is
#: a point the band cannot track either.
REACH_TOLERANCE = 1e-4

#: Newton of the warm-started sweep: no null-space term, a step cap, joint limits on.
_SWEEP_NEWTON = NewtonOptions(tolerance=1e-9, max_iterations=12, eta=0.0, max_step=0.5)


@dataclass(frozen=True, eq=False)
class ReachReport(ArrayValue):
    """Outcome of :func:`check_loop_reach`.

    Attributes:
        s: the arc lengths checked [m], increasing.
        residual: the smallest IK residual ||x(s) - k(q)|| found at each s [m].
        configurations: the configuration of that residual at each s, (len(s), nq).
        tolerance: residual [m] above which a sample is out of reach.
        reachable: every sample is within ``tolerance``.
        unreachable_ranges: (s_from, s_to, worst residual) [m] of each run of consecutive
            samples out of reach.
        seconds: wall-clock time of the check [s].
    """

    s: np.ndarray
    residual: np.ndarray
    configurations: np.ndarray
    tolerance: float
    reachable: bool
    unreachable_ranges: tuple[tuple[float, float, float], ...]
    seconds: float = field(default=0.0, compare=False)

    @property
    def worst(self) -> float:
        """The largest residual over the samples [m]."""
        return float(np.max(self.residual)) if len(self.residual) else 0.0

    def message(self) -> str:
        """One sentence: within reach, or the s ranges out of reach and by how much."""
        if self.reachable:
            return (
                f"the loop is within reach at all {len(self.s)} samples (largest IK residual "
                f"{self.worst:.2g} m, tolerance {self.tolerance:g} m)"
            )
        ranges = ", ".join(
            f"[{a:.3g}, {b:.3g}] m (up to {_length(r)})" for a, b, r in self.unreachable_ranges
        )
        return f"the loop is out of reach for s in {ranges}"


def _length(value: float) -> str:
    """A distance [m] in cm, mm or m, two significant digits."""
    if value >= 1.0:
        return f"{value:.2g} m"
    if value >= 1e-2:
        return f"{100 * value:.2g} cm"
    return f"{1000 * value:.2g} mm"


class _IK:
    """Bounded IK of one arm: Newton first, then least squares on the residual."""

    def __init__(self, arm: Arm, joint_limits: bool):
        self.arm = arm
        self.joint_limits = joint_limits
        self.newton = replace(_SWEEP_NEWTON, joint_limits=joint_limits)

    def clamp(self, q: np.ndarray) -> np.ndarray:
        return self.arm.limits.clamp(q) if self.joint_limits else np.array(q, dtype=float)

    def newton_only(self, q: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, float]:
        found, _, error = newton_batch(self.arm, self.clamp(q), target, self.newton, threads=1)
        return found[0], float(error[0])  # newton_solve's run, in C++

    def solve(
        self, q: np.ndarray, target: np.ndarray, tolerance: float
    ) -> tuple[np.ndarray, float]:
        """Best (q, residual) from ``q``: Newton, then least squares if Newton misses."""
        q_newton, error = self.newton_only(q, target)
        if error <= tolerance:
            return q_newton, error
        q_ls, error_ls = self.least_squares(q_newton, target)
        return (q_ls, error_ls) if error_ls < error else (q_newton, error)

    def least_squares(self, q: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, float]:
        from scipy.optimize import least_squares as scipy_least_squares  # only where Newton misses

        arm = self.arm
        x0, lower, upper, to_q = arm.chart(self.clamp(q), bounded=self.joint_limits)
        bounded = bool(np.isfinite(lower).any() or np.isfinite(upper).any())
        result = scipy_least_squares(
            lambda x: arm.residual(to_q(x), target),
            np.clip(x0, lower, upper),
            jac=lambda x: -arm.jacobian(to_q(x)),
            bounds=(lower, upper) if bounded else (-np.inf, np.inf),
            method="trf",
            x_scale=1.0,
            ftol=1e-10,
            xtol=1e-10,
            gtol=1e-10,
            max_nfev=60,
        )
        q_best = self.clamp(to_q(result.x))
        return q_best, float(np.linalg.norm(arm.residual(q_best, target)))


def reach_samples(loop: XLoop, samples: int) -> np.ndarray:
    """``samples`` evenly spaced s in [0, s_max) and the farthest point's s, sorted [m]."""
    s = np.linspace(0.0, loop.s_max, samples, endpoint=False)
    return np.unique(np.concatenate([s, [loop.farthest_s]]))


def check_loop_reach(
    arm: Arm,
    loop: XLoop,
    samples: int = 32,
    restarts: int = 8,
    rng: np.random.Generator | None = None,
    q_start: np.ndarray | None = None,
    tolerance: float = REACH_TOLERANCE,
    joint_limits: bool = True,
) -> ReachReport:
    """Check that the arm reaches every point of the loop within ``tolerance``.

    Args:
        arm: the arm.
        loop: the X-loop (its points must have the arm's target size).
        samples: evenly spaced arc lengths checked (the farthest point is added).
        restarts: random configurations tried at each sample the warm starts miss.
        rng: generator of the restarts (default: ``numpy.random.default_rng(0)``).
        q_start: configuration the sweep starts from (default: the arm's start posture;
            for a tool-frame loop, the posture it was built at).
        tolerance: IK residual [m] above which a point is out of reach
            (default :data:`REACH_TOLERANCE`).
        joint_limits: keep bounded joints inside their limits.

    Returns:
        The :class:`ReachReport` (``reachable`` False names the s ranges out of reach).

    Raises:
        InvalidOptionError: ``samples`` < 1, ``restarts`` < 0 or ``tolerance`` <= 0.
    """
    if not samples >= 1:
        raise InvalidOptionError(f"reach check samples must be at least 1, got {samples}")
    if not restarts >= 0:
        raise InvalidOptionError(f"reach check restarts must be >= 0, got {restarts}")
    if not (np.isfinite(tolerance) and tolerance > 0):
        raise InvalidOptionError(f"reach check tolerance must be positive [m], got {tolerance}")
    began = time.perf_counter()
    rng = np.random.default_rng(0) if rng is None else rng
    q0 = start_posture(arm) if q_start is None else arm.check_configuration(q_start)
    ik = _IK(arm, joint_limits)
    s = reach_samples(loop, samples)
    targets = loop.point(s)
    n = len(s)
    Q = np.empty((n, arm.nq))
    residual = np.full(n, np.inf)

    def attempt(k: int, q: np.ndarray) -> bool:
        """Solve sample k from q; keep it if better; True when k is now reached."""
        q_new, error = ik.solve(q, targets[k], tolerance)
        if error < residual[k]:
            Q[k], residual[k] = q_new, error
        return bool(residual[k] <= tolerance)

    def sweep(k: int, step: int) -> None:
        """Warm-start the unreached samples after reached sample k, in direction step."""
        j = k + step
        while 0 <= j < n and residual[j] > tolerance:
            if not attempt(j, Q[j - step]):
                return
            j += step

    q = q0  # 1. forward sweep, each sample warm-started from the one before
    for k in range(n):
        attempt(k, q)
        q = Q[k]
    # 2. backwards from each reached sample into the unreached one before it (closed loop:
    # the sample before s = 0 is the last one)
    for k in range(n):
        if residual[k] <= tolerance and residual[k - 1] > tolerance:
            if k == 0:
                if attempt(n - 1, Q[0]):
                    sweep(n - 1, -1)
            else:
                sweep(k, -1)
    # 3. random restarts where the warm starts missed; a success seeds its neighbours
    for k in range(n):
        if residual[k] <= tolerance:
            continue
        for _ in range(restarts):
            q_new, error = ik.newton_only(arm.random_configuration(rng), targets[k])
            if error < residual[k]:
                Q[k], residual[k] = q_new, error
            if residual[k] <= tolerance:
                break
        if restarts and residual[k] > tolerance:  # least squares from the best one found
            attempt(k, Q[k])
        if residual[k] <= tolerance:
            sweep(k, 1)
            sweep(k, -1)
    reached = residual <= tolerance
    return ReachReport(
        s=s,
        residual=residual,
        configurations=Q,
        tolerance=float(tolerance),
        reachable=bool(reached.all()),
        unreachable_ranges=_ranges(s, residual, reached),
        seconds=time.perf_counter() - began,
    )


def _ranges(
    s: np.ndarray, residual: np.ndarray, reached: np.ndarray
) -> tuple[tuple[float, float, float], ...]:
    """(s_from, s_to, worst residual) of each run of consecutive unreached samples."""
    out: list[tuple[float, float, float]] = []
    k, n = 0, len(s)
    while k < n:
        if reached[k]:
            k += 1
            continue
        j = k
        while j + 1 < n and not reached[j + 1]:
            j += 1
        out.append((float(s[k]), float(s[j]), float(np.max(residual[k : j + 1]))))
        k = j + 1
    return tuple(out)


def shrink_until_reachable(
    arm: Arm,
    loop_spec: LoopSpec,
    q_start: np.ndarray | None = None,
    max_halvings: int = 4,
    samples: int = 32,
    restarts: int = 8,
    rng: np.random.Generator | None = None,
    tolerance: float = REACH_TOLERANCE,
    joint_limits: bool = True,
) -> tuple[XLoop, LoopSpec, ReachReport, int]:
    """Build the loop of ``loop_spec`` and halve it until :func:`check_loop_reach` passes.

    Args:
        arm: the arm.
        loop_spec: the loop (typically in the tool frame: halving keeps its start).
        q_start: the start posture the loop is built at and the check starts from
            (default: :func:`~rik_pin.kinematics.start_posture`).
        max_halvings: give up halving after this many (the last loop is returned).
        samples: as in :func:`check_loop_reach`.
        restarts: as in :func:`check_loop_reach`.
        rng: generator of every check's restarts (default: ``default_rng(0)``).
        tolerance: as in :func:`check_loop_reach` [m].
        joint_limits: as in :func:`check_loop_reach`.

    Returns:
        (loop, its spec, its reach report, number of halvings); the report says whether the
        last loop is reachable.
    """
    if not max_halvings >= 0:
        raise InvalidOptionError(f"max_halvings must be >= 0, got {max_halvings}")
    q = start_posture(arm) if q_start is None else arm.check_configuration(q_start)
    rng = np.random.default_rng(0) if rng is None else rng
    spec = loop_spec
    halvings = 0
    while True:
        loop = spec.build(arm, q)
        report = check_loop_reach(
            arm, loop, samples, restarts, rng, q, tolerance=tolerance, joint_limits=joint_limits
        )
        if report.reachable or halvings >= max_halvings:
            return loop, spec, report, halvings
        spec = spec.scaled(0.5)
        halvings += 1
