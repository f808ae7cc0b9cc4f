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

import numpy as np

from ..errors import OffLoopConfigurationError
from ..kinematics import Arm
from ..loops import XLoop
from .native import Backend, solve_native
from .newton import newton_solve
from .options import BandOptions, Criterion
from .problem import Problem
from .qloop import QLoop, StopReason
from .tracking import TrackingError, segment_error

#: Relative and absolute [m] gaps under which two segment errors count as equal.
TIE, TIE_ABS = 1e-9, 1e-14


def _worst(segments: list[TrackingError]) -> int:
    """The first segment whose error is within :data:`TIE` (or :data:`TIE_ABS`) of the largest.

    The two halves of an out-and-back line are mirror images whose errors differ only by
    rounding; the tie rule makes the choice independent of it (and of the backend).
    """
    largest = max(e.max_error for e in segments)
    floor = (1.0 - TIE) * largest - TIE_ABS
    return next(k for k, e in enumerate(segments) if e.max_error >= floor)


def _points_for(options: BandOptions, length: float, s_max: float) -> int:
    return max(options.points_per_segment, int(np.ceil(options.resolution * length / s_max)))


def solve_problem(problem: Problem, q0: np.ndarray) -> QLoop:
    """Solve the band of a validated :class:`Problem` from the entry configuration ``q0``.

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
    segments: list[TrackingError] = [
        segment_error(arm, loop, 0.0, q0, s_max, q0, _points_for(options, s_max, s_max))
    ]
    iterations = steps = 0
    q_m = np.full(arm.nq, np.nan)
    status, message = StopReason.CONVERGED, ""
    use_max = options.criterion is Criterion.MAX
    while True:
        worst = _worst(segments)
        measure = segments[worst].max_error if use_max else sum(e.integral_error for e in segments)
        if measure <= options.tolerance:
            message = f"tracking error {measure:.3g} within tolerance {options.tolerance:g}"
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
        if not result.converged:
            status, message = _failure(arm, options, result.q, result.error, s_star)
            break
        if steps == 1:
            q_m = result.q.copy()
        s_nodes.insert(worst + 1, s_star)
        q_nodes.insert(worst + 1, result.q)
        segments[worst : worst + 1] = [
            segment_error(
                arm, loop, s_a, q_a, s_star, result.q, _points_for(options, s_star - s_a, s_max)
            ),
            segment_error(
                arm, loop, s_star, result.q, s_b, q_b, _points_for(options, s_b - s_star, s_max)
            ),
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
    )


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
    backend: Backend | str = Backend.NATIVE,
) -> QLoop:
    """Solve the repeatable IK task for ``loop`` from the entry configuration ``q0``.

    Args:
        arm: the arm.
        loop: the X-loop, of the arm's target size.
        q0: entry configuration with k(q0) = x(0) (within ``options.entry_tolerance``).
        options: solver options.
        backend: ``native`` (C++, the default) or ``python`` (this module, the reference).

    Returns:
        QLoop; a loop that does not converge carries its reason in ``status``.

    Raises:
        DimensionError: q0 or the loop does not match the arm.
        UnreachableTargetError: the loop leaves the workspace.
        OffLoopConfigurationError: q0 is not on the loop's start.
    """
    problem = Problem(arm, loop, options)
    if Backend.parse(backend) is Backend.PYTHON:
        return solve_problem(problem, q0)
    result = solve_native(arm, loop, arm.check_configuration(q0)[None], options, threads=1)[0]
    if result.status is StopReason.REJECTED:  # the native entry check, same message
        raise OffLoopConfigurationError(result.message)
    return result
