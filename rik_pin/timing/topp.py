"""Time-optimal timing of a periodic joint path in the native core (TOPP-RA, C++).

:func:`time_path` is the library's timing of one spline, :func:`time_paths_native` that of
many in one call. ``native/src/topp.cpp`` runs the reachability analysis of Pham and Pham
(2018) with x = sd², each stage a two-variable LP in closed form, in toppra's interpolation
form, with joint velocity, acceleration and, given an arm and ``tau_max``, torque limits
|M(q) qdd + C(q, qd) qd + g(q)| <= tau_max from Pinocchio's RNEA on the arm's own model (a
payload added to it counts). toppra itself is only the tests' oracle
(:mod:`rik_pin.reference.timing`).

The spline crosses the boundary as its piecewise-polynomial coefficients (scipy's
``CubicSpline.c`` with the winding ramp folded in), and the core evaluates q'(s), q''(s)
there itself (and q(s) = integrate(neutral, p(s)) for the torque, so continuous joints work).
After the forward pass the profile is checked at :data:`CHECK_POINTS` points per grid
segment against every limit, and the limits of the stages still offending are tightened by
their excess (up to :data:`MAX_TIGHTENINGS` passes); no uniform slow-down afterwards
(``stretch`` stays 1). ``continuous`` mode finds the largest feasible seam speed
within ``seam_tolerance`` (a bracket shrunk by secant steps, bisected where a step leaves it).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import TimingError
from ..kinematics import Arm
from ..solver.native import default_threads, native_arm, native_module
from .dynamics import Dynamics
from .jerk import jerk_timed
from .limits import CycleMode, TimingLimits, TimingOptions
from .profile import ActiveLimit, LimitKind, TimedPath
from .spline import PeriodicSpline

if TYPE_CHECKING:
    from .._native import ToppResult

#: Sub-intervals per grid segment of the check between gridpoints.
CHECK_POINTS = 16
#: Limit-tightening passes of the check between gridpoints.
MAX_TIGHTENINGS = 24
#: A constraint is active where it is within this (relative) of its bound.
ACTIVE_TOLERANCE = 1e-6


class TorqueInfeasibleError(TimingError):
    """Gravity alone exceeds a joint's torque limit somewhere on the path (even at rest)."""

    def __init__(self, joint: str, s: float, torque: float, limit: float):
        self.joint, self.s, self.torque, self.limit = joint, s, torque, limit
        super().__init__(
            f"the path is infeasible even at rest: the gravity torque of {joint} is "
            f"{torque:.4g} N m at s = {s:.6g} m, above its limit {limit:.4g} N m"
        )


class ToppInfeasibleError(TimingError):
    """The native TOPP-RA finds no parametrisation (an empty controllable set)."""

    def __init__(self, s: float, message: str):
        self.s = s
        super().__init__(message)


def spline_coefficients(spline: PeriodicSpline) -> tuple[np.ndarray, np.ndarray]:
    """Breaks (K,) and coefficients (4, K-1, nv) of p(s), highest power first, ramp included."""
    pp = spline._spline  # the periodic part p(s) - ramp
    c = np.array(pp.c, dtype=float)
    slope = spline.winding / spline.s_max
    c[2] += slope[None, :]
    c[3] += np.outer(spline.s[:-1], slope)
    return np.ascontiguousarray(spline.s, dtype=float), np.ascontiguousarray(c)


def grid_parts(spline: PeriodicSpline, options: TimingOptions) -> int:
    """Parts per spline segment of the timing grid (the core cuts the grid itself)."""
    segments = len(spline.s) - 1
    return max(options.grid_per_segment, -(-options.min_grid // segments))


def _options(options: TimingOptions) -> Any:
    out = native_module().ToppOptions()
    out.continuous = options.mode is CycleMode.CONTINUOUS
    out.seam_tolerance = options.seam_tolerance
    out.check_points = CHECK_POINTS
    out.max_tightenings = MAX_TIGHTENINGS
    out.active_tolerance = ACTIVE_TOLERANCE
    return out


def _torque_of(limits: TimingLimits, torque: np.ndarray | None) -> np.ndarray | None:
    if torque is None:
        torque = limits.timed_torque
    if torque is None:
        return None
    tau = np.ascontiguousarray(torque, dtype=float)
    if tau.shape != (len(limits.velocity),) or not (np.all(np.isfinite(tau)) and np.all(tau > 0)):
        raise TimingError(
            f"torque limits must be {len(limits.velocity)} positive numbers, got {tau}"
        )
    return tau


def time_paths_native(
    splines: Sequence[PeriodicSpline],
    limits: TimingLimits,
    options: TimingOptions = TimingOptions(),  # noqa: B008 - frozen, immutable
    arm: Arm | None = None,
    torque: np.ndarray | None = None,
) -> list[Any]:
    """Time every spline in one native call across threads (GIL released).

    Returns per spline the :class:`~.profile.TimedPath`, or the :class:`TimingError`
    (not raised) where it has none, so one infeasible candidate does not stop the others.
    ``torque`` (default ``limits.timed_torque``, the effort less its margin, if the limits
    have torque limits): tau_max per joint [N m],
    needs ``arm``.
    """
    tau = _torque_of(limits, torque)
    if tau is not None and arm is None:
        raise TimingError("torque limits need the arm (its model gives the inverse dynamics)")
    for spline in splines:
        if spline.dof != len(limits.velocity):
            raise TimingError(
                f"the path has {spline.dof} joints and the limits {len(limits.velocity)}"
            )
    coefficients = [spline_coefficients(spline) for spline in splines]
    raw: list[ToppResult] = native_module().topp_batch(
        None if arm is None else native_arm(arm),
        [b for b, _ in coefficients], [c for _, c in coefficients], [],
        np.ascontiguousarray(limits.velocity, dtype=float),
        np.ascontiguousarray(limits.acceleration, dtype=float), tau, _options(options),
        1 if len(splines) == 1 else default_threads(len(splines)),
        [grid_parts(spline, options) for spline in splines],
    )  # fmt: skip
    return [
        _timed(spline, row, limits, options, tau) for spline, row in zip(splines, raw, strict=True)
    ]


def _timed(
    spline: PeriodicSpline,
    row: ToppResult,
    limits: TimingLimits,
    options: TimingOptions,
    tau: np.ndarray | None,
) -> Any:
    """The :class:`~.profile.TimedPath` of one native result, or its error (not raised)."""
    status, names = row.status, limits.joint_names
    if status is status.GRAVITY:
        assert tau is not None  # the core checks gravity only against torque limits
        joint = row.fail_joint
        return TorqueInfeasibleError(names[joint], row.fail_s, row.fail_value, float(tau[joint]))
    if status is status.INFEASIBLE:
        return ToppInfeasibleError(
            row.fail_s,
            "no time parametrisation of the path within the limits: the controllable set is "
            f"empty at s = {row.fail_s:.6g} m",
        )
    if status is status.CHECK_CAP:
        return TimingError(
            f"the timed profile still exceeds a limit by {row.max_ratio - 1:.3g} (relative) "
            f"between gridpoints after {row.tightenings} tightenings"
        )
    active = tuple(
        ActiveLimit(LimitKind[a.kind.name], names[a.joint], a.s_first, a.s_last, a.length)
        for a in row.active
    )
    return TimedPath(
        spline=spline, grid=row.grid, sd=row.sd, limits=limits, mode=options.mode,
        duration=row.duration, seam_speed=row.seam_speed, stretch=1.0, active=active,
    )  # fmt: skip


def time_path_native(
    spline: PeriodicSpline,
    limits: TimingLimits,
    options: TimingOptions = TimingOptions(),  # noqa: B008 - frozen, immutable
    arm: Arm | None = None,
    torque: np.ndarray | None = None,
) -> Any:
    """The time-optimal cycle of ``spline`` within ``limits``, in the native core.

    Returns a :class:`~.profile.TimedPath` with ``active`` (the active limits, the
    longest first: ``active[0]`` binds) and ``stretch`` 1.

    Raises:
        TorqueInfeasibleError: gravity exceeds a torque limit at a gridpoint (joint, s).
        ToppInfeasibleError: no parametrisation exists (the s of the empty set).
        TimingError: bad limits, or the check between gridpoints still fails at the cap.
    """
    result = time_paths_native([spline], limits, options, arm, torque)[0]
    if isinstance(result, Exception):
        raise result
    return result


def time_path(
    spline: PeriodicSpline,
    limits: TimingLimits,
    options: TimingOptions = TimingOptions(),  # noqa: B008 - frozen, immutable
    dynamics: Dynamics | None = None,
) -> TimedPath:
    """The time-optimal cycle of ``spline`` within ``limits``, by the native TOPP-RA.

    :func:`time_path_native` with the torque limits of ``dynamics`` (the arm with its payload
    and torque limits), which is required when ``limits.torque`` is set; under jerk limits
    (``limits.jerk``) the jerk-limited time law of that profile (:func:`~.jerk.jerk_timed`).

    Raises:
        TimingError: no parametrisation (its subclasses name the joint and s where gravity
            alone exceeds a torque limit, or the s of the empty controllable set), or torque
            limits without ``dynamics``.
    """
    if limits.torque is not None and dynamics is None:
        raise TimingError("torque limits need the arm's dynamics (time_path(..., dynamics=))")
    if dynamics is None:
        timed = time_path_native(spline, limits, options)
    else:
        timed = time_path_native(spline, limits, options, dynamics.arm, dynamics.torque)
    return timed if limits.jerk is None else jerk_timed(timed, limits.jerk, dynamics)
