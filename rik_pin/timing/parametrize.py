"""Time-optimal timing of a periodic joint path with toppra (reachability analysis, TOPP-RA).

The path p(s) (a :class:`~.spline.PeriodicSpline`, s in [0, s_max] [m]) is timed on a grid
s_0 < ... < s_N with toppra's ``JointVelocityConstraint`` |p'(s) sd| <= v_max and
``JointAccelerationConstraint`` |p''(s) sd² + p'(s) sdd| <= a_max (interpolation scheme).
Between grid points the path acceleration sdd = u_i is constant, so x = sd² is linear in s
and the time of segment i is 2 (s_i+1 - s_i) / (sd_i + sd_i+1) [s]. Toppra meets the limits
at the grid points; the profile is then checked on a grid 16 times finer (and 64 times
finer again around its peaks) and, where a limit is exceeded there, the whole cycle is
slowed uniformly by the factor c >= 1 that brings it back (velocity / c, acceleration / c²;
c - 1 is about 0.5% on the default grid). With torque limits (``limits.torque`` and a
:class:`~.dynamics.Dynamics`), toppra's ``JointTorqueConstraint`` |a(s) sdd + b(s) sd² +
c(s)| <= tau_max is added, its inverse dynamics Pinocchio's RNEA on the (payload) model, and
the fine check covers it too (the dynamic part a sdd + b sd² scales by 1/c², gravity not).

``stop`` mode times the cycle from rest to rest; ``continuous`` mode finds the largest
common path speed sd(0) = sd(s_max) for which a parametrisation exists (:func:`seam_speed`),
so one cycle's end velocity p'(s_max) sd equals the next one's start velocity (p' is
periodic).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from functools import cache
from typing import TYPE_CHECKING, Any

import numpy as np

from .._values import ArrayValue
from ..errors import TimingError
from .limits import CycleMode, TimingLimits, TimingOptions
from .spline import PeriodicSpline

if TYPE_CHECKING:
    import toppra.algorithm

    from .dynamics import Dynamics
    from .topp import ActiveLimit

#: Sub-points per toppra grid segment of the limit check.
CHECK_REFINE = 16

logging.getLogger("toppra").setLevel(logging.ERROR)  # infeasible probes are expected


@cache
def _spline_path_class() -> type[Any]:
    """The class of a :class:`PeriodicSpline` as toppra's geometric path.

    Defined on first use, so that ``toppra`` (about 0.4 s, with matplotlib) is imported only
    when a loop is timed, not with the package.
    """
    from toppra.interpolator import AbstractGeometricPath

    class SplinePath(AbstractGeometricPath):
        """A :class:`PeriodicSpline` as toppra's geometric path."""

        def __init__(self, spline: PeriodicSpline):
            self.spline = spline

        def __call__(self, path_positions: np.ndarray | float, order: int = 0) -> np.ndarray:
            """p(s) and its derivatives (``order`` 0, 1, 2) at the path positions s [m]."""
            return self.spline(path_positions, order)

        @property
        def dof(self) -> int:
            """Number of joints."""
            return self.spline.dof

        @property
        def path_interval(self) -> np.ndarray:
            """[0, s_max] [m]."""
            return np.array([0.0, self.spline.s_max])

    return SplinePath


def __getattr__(name: str) -> Any:
    """``SplinePath``, the class of :func:`_spline_path_class`, built on first access."""
    if name == "SplinePath":
        return _spline_path_class()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@dataclass(frozen=True, eq=False)
class TimedPath(ArrayValue):
    """A periodic joint path with its time-optimal path-speed profile.

    Attributes:
        spline: the path p(s).
        grid: grid points s_i [m] (N + 1,).
        sd: path speed ds/dt at the grid points [m/s], already divided by ``stretch``.
        limits: the limits the cycle is timed within.
        mode: how cycles join.
        duration: the cycle time T [s].
        seam_speed: sd at s = 0 and s = s_max [m/s] (0 in ``stop`` mode).
        stretch: the uniform slow-down c >= 1 applied after the fine limit check (1 for
            the native timing, which refines its grid instead).
        active: the limits active on the profile, longest first (native timing; () from
            toppra): kind, joint and s range (:class:`~.topp.ActiveLimit`).
    """

    spline: PeriodicSpline
    grid: np.ndarray
    sd: np.ndarray
    limits: TimingLimits
    mode: CycleMode
    duration: float
    seam_speed: float
    stretch: float
    active: tuple[ActiveLimit, ...] = ()

    @property
    def times(self) -> np.ndarray:
        """Time t_i at each grid point [s], from 0 to T."""
        return _grid_times(self.grid, self.sd)

    def path_state(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Path position s [m], speed sd [m/s] and acceleration sdd [m/s²] at times t [s]."""
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        times, grid, sd = self.times, self.grid, self.sd
        u = _path_accelerations(grid, sd)
        i = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(u) - 1)
        dt = t - times[i]
        s = np.minimum(grid[i] + sd[i] * dt + 0.5 * u[i] * dt**2, grid[i + 1])
        speed = sd[i] + u[i] * dt
        end = t >= times[-1]  # the seam exactly: s = s_max, sd = sd_N
        return np.where(end, grid[-1], s), np.where(end, sd[-1], speed), u[i]

    def state(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint positions [rad], velocities [rad/s] and accelerations [rad/s²] at times t."""
        s, sd, sdd = self.path_state(t)
        dp, ddp = self.spline(s, 1), self.spline(s, 2)
        return self.spline(s), dp * sd[:, None], ddp * (sd**2)[:, None] + dp * sdd[:, None]


def _grid_times(grid: np.ndarray, sd: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(2.0 * np.diff(grid) / (sd[:-1] + sd[1:]))])


def _path_accelerations(grid: np.ndarray, sd: np.ndarray) -> np.ndarray:
    return 0.5 * np.diff(sd**2) / np.diff(grid)


def timing_grid(spline: PeriodicSpline, options: TimingOptions) -> np.ndarray:
    """Grid points: every spline segment cut into equal parts, ``min_grid`` points at least."""
    segments = len(spline.s) - 1
    parts = max(options.grid_per_segment, int(np.ceil(options.min_grid / segments)))
    ts = np.linspace(0.0, 1.0, parts + 1)[:-1]
    grid = (spline.s[:-1, None] + ts[None, :] * np.diff(spline.s)[:, None]).ravel()
    return np.append(grid, spline.s[-1])


def _ratios(
    spline: PeriodicSpline,
    grid: np.ndarray,
    sd: np.ndarray,
    limits: TimingLimits,
    i: np.ndarray,
    s: np.ndarray,
    dynamics: Dynamics | None = None,
) -> np.ndarray:
    """max_j of |qd_j| / v_max,j and sqrt(|qdd_j| / a_max,j) at points s of grid segments i.

    With ``dynamics``, also the torque's stretch (:meth:`~.dynamics.Dynamics.torque_use`).
    """
    u = _path_accelerations(grid, sd)[i]
    x = np.maximum(sd[i] ** 2 + 2.0 * u * (s - grid[i]), 0.0)
    dp, ddp = spline(s, 1), spline(s, 2)
    velocity = np.abs(dp) * np.sqrt(x)[:, None] / limits.velocity
    acceleration = np.abs(ddp * x[:, None] + dp * u[:, None]) / limits.acceleration
    ratio = np.maximum(np.max(velocity, axis=1), np.sqrt(np.max(acceleration, axis=1)))
    if dynamics is not None:
        ratio = np.maximum(ratio, np.max(dynamics.torque_use(spline, s, x, u)[1], axis=1))
    return ratio


def _limit_ratio(
    spline: PeriodicSpline,
    grid: np.ndarray,
    sd: np.ndarray,
    limits: TimingLimits,
    dynamics: Dynamics | None = None,
) -> float:
    """The largest limit ratio (:func:`_ratios`) over the cycle.

    Checked at CHECK_REFINE points per grid segment, then on a grid 64 times finer around
    every check point within 1e-4 of the largest (the peak between check points is higher
    by less than that).
    """
    steps = len(grid) - 1
    ts = np.linspace(0.0, 1.0, CHECK_REFINE + 1)
    i = np.repeat(np.arange(steps), len(ts))
    h = np.diff(grid)
    s = (grid[:-1, None] + ts[None, :] * h[:, None]).ravel()
    ratios = _ratios(spline, grid, sd, limits, i, s, dynamics)
    top = float(np.max(ratios))
    near = np.flatnonzero(ratios >= top - 1e-4)
    zoom = np.linspace(-1.0, 1.0, 65) / CHECK_REFINE
    zi = np.repeat(i[near], len(zoom))
    zs = (s[near, None] + zoom[None, :] * h[i[near], None]).ravel()
    zs = np.clip(zs, grid[zi], grid[zi + 1])
    return max(top, float(np.max(_ratios(spline, grid, sd, limits, zi, zs, dynamics))))


def _instance(
    path: Any, grid: np.ndarray, limits: TimingLimits, dynamics: Dynamics | None = None
) -> toppra.algorithm.TOPPRA:
    import toppra.algorithm
    import toppra.constraint

    constraints = [
        toppra.constraint.JointVelocityConstraint(limits.velocity),
        toppra.constraint.JointAccelerationConstraint(limits.acceleration),
    ]
    if dynamics is not None:
        bounds = np.column_stack([-dynamics.torque, dynamics.torque])
        constraints.append(
            toppra.constraint.JointTorqueConstraint(
                dynamics.inverse,
                bounds,
                np.zeros(len(dynamics.torque)),
                discretization_scheme=toppra.constraint.DiscretizationType.Interpolation,
            )
        )
    return toppra.algorithm.TOPPRA(
        constraints,
        path,
        gridpoints=grid,
        solver_wrapper="seidel",
        parametrizer="ParametrizeConstAccel",
    )


def _seam_sets(instance: toppra.algorithm.TOPPRA, speed: float) -> tuple[bool, float]:
    """Whether a cycle from and to path speed ``speed`` [m/s] exists, and h(speed).

    h(v) is the largest start speed from which the end speed v is reachable [m/s] (NaN if
    there is none).
    """
    K = instance.compute_controllable_sets(speed, speed)
    if np.isnan(K).any():
        return False, float("nan")
    x = speed**2
    return bool(K[0, 0] - 1e-9 <= x <= K[0, 1] + 1e-9), float(np.sqrt(max(K[0, 1], 0.0)))


def _seam_feasible(instance: toppra.algorithm.TOPPRA, speed: float) -> bool:
    return _seam_sets(instance, speed)[0]


def _feasible_top(instance: toppra.algorithm.TOPPRA, stage: int) -> float:
    """The largest squared path speed the constraints allow at one grid point [m²/s²]."""
    wrapper = instance.solver_wrapper
    g = np.zeros(wrapper.get_no_vars())
    g[0], g[1] = -1e-9, -1.0
    big = 1e8
    wrapper.setup_solver()
    try:
        value = wrapper.solve_stagewise_optim(stage, None, g, -big, big, -big, big)[1]
    finally:
        wrapper.close_solver()
    return float(value)


def seam_speed(instance: toppra.algorithm.TOPPRA, grid_size: int, tolerance: float) -> float:
    """The largest common path speed sd(0) = sd(s_max) [m/s] of a feasible cycle.

    With h(v) the largest start speed from which the end speed v is reachable (toppra's
    controllable set at s = 0), v is feasible when h(v) >= v. From the largest speed the
    limits allow at both ends, v <- h(v) descends to the largest feasible v in a few
    passes where h is nondecreasing (a long loop's start barely depends on its end); the
    result is then checked one ``tolerance`` higher, and where that is feasible too (or the
    iteration stalls) bisection over the bracket takes over. The result is within
    ``tolerance`` relative of the largest feasible speed found.
    """
    top = min(_feasible_top(instance, 0), _feasible_top(instance, grid_size - 1))
    upper = float(np.sqrt(top)) if np.isfinite(top) and top > 0 else 0.0
    if upper == 0.0:
        return 0.0
    speed, high = upper, upper
    for _ in range(6):
        feasible, reach = _seam_sets(instance, speed)
        if feasible:
            if speed >= high or not _seam_feasible(instance, speed * (1 + tolerance)):
                return speed
            break  # a larger one is feasible too: bisect above it
        if not np.isfinite(reach) or reach >= speed * (1 - 0.5 * tolerance):
            break  # no progress: bisect below
        high, speed = speed, reach
    else:
        feasible = _seam_feasible(instance, speed)
    low = speed if feasible else 0.0
    high = high if feasible else speed
    while high - low > tolerance * high:
        middle = 0.5 * (low + high)
        if _seam_feasible(instance, middle):
            low = middle
        else:
            high = middle
    return low


def _parametrize(
    instance: toppra.algorithm.TOPPRA, speed: float, tolerance: float, tries: int = 8
) -> np.ndarray | None:
    """Toppra's path speeds from and to ``speed``; None if it finds none.

    At the very edge of the feasible seam speeds toppra's forward pass can fail where the
    backward pass succeeded; the speed is then lowered by 2 ``tolerance`` relative per try.
    """
    for _ in range(tries):
        _, sd, _ = instance.compute_parameterization(speed, speed)
        if sd is not None and not np.isnan(sd).any():
            return np.asarray(sd, dtype=float)
        if speed == 0.0:
            return None
        speed *= 1.0 - 2.0 * tolerance
    return None


def time_path(
    spline: PeriodicSpline,
    limits: TimingLimits,
    options: TimingOptions = TimingOptions(),  # noqa: B008 - frozen, immutable
    dynamics: Dynamics | None = None,
) -> TimedPath:
    """The time-optimal cycle of ``spline`` within ``limits``, by the native TOPP-RA.

    :func:`~.topp.time_path_native` (C++, no uniform slow-down: the grid is refined where
    the check between gridpoints fails); :func:`time_path_toppra` is the same with toppra,
    the oracle of the tests. ``dynamics`` (the arm with its payload and torque limits) is
    required when ``limits.torque`` is set.

    Raises:
        TimingError: no parametrisation (its subclasses name the joint and s where gravity
            alone exceeds a torque limit, or the s of the empty controllable set), or torque
            limits without ``dynamics``.
    """
    from .topp import time_path_native

    if getattr(limits, "torque", None) is not None and dynamics is None:
        raise TimingError("torque limits need the arm's dynamics (time_path(..., dynamics=))")
    if dynamics is None:
        return time_path_native(spline, limits, options)
    return time_path_native(spline, limits, options, dynamics.arm, dynamics.torque)


def time_path_toppra(
    spline: PeriodicSpline,
    limits: TimingLimits,
    options: TimingOptions = TimingOptions(),  # noqa: B008 - frozen, immutable
    dynamics: Dynamics | None = None,
) -> TimedPath:
    """The time-optimal cycle of ``spline`` within ``limits`` (see the module docstring).

    ``dynamics`` (the arm's inverse dynamics and torque limits) is required when
    ``limits.torque`` is set.

    Raises:
        TimingError: toppra finds no parametrisation (the message gives its return code),
            or torque limits without ``dynamics``.
    """
    if spline.dof != len(limits.velocity):
        raise TimingError(f"the path has {spline.dof} joints and the limits {len(limits.velocity)}")
    if limits.torque is not None and dynamics is None:
        raise TimingError("torque limits need the arm's dynamics (time_path(..., dynamics=))")
    path = _spline_path_class()(spline)
    grid = timing_grid(spline, options)
    instance = _instance(path, grid, limits, dynamics)
    speed = 0.0
    if options.mode is CycleMode.CONTINUOUS:
        speed = seam_speed(instance, len(grid), options.seam_tolerance)
    sd = _parametrize(instance, speed, options.seam_tolerance)
    if sd is None:
        torque = "" if limits.torque is None else f" and torque limits {limits.torque} N m"
        raise TimingError(
            f"toppra found no parametrisation ({instance.problem_data.return_code}) of the "
            f"path within the velocity limits {limits.velocity} rad/s and acceleration limits "
            f"{limits.acceleration} rad/s²{torque}"
        )
    if options.mode is CycleMode.CONTINUOUS:
        sd[-1] = sd[0]  # toppra's forward pass nudges the end by a few 1e-8
    stretch = max(1.0, _limit_ratio(spline, grid, sd, limits, dynamics) * (1.0 + 1e-9))
    if not np.isfinite(stretch):
        raise TimingError("the gravity torque exceeds a torque limit between grid points")
    sd = sd / stretch
    duration = float(_grid_times(grid, sd)[-1])
    return TimedPath(
        spline=spline, grid=grid, sd=sd, limits=limits, mode=options.mode,
        duration=duration, seam_speed=float(sd[0]), stretch=stretch,
    )  # fmt: skip
