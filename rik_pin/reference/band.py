"""Elastic-band repeatable inverse kinematics (Algorithms 1 and 2 of the paper) in Python.

The readable form of ``native/src/band.cpp``, which :func:`rik_pin.solver.solve` runs; the
tests compare the two. The band is a list of nodes (s_k, q_k), starting as the one-point
loop ((0, q0), (s_max, q0)). Its continuous form L_cont(s) interpolates the nodes linearly
(``pin.interpolate``). Each band step finds the loop point x(s*) worst tracked by
k(L_cont(s)), starts Newton (eq. 5) from L_cont(s*) = interpolate(q_j, q_j+1, lambda)
with lambda = (s* - s_j) / (s_j+1 - s_j) (the band's own interpolation; the paper's eq. 6
writes the weights the other way round), minimises f(q) = ||q - q_j|| + ||q - q_j+1|| in
the null space, and inserts (s*, q) between its neighbours. When that Newton run fails,
continuation (:func:`continuation`) walks to x(s*) from the nearer neighbour before the band
gives up. It stops once the tracking error is within tolerance. The result is closed by
construction: the first and last nodes are both q0. The tracking error of a segment is
checked by ``options.tracking``: on the dense grid (:func:`~rik_pin.solver.segment_error`)
or by the certified bound (:func:`.bound.segment_bound`, the node errors computed once per
node).

Each band step takes three decisions by comparing floats: which segment is worst
(:func:`_worst`), which grid point of it is worst (an argmax), and whether the error is
within tolerance. Two implementations that round differently can decide them differently
when the compared values lie within rounding of each other; :func:`solve_problem` can
report how close every decision came (``margins``), so that a test can tell such a tie
from a disagreement.
"""

from __future__ import annotations

import numpy as np

from ..errors import RikError
from ..kinematics import Arm
from ..loops import XLoop
from ..solver import BandOptions, Criterion, Problem, QLoop, StopReason, newton_solve
from ..solver.tracking import TrackingError, segment_error
from .bound import Sample, samples, segment_bound, uses_bound

#: Relative and absolute [m] gaps under which two segment errors count as equal.
TIE, TIE_ABS = 1e-9, 1e-14


def _floor(segments: list[TrackingError]) -> float:
    """The error [m] at or above which a segment counts as the worst (see :func:`_worst`)."""
    return (1.0 - TIE) * max(e.max_error for e in segments) - TIE_ABS


def _worst(segments: list[TrackingError]) -> int:
    """The first segment whose error is within :data:`TIE` (or :data:`TIE_ABS`) of the largest.

    The two halves of an out-and-back line are mirror images whose errors differ only by
    rounding; the tie rule makes the choice independent of it.
    """
    floor = _floor(segments)
    return next(k for k, e in enumerate(segments) if e.max_error >= floor)


def _points_for(options: BandOptions, length: float, s_max: float) -> int:
    return max(options.points_per_segment, int(np.ceil(options.resolution * length / s_max)))


def solve_problem(problem: Problem, q0: np.ndarray, margins: list[float] | None = None) -> QLoop:
    """Solve the band of a validated :class:`~rik_pin.solver.Problem` from ``q0``.

    Args:
        problem: the arm, the loop and the options, checked.
        q0: the entry configuration.
        margins: if given, receives one value per band step and one for the stop: how close
            the step's float comparisons came to going the other way, relative to the
            compared values (:func:`decision_margin`); 0 is an exact tie.

    Returns:
        QLoop; a loop that does not converge carries its reason in ``status``.

    Raises:
        OffLoopConfigurationError: q0 is not on the loop's start.
        DimensionError: q0 does not match the arm.
    """
    arm, loop, options = problem.arm, problem.loop, problem.options
    q0 = problem.entry(q0)
    s_max = loop.s_max
    s_nodes = [0.0, s_max]
    q_nodes = [q0, q0.copy()]
    bound = uses_bound(arm, loop, options)
    # BOUND: each node's error and each segment's own decision margin (segment_bound)
    node_errors: list[Sample] = []
    own: list[float] = []

    def evaluate(k: int, s_a: float, q_a: np.ndarray, s_b: float, q_b: np.ndarray) -> TrackingError:
        """Segment between nodes k and k + 1 by the band's rule."""
        if not bound:
            return segment_error(
                arm, loop, s_a, q_a, s_b, q_b, _points_for(options, s_b - s_a, s_max)
            )
        error, _, margin = segment_bound(
            arm, loop, options, s_a, q_a, node_errors[k], s_b, q_b, node_errors[k + 1]
        )
        own.append(margin)
        return error

    if bound:
        node_errors = [_node_error(arm, loop, 0.0, q0)] * 2
    segments: list[TrackingError] = [evaluate(0, 0.0, q0, s_max, q0)]
    iterations = steps = recovered = 0
    q_m = np.full(arm.nq, np.nan)
    status, message = StopReason.CONVERGED, ""
    use_max = options.criterion is Criterion.MAX
    while True:
        worst = _worst(segments)
        measure = segments[worst].max_error if use_max else sum(e.integral_error for e in segments)
        if margins is not None:
            margin = decision_margin(problem, s_nodes, q_nodes, segments, measure, bound)
            margins.append(min([margin, *own]))
        if measure <= options.tolerance:
            message = f"tracking error {measure:.3g} within tolerance {options.tolerance:g}"
            if recovered:
                message += f"; band steps recovered by continuation: {recovered}"
            break
        if len(s_nodes) >= options.max_nodes:
            status = StopReason.NODE_CAP
            message = f"reached {options.max_nodes} nodes with tracking error {measure:.3g}"
            break
        s_a, s_b = s_nodes[worst], s_nodes[worst + 1]
        s_star = segments[worst].s_at_max
        if min(s_star - s_a, s_b - s_star) < options.min_segment:
            status = StopReason.STALLED
            message = f"segment [{s_a:.6g}, {s_b:.6g}] cannot be split further"
            break
        q_a, q_b = q_nodes[worst], q_nodes[worst + 1]
        start = arm.interpolate(q_a, q_b, (s_star - s_a) / (s_b - s_a))
        target = loop.point(np.array([s_star]))[0]
        result = newton_solve(arm, start, target, options.newton, anchors=(q_a, q_b))
        iterations += result.iterations
        steps += 1
        q_star = result.q
        if not result.converged:
            near = (s_a, q_a) if s_star - s_a <= s_b - s_star else (s_b, q_b)
            walked, walk_iterations = continuation(problem, near[0], near[1], s_star, (q_a, q_b))
            iterations += walk_iterations
            if walked is None:
                status, message = _failure(arm, options, result.q, result.error, s_star)
                if options.continuation:
                    message += (
                        f"; continuation from s={near[0]:.6g} in {options.continuation} to "
                        f"{options.continuation_max} steps failed too"
                    )
                break
            q_star = walked
            recovered += 1
        if steps == 1:
            q_m = q_star.copy()
        if bound:
            node_errors.insert(worst + 1, _node_error(arm, loop, s_star, q_star))
        s_nodes.insert(worst + 1, s_star)
        q_nodes.insert(worst + 1, q_star)
        segments[worst : worst + 1] = [
            evaluate(worst, s_a, q_a, s_star, q_star),
            evaluate(worst + 1, s_star, q_star, s_b, q_b),
        ]
    s_arr, q_arr = np.array(s_nodes), np.array(q_nodes)
    return QLoop(
        s=s_arr,
        q=q_arr,
        x=loop.point(s_arr),
        length_rad=arm.path_length(q_arr),
        max_error=float(max(e.max_error for e in segments)),
        integral_error=float(sum(e.integral_error for e in segments)),
        newton_iterations=iterations,
        band_steps=steps,
        status=status,
        message=message,
        q_m=q_m,
        recovered_steps=recovered,
    )


def _node_error(arm: Arm, loop: XLoop, s: float, q: np.ndarray) -> Sample:
    """The residual norms of one node (:class:`~rik_pin.reference.bound.Sample`)."""
    return samples(arm, loop, np.array([s]), q[None])[0]


def continuation(
    problem: Problem,
    s_from: float,
    q_from: np.ndarray,
    s_star: float,
    anchors: tuple[np.ndarray, np.ndarray],
) -> tuple[np.ndarray | None, int]:
    """Reach x(s*) from the node (s_from, q_from) through intermediate targets.

    Walks x(s_from + (i / k) (s* - s_from)) for i = 1, ..., k (the last exactly x(s*)),
    each Newton run (eq. 5, with the band step's ``anchors``) started from the previous
    solution; k is ``options.continuation``, doubled after a failed walk while it is at
    most ``options.continuation_max``.

    Returns:
        The configuration at x(s*) (None if every walk failed, or continuation is off) and
        the Newton iterations spent.
    """
    arm, loop, options = problem.arm, problem.loop, problem.options
    iterations = 0
    count = options.continuation
    while 0 < count <= options.continuation_max:
        q = q_from
        for i in range(1, count + 1):
            s = s_star if i == count else s_from + (i / count) * (s_star - s_from)
            result = newton_solve(arm, q, loop.point(np.array([s]))[0], options.newton, anchors)
            iterations += result.iterations
            if not result.converged:
                break
            q = result.q
        else:
            return q, iterations
        count *= 2
    return None, iterations


def decision_margin(
    problem: Problem,
    s_nodes: list[float],
    q_nodes: list[np.ndarray],
    segments: list[TrackingError],
    measure: float,
    bound: bool = False,
) -> float:
    """How close one band step came to deciding otherwise, relative (0: an exact tie).

    The smallest of three gaps, each over the values compared:

    * the argmax of the worst segment: its largest inner grid error minus the next largest
      (not with ``bound``: under ``Tracking.BOUND`` :func:`~rik_pin.reference.bound.
      segment_bound` measures its samples' argmax and its own decisions, and
      :func:`solve_problem` adds those);
    * the tie rule of :func:`_worst`: how far below the floor each earlier segment lies (the
      chosen segment is within :data:`TIE` of the largest by the rule, which is what makes
      mirror-image halves robust; a segment just under the floor is not);
    * the stop: the stopping measure minus the tolerance.
    """
    arm, loop, options = problem.arm, problem.loop, problem.options
    worst = _worst(segments)
    largest, floor = max(e.max_error for e in segments), _floor(segments)
    gaps = [(floor - e.max_error) / largest for e in segments[:worst]]
    gaps.append(abs(measure - options.tolerance) / options.tolerance)
    if bound:
        return float(min(gaps))
    s_a, s_b = s_nodes[worst], s_nodes[worst + 1]
    ts = np.linspace(0.0, 1.0, _points_for(options, s_b - s_a, loop.s_max) + 1)
    grid = arm.interpolate_batch(q_nodes[worst], q_nodes[worst + 1], ts)
    inner = arm.tracking_errors(grid, loop.point(s_a + ts * (s_b - s_a)))[1:-1]
    top, second = np.sort(inner)[::-1][:2]
    gaps.append((top - second) / top if top > 0 else 0.0)
    return float(min(gaps))


def _failure(
    arm: Arm, options: BandOptions, q: np.ndarray, error: float, s_star: float
) -> tuple[StopReason, str]:
    at_limit = arm.limits.at_limit(q) if options.newton.joint_limits else []
    if at_limit:
        return StopReason.JOINT_LIMITS, (
            f"x(s*={s_star:.6g}) cannot be reached inside the joint limits "
            f"(at a limit: {', '.join(at_limit)}; error {error:.3g} m)"
        )
    return StopReason.NEWTON_FAILED, (
        f"Newton did not reach x(s*={s_star:.6g}) within "
        f"{options.newton.max_iterations} iterations (error {error:.3g} m)"
    )


def solve(
    arm: Arm,
    loop: XLoop,
    q0: np.ndarray,
    options: BandOptions = BandOptions(),  # noqa: B008 - frozen, immutable
) -> QLoop:
    """:func:`rik_pin.solver.solve` in Python: the band from ``q0``, for any :class:`XLoop`.

    Raises:
        DimensionError: q0 or the loop does not match the arm.
        UnreachableTargetError: the loop leaves the workspace.
        OffLoopConfigurationError: q0 is not on the loop's start.
    """
    return solve_problem(Problem(arm, loop, options), q0)


def solve_all(
    arm: Arm,
    loop: XLoop,
    entry_configurations: np.ndarray,
    options: BandOptions = BandOptions(),  # noqa: B008 - frozen, immutable
    margins: list[float] | None = None,
) -> list[QLoop]:
    """:func:`rik_pin.solver.solve_all` in Python, one entry after the other.

    An entry that is rejected (a :class:`~rik_pin.errors.RikError`) or on which the
    kinematics raise comes back as a ``rejected`` loop with the reason. ``margins``, if
    given, receives for each entry the smallest :func:`decision_margin` of its band (inf for
    a rejected entry, which takes no decision).
    """
    problem = Problem(arm, loop, options)
    out = []
    for q0 in entry_configurations:
        q = np.asarray(q0, dtype=float)
        steps: list[float] = []
        try:
            out.append(solve_problem(problem, q, steps))
        except RikError as exc:
            out.append(QLoop.rejected(loop, q, str(exc)))
        except (ValueError, RuntimeError, np.linalg.LinAlgError) as exc:  # e.g. from Pinocchio
            out.append(QLoop.rejected(loop, q, f"{type(exc).__name__}: {exc}"))
        if margins is not None:
            margins.append(min(steps, default=float("inf")))
    return out
