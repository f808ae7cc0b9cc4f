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
segment against every limit: the limits of the stages still offending are tightened by
their excess (up to :data:`MAX_TIGHTENINGS` passes; the core could split offending segments
at their worst point first, :data:`MAX_SPLITS` passes, 0 here); no uniform slow-down
afterwards (``stretch`` stays 1). ``continuous`` mode finds the largest feasible seam speed
within ``seam_tolerance`` (a bracket shrunk by secant steps, bisected where a step leaves it).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import TimingError
from ..kinematics import Arm
from ..solver.native import default_threads, native_arm, native_module
from .dynamics import Dynamics
from .limits import CycleMode, TimingLimits, TimingOptions
from .profile import ActiveLimit, LimitKind, TimedPath
from .spline import PeriodicSpline

#: Sub-intervals per grid segment of the check between gridpoints.
CHECK_POINTS = 16
#: Grid refinement passes (offending segments split), then limit-tightening passes.
MAX_SPLITS = 0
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
    out.max_splits = MAX_SPLITS
    out.max_tightenings = MAX_TIGHTENINGS
    out.active_tolerance = ACTIVE_TOLERANCE
    return out


def _torque_of(limits: TimingLimits, torque: np.ndarray | None) -> np.ndarray | None:
    if torque is None:
        torque = getattr(limits, "torque", None)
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
    ``torque`` (default ``limits.torque`` if the limits have one): tau_max per joint [N m],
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
    raw = native_module().topp_batch(
        None if arm is None else native_arm(arm),
        [b for b, _ in coefficients], [c for _, c in coefficients], [],
        np.ascontiguousarray(limits.velocity, dtype=float),
        np.ascontiguousarray(limits.acceleration, dtype=float), tau, _options(options),
        1 if len(splines) == 1 else default_threads(len(splines)),
        [grid_parts(spline, options) for spline in splines],
    )  # fmt: skip
    names = limits.joint_names
    out: list[Any] = []
    for spline, row in zip(splines, raw, strict=True):
        status, grid, sd, duration, seam, splits, tightenings, _, ratio = row[:9]
        fail_kind, fail_joint, fail_s, fail_value, active = row[9:]
        if status == 1:
            out.append(
                TorqueInfeasibleError(
                    names[fail_joint],
                    fail_s,
                    fail_value,
                    float(tau[fail_joint]),  # type: ignore[index]
                )
            )
            continue
        if status == 2:
            out.append(
                ToppInfeasibleError(
                    fail_s,
                    f"no time parametrisation of the path within the limits: the controllable "
                    f"set is empty at s = {fail_s:.6g} m",
                )
            )
            continue
        if status == 3:
            out.append(
                TimingError(
                    f"the timed profile still exceeds a limit by {ratio - 1:.3g} (relative) "
                    f"between gridpoints after {splits} grid refinements and {tightenings} "
                    "tightenings"
                )
            )
            continue
        active_limits = tuple(
            ActiveLimit(LimitKind.of_native(k), names[j], float(a), float(b), float(length))
            for k, j, a, b, length in active
        )
        out.append(
            TimedPath(
                spline=spline,
                grid=np.asarray(grid),
                sd=np.asarray(sd),
                limits=limits,
                mode=options.mode,
                duration=float(duration),
                seam_speed=float(seam),
                stretch=1.0,
                active=active_limits,
            )  # fmt: skip
        )
    return out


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
    and torque limits), which is required when ``limits.torque`` is set.

    Raises:
        TimingError: no parametrisation (its subclasses name the joint and s where gravity
            alone exceeds a torque limit, or the s of the empty controllable set), or torque
            limits without ``dynamics``.
    """
    if limits.torque is not None and dynamics is None:
        raise TimingError("torque limits need the arm's dynamics (time_path(..., dynamics=))")
    if dynamics is None:
        return time_path_native(spline, limits, options)
    return time_path_native(spline, limits, options, dynamics.arm, dynamics.torque)
