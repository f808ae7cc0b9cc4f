"""Elastic-band repeatable inverse kinematics (Algorithms 1 and 2 of the paper).

The band is a list of nodes (s_k, q_k), starting as the one-point loop
((0, q0), (s_max, q0)). Its continuous form L_cont(s) interpolates the nodes linearly
(``pin.interpolate``). Each band step finds the loop point x(s*) worst tracked by
k(L_cont(s)), starts Newton (eq. 5) from L_cont(s*) = interpolate(q_j, q_j+1, lambda)
with lambda = (s* - s_j) / (s_j+1 - s_j) (the band's own interpolation; the paper's eq. 6
writes the weights the other way round), minimises f(q) = ||q - q_j|| + ||q - q_j+1|| in
the null space, and inserts (s*, q) between its neighbours. It stops once the tracking
error is within tolerance. The result is closed by construction: the first and last nodes
are both q0.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from enum import Enum
from typing import NamedTuple

import numpy as np
from tqdm.auto import tqdm

from .errors import (
    DimensionError,
    OffLoopConfigurationError,
    RikError,
    UnknownChoiceError,
    UnreachableTargetError,
)
from .loops import XLoop
from .newton import NewtonOptions, newton_solve, newton_solve_batch
from .robot import Arm

CRITERIA = ("integral", "max")


class StopReason(str, Enum):
    """Why the band stopped."""

    CONVERGED = "converged"
    NODE_CAP = "node_cap"
    NEWTON_FAILED = "newton_failed"
    STALLED = "stalled"
    JOINT_LIMITS = "joint_limits"
    REJECTED = "rejected"


@dataclass(frozen=True)
class BandOptions:
    """Options of the elastic-band solver.

    The default Newton step is capped at ``newton.max_step`` = 0.25 rad per iteration and
    keeps bounded joints inside their limits (``newton.joint_limits``; a loop that cannot
    stay inside stops with :attr:`StopReason.JOINT_LIMITS`); :meth:`without_limits` ignores
    them, as the paper does.
    Plain Newton (xi = 1, no cap, the paper's eq. 5) sometimes jumps across the self-motion
    manifold from a poor start and returns a closed loop thousands of degrees long; the cap
    keeps each inserted node on the branch of its neighbours at the cost of a few extra
    iterations. :meth:`faithful` gives the uncapped variant.

    Attributes:
        tolerance: stop when the tracking error is below this: [m] for ``criterion='max'``
            (largest pointwise ||x(s) - k(L_cont(s))||), [m^2] for ``'integral'`` (eq. 4).
        criterion: ``'max'`` (default, bounds the integral too: integral <= max * s_max)
            or ``'integral'`` (the paper's Step 4).
        newton: options of each Newton run (eq. 5); its tolerance is the paper's delta [m].
        max_nodes: give up when the band has this many nodes.
        points_per_segment: tracking error is evaluated at this many equal steps inside each
            band segment (at least); the error of a segment is smooth between nodes.
        resolution: the whole loop is evaluated on at least this many points.
        min_segment: a segment shorter than this [m] in s is not split again (stalled).
        entry_tolerance: an entry configuration with ||k(q0) - x(0)|| above this [m] is
            rejected; below it, q0 is first polished by Newton to ``newton.tolerance``.

    """

    tolerance: float = 1e-3
    criterion: str = "max"
    newton: NewtonOptions = field(default_factory=NewtonOptions)
    max_nodes: int = 2000
    points_per_segment: int = 16
    resolution: int = 256
    min_segment: float = 1e-7
    entry_tolerance: float = 1e-3

    def __post_init__(self):
        if self.criterion not in CRITERIA:
            raise UnknownChoiceError("stopping criterion", self.criterion, CRITERIA)
        if self.tolerance <= 0:
            raise ValueError(f"tolerance must be positive, got {self.tolerance}")

    @classmethod
    def faithful(cls, **overrides) -> BandOptions:
        """The paper's plain Newton: xi = 1, no cap on the step norm, joint limits ignored."""
        newton = replace(NewtonOptions(), max_step=None, xi=1.0, joint_limits=False)
        return cls(newton=newton, **overrides)

    def without_limits(self) -> BandOptions:
        """These options with joint limits ignored, as in the paper."""
        return replace(self, newton=replace(self.newton, joint_limits=False))

    def to_dict(self) -> dict:
        """JSON-ready copy of the options."""
        return {
            "tolerance": self.tolerance,
            "criterion": self.criterion,
            "newton": vars(self.newton).copy(),
            "max_nodes": self.max_nodes,
            "points_per_segment": self.points_per_segment,
            "resolution": self.resolution,
            "min_segment": self.min_segment,
            "entry_tolerance": self.entry_tolerance,
        }


class TrackingError(NamedTuple):
    """Tracking error of a band: largest pointwise [m], where [m of s], and integral [m^2]."""

    max_error: float
    s_at_max: float
    integral_error: float


@dataclass(frozen=True)
class QLoop:
    """A solved (or abandoned) Q-loop.

    Attributes:
        s: node parameters s_k [m], increasing from 0 to s_max.
        q: node configurations q_k, shape (K, nq); q[0] and q[-1] are both q0.
        x: node targets x(s_k) [m], shape (K, m).
        length_rad: L = sum ||difference(q_k, q_k+1)|| [rad].
        max_error: largest ||x(s) - k(L_cont(s))|| on the evaluation grid [m].
        integral_error: integral of that error over s (eq. 4) [m^2].
        newton_iterations: Newton iterations over all band steps.
        band_steps: Newton runs (one per inserted node, plus a failed one if any).
        status: why the band stopped.
        message: a sentence on the stop.
        q_m: configuration of the first band step (the Newton point for the loop point
            farthest from x(0)); NaN where that first step failed.

    """

    s: np.ndarray
    q: np.ndarray
    x: np.ndarray
    length_rad: float
    max_error: float
    integral_error: float
    newton_iterations: int
    band_steps: int
    status: StopReason
    message: str
    q_m: np.ndarray

    @property
    def length_deg(self) -> float:
        """L in degrees."""
        return float(np.degrees(self.length_rad))

    @property
    def node_count(self) -> int:
        """Number of nodes K."""
        return len(self.s)

    @property
    def converged(self) -> bool:
        """Whether the loop tracks the X-loop within tolerance."""
        return self.status is StopReason.CONVERGED

    @property
    def q0(self) -> np.ndarray:
        """Entry configuration."""
        return self.q[0]

    @classmethod
    def rejected(cls, loop: XLoop, q0: np.ndarray, reason: str) -> QLoop:
        """A loop that was never solved because its entry was rejected (reason given)."""
        q0 = np.asarray(q0, dtype=float)
        s = np.array([0.0, loop.s_max])
        return cls(
            s=s,
            q=np.array([q0, q0]),
            x=loop.point(s),
            length_rad=float("nan"),
            max_error=float("nan"),
            integral_error=float("nan"),
            newton_iterations=0,
            band_steps=0,
            status=StopReason.REJECTED,
            message=reason,
            q_m=np.full(len(q0), np.nan),
        )

    @classmethod
    def from_dict(cls, record: dict) -> QLoop:
        """Rebuild a QLoop from :meth:`to_dict` output (a results file entry)."""
        nodes = record["nodes"]
        return cls(
            s=np.asarray(nodes["s"], dtype=float),
            q=np.asarray(nodes["q"], dtype=float),
            x=np.asarray(nodes["x"], dtype=float),
            length_rad=_float(record["length_rad"]),
            max_error=_float(record["max_error"]),
            integral_error=_float(record["integral_error"]),
            newton_iterations=int(record.get("newton_iterations", 0)),
            band_steps=int(record.get("band_steps", 0)),
            status=StopReason(record["status"]),
            message=record.get("message", ""),
            q_m=np.array([np.nan if v is None else v for v in record["q_m"]], dtype=float),
        )

    def to_dict(self) -> dict:
        """JSON-ready copy (NaN becomes null)."""
        return {
            "q0": self.q0.tolist(),
            "status": self.status.value,
            "message": self.message,
            "length_rad": _json_float(self.length_rad),
            "length_deg": _json_float(self.length_deg),
            "max_error": _json_float(self.max_error),
            "integral_error": _json_float(self.integral_error),
            "newton_iterations": self.newton_iterations,
            "band_steps": self.band_steps,
            "node_count": self.node_count,
            "q_m": [_json_float(v) for v in self.q_m],
            "nodes": {"s": self.s.tolist(), "q": self.q.tolist(), "x": self.x.tolist()},
        }


def _json_float(value: float) -> float | None:
    return float(value) if np.isfinite(value) else None


def _float(value: float | None) -> float:
    return float("nan") if value is None else float(value)


def _segment_error(
    arm: Arm, loop: XLoop, s_a: float, q_a: np.ndarray, s_b: float, q_b: np.ndarray, points: int
) -> tuple[float, float, float]:
    """Max error, its s, and the trapezoid integral of the error over one segment."""
    ts = np.linspace(0.0, 1.0, points + 1)
    s = s_a + ts * (s_b - s_a)
    configurations = arm.interpolate_batch(q_a, q_b, ts)
    errors = arm.tracking_errors(configurations, loop.point(s))
    k = int(np.argmax(errors[1:-1])) + 1
    integral = float(np.sum(0.5 * (errors[1:] + errors[:-1])) * (s_b - s_a) / points)
    return float(errors[k]), float(s[k]), integral


def _points_for(options: BandOptions, length: float, s_max: float) -> int:
    return max(options.points_per_segment, int(np.ceil(options.resolution * length / s_max)))


def tracking_error(
    arm: Arm, loop: XLoop, s: np.ndarray, q: np.ndarray, points_per_segment: int = 64
) -> TrackingError:
    """Tracking error of the band with nodes (s, q), each segment at ``points_per_segment``."""
    best = (0.0, 0.0)
    integral = 0.0
    for k in range(len(s) - 1):
        e, at, part = _segment_error(arm, loop, s[k], q[k], s[k + 1], q[k + 1], points_per_segment)
        integral += part
        if e > best[0]:
            best = (e, at)
    return TrackingError(best[0], best[1], integral)


def check_entry(
    arm: Arm, loop: XLoop, q0: np.ndarray, options: BandOptions = BandOptions()
) -> np.ndarray:  # noqa: B008
    """Check k(q0) = x(0) within ``entry_tolerance`` and polish q0 to the Newton tolerance.

    Raises:
        OffLoopConfigurationError: ||k(q0) - x(0)|| > ``entry_tolerance``.

    """
    q0 = arm.check_configuration(q0)
    x0 = loop.start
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


def check_reach(arm: Arm, loop: XLoop, samples: int = 256) -> None:
    """Raise if a loop point is farther from the arm's first joint than the arm can reach.

    A necessary condition only (the sum of link offsets bounds the reach), so it never
    rejects a loop the arm can follow.

    Raises:
        UnreachableTargetError: the loop leaves the workspace (names the point and the reach).
    """
    s = np.linspace(0.0, loop.s_max, samples)
    base = arm.base_position[: min(3, arm.target_size)]
    positions = loop.point(s)[:, : len(base)]
    distance = np.linalg.norm(positions - base, axis=1)
    k = int(np.argmax(distance))
    if distance[k] > arm.reach + 1e-9:
        raise UnreachableTargetError(
            f"the loop leaves the workspace: x(s={s[k]:.4g}) = "
            f"{np.round(positions[k], 4).tolist()} is {distance[k]:.4g} m from the base, "
            f"beyond the arm's reach of {arm.reach:.4g} m"
        )


def first_band_step(
    arm: Arm,
    loop: XLoop,
    q0: np.ndarray,
    options: BandOptions = BandOptions(),  # noqa: B008
) -> np.ndarray:
    """q_m: the Newton point from q0 for the loop point farthest from x(0).

    Returns NaNs where Newton fails.
    """
    s_m = loop.farthest_s
    result = newton_solve(arm, q0, loop.point(np.array([s_m]))[0], options.newton, anchors=(q0, q0))
    return result.q if result.converged else np.full(arm.nq, np.nan)


def first_band_steps(
    arm: Arm,
    loop: XLoop,
    configurations: np.ndarray,
    options: BandOptions = BandOptions(),  # noqa: B008
) -> np.ndarray:
    """:func:`first_band_step` for stacked entries (N, nq), batched; NaN rows where it fails."""
    configurations = np.atleast_2d(np.asarray(configurations, dtype=float))
    target = loop.point(np.array([loop.farthest_s]))[0]
    Q, converged, _ = newton_solve_batch(
        arm, configurations, target, options.newton, anchors=(configurations, configurations)
    )
    Q[~converged] = np.nan
    return Q


class CoarseBand(NamedTuple):
    """The first three nodes of a coarse band from each entry (N rows each; NaN where Newton fails).

    ``q_m`` is the first band step at s_m (the point farthest from x(0)); ``q_first`` and
    ``q_second`` are the Newton points at s_m / 2 and (s_m + s_max) / 2 started from the
    midpoints of (q0, q_m) and (q_m, q0), as the band's next two steps would start them.
    """

    q_m: np.ndarray
    q_first: np.ndarray
    q_second: np.ndarray
    s: tuple[float, float, float]


def coarse_band_steps(
    arm: Arm,
    loop: XLoop,
    configurations: np.ndarray,
    options: BandOptions = BandOptions(),  # noqa: B008
    q_m: np.ndarray | None = None,
) -> CoarseBand:
    """q_m (unless given) and the two half-way nodes of a three-step band, batched."""
    configurations = np.atleast_2d(np.asarray(configurations, dtype=float))
    if q_m is None:
        q_m = first_band_steps(arm, loop, configurations, options)
    s_m = loop.farthest_s
    s_first, s_second = 0.5 * s_m, 0.5 * (s_m + loop.s_max)
    ok = np.all(np.isfinite(q_m), axis=1)
    halves = []
    for s_value, (a, b) in ((s_first, (configurations, q_m)), (s_second, (q_m, configurations))):
        out = np.full_like(configurations, np.nan)
        if np.any(ok):
            starts = np.array(
                [arm.interpolate(x, y, 0.5) for x, y in zip(a[ok], b[ok], strict=True)]
            )
            target = loop.point(np.array([s_value]))[0]
            Q, converged, _ = newton_solve_batch(
                arm, starts, target, options.newton, anchors=(a[ok], b[ok])
            )
            Q[~converged] = np.nan
            out[ok] = Q
        halves.append(out)
    return CoarseBand(q_m, halves[0], halves[1], (s_first, s_m, s_second))


def _joints_at_limits(arm: Arm, q: np.ndarray) -> list[str]:
    names = []
    for joint_id, joint in enumerate(arm.model.joints):
        if joint_id == 0 or joint.nq != 1:
            continue
        i = joint.idx_q
        if q[i] <= arm.lower[i] + 1e-12 or q[i] >= arm.upper[i] - 1e-12:
            names.append(arm.model.names[joint_id])
    return names


def solve(
    arm: Arm,
    loop: XLoop,
    q0: np.ndarray,
    options: BandOptions = BandOptions(),  # noqa: B008 - frozen, immutable
) -> QLoop:
    """Solve the repeatable IK task for ``loop`` from the entry configuration ``q0``.

    Args:
        arm: the arm.
        loop: the X-loop, of the arm's task dimension.
        q0: entry configuration with k(q0) = x(0) (within ``options.entry_tolerance``).
        options: solver options.

    Returns:
        QLoop; a loop that does not converge carries its reason in ``status``.

    Raises:
        OffLoopConfigurationError: q0 is not on the loop's start.
        DimensionError: q0 or the loop does not match the arm.

    """
    if loop.dim != arm.target_size:
        raise DimensionError(
            f"the loop's points have {loop.dim} coordinates but the task map {arm.task!r} "
            f"(m = {arm.m}) takes targets of {arm.target_size}"
        )
    check_reach(arm, loop)
    q0 = check_entry(arm, loop, q0, options)
    s_max = loop.s_max
    s_nodes = [0.0, s_max]
    q_nodes = [q0, q0.copy()]
    first = _segment_error(arm, loop, 0.0, q0, s_max, q0, _points_for(options, s_max, s_max))
    seg_max, seg_at, seg_int = [first[0]], [first[1]], [first[2]]
    iterations = 0
    steps = 0
    q_m = np.full(arm.nq, np.nan)
    status, message = StopReason.CONVERGED, ""
    use_max = options.criterion == "max"
    while True:
        worst = max(range(len(seg_max)), key=seg_max.__getitem__)
        measure = seg_max[worst] if use_max else sum(seg_int)
        if measure <= options.tolerance:
            message = f"tracking error {measure:.3g} within tolerance {options.tolerance:g}"
            break
        if len(s_nodes) >= options.max_nodes:
            status = StopReason.NODE_CAP
            message = f"reached {options.max_nodes} nodes with tracking error {measure:.3g}"
            break
        s_a, s_b = s_nodes[worst], s_nodes[worst + 1]
        s_star = seg_at[worst]
        if min(s_star - s_a, s_b - s_star) < options.min_segment:
            status = StopReason.STALLED
            message = f"segment [{s_a:.6g}, {s_b:.6g}] cannot be split further"
            break
        q_a, q_b = q_nodes[worst], q_nodes[worst + 1]
        lam = (s_star - s_a) / (s_b - s_a)
        start = arm.interpolate(q_a, q_b, lam)
        target = loop.point(np.array([s_star]))[0]
        result = newton_solve(arm, start, target, options.newton, anchors=(q_a, q_b))
        iterations += result.iterations
        steps += 1
        if not result.converged:
            at_limit = _joints_at_limits(arm, result.q) if options.newton.joint_limits else []
            if at_limit:
                status = StopReason.JOINT_LIMITS
                message = (
                    f"x(s*={s_star:.6g}) cannot be reached inside the joint limits "
                    f"(at a limit: {', '.join(at_limit)}; error {result.error:.3g} m)"
                )
            else:
                status = StopReason.NEWTON_FAILED
                message = (
                    f"Newton did not reach x(s*={s_star:.6g}) within "
                    f"{options.newton.max_iterations} iterations (error {result.error:.3g} m)"
                )
            break
        if steps == 1:
            q_m = result.q.copy()
        s_nodes.insert(worst + 1, s_star)
        q_nodes.insert(worst + 1, result.q)
        left = _segment_error(
            arm, loop, s_a, q_a, s_star, result.q, _points_for(options, s_star - s_a, s_max)
        )
        right = _segment_error(
            arm, loop, s_star, result.q, s_b, q_b, _points_for(options, s_b - s_star, s_max)
        )
        seg_max[worst : worst + 1] = [left[0], right[0]]
        seg_at[worst : worst + 1] = [left[1], right[1]]
        seg_int[worst : worst + 1] = [left[2], right[2]]
    s_arr = np.array(s_nodes)
    q_arr = np.array(q_nodes)
    return QLoop(
        s=s_arr,
        q=q_arr,
        x=loop.point(s_arr),
        length_rad=arm.path_length(q_arr),
        max_error=float(max(seg_max)),
        integral_error=float(sum(seg_int)),
        newton_iterations=iterations,
        band_steps=steps,
        status=status,
        message=message,
        q_m=q_m,
    )


def solve_all(
    arm: Arm,
    loop: XLoop,
    entry_configurations: np.ndarray,
    options: BandOptions = BandOptions(),  # noqa: B008 - frozen, immutable
    progress: bool = False,
) -> list[QLoop]:
    """Solve the loop from every entry configuration, in order.

    A candidate that fails (its entry is rejected with a :class:`~rik_pin.errors.RikError`, or
    the kinematics raise) is recorded as a :attr:`StopReason.REJECTED` loop with the reason,
    and the sweep goes on.
    """
    results = []
    for q0 in tqdm(entry_configurations, desc="solving loops", unit="loop", disable=not progress):
        try:
            results.append(solve(arm, loop, q0, options))
        except RikError as exc:
            results.append(QLoop.rejected(loop, q0, str(exc)))
        except (ValueError, RuntimeError, np.linalg.LinAlgError) as exc:  # e.g. from Pinocchio
            results.append(QLoop.rejected(loop, q0, f"{type(exc).__name__}: {exc}"))
    return results
