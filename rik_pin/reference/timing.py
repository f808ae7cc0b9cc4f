"""The toppra oracle of the native timing: the same time-optimal cycle, computed with toppra.

The library times a path with the native TOPP-RA (:func:`rik_pin.timing.time_path`, C++);
this module, for the tests and benchmarks that compare the two, times it with toppra (the
test extra ``rik_pin[test]``; imported here at module level, and nothing outside this module
and the tests imports toppra). The path p(s) (a :class:`~rik_pin.timing.PeriodicSpline`,
s in [0, s_max] [m]) is timed on the grid :func:`timing_grid` with toppra's
``JointVelocityConstraint`` |p'(s) sd| <= v_max and ``JointAccelerationConstraint``
|p''(s) sd² + p'(s) sdd| <= a_max (interpolation scheme). Toppra meets the limits at the grid
points; the profile is then checked on a grid :data:`CHECK_REFINE` times finer (and 64 times
finer again around its peaks) and, where a limit is exceeded there, the whole cycle is slowed
uniformly by the factor c >= 1 that brings it back (velocity / c, acceleration / c²). With
torque limits (a :class:`~rik_pin.timing.dynamics.Dynamics`), toppra's
``JointTorqueConstraint`` |a(s) sdd + b(s) sd² + c(s)| <= tau_max is added, its inverse
dynamics Python ``pin.rnea`` on the (payload) model (:class:`TorqueOracle`), and the fine
check covers it too (the dynamic part a sdd + b sd² scales by 1/c², gravity does not).

``stop`` mode times the cycle from rest to rest; ``continuous`` mode finds the largest
common path speed sd(0) = sd(s_max) for which a parametrisation exists (:func:`seam_speed`).
"""

from __future__ import annotations

import logging

import numpy as np
import pinocchio as pin
import toppra.algorithm
import toppra.constraint
from toppra.interpolator import AbstractGeometricPath

from ..errors import TimingError
from ..timing.dynamics import Dynamics
from ..timing.limits import CycleMode, TimingLimits, TimingOptions
from ..timing.profile import TimedPath, grid_times, path_accelerations
from ..timing.spline import PeriodicSpline, configurations_of

#: Sub-points per toppra grid segment of the limit check.
CHECK_REFINE = 16

logging.getLogger("toppra").setLevel(logging.ERROR)  # infeasible probes are expected


class SplinePath(AbstractGeometricPath):
    """A :class:`~rik_pin.timing.PeriodicSpline` as toppra's geometric path."""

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


class TorqueOracle:
    """The torque along a path by Python ``pin.rnea``, one point at a time.

    Attributes:
        arm: the (payload) arm of the :class:`~rik_pin.timing.dynamics.Dynamics`.
        torque: its tau_max per joint coordinate [N m or N].
    """

    def __init__(self, dynamics: Dynamics):
        self.arm = dynamics.arm
        self.torque = np.asarray(dynamics.torque, dtype=float)
        self._data = self.arm.model.createData()

    def inverse(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Tau = rnea(q, qd, qdd) [N m] at joint coordinates q (toppra's ``inv_dyn``)."""
        config = configurations_of(self.arm, np.atleast_2d(np.asarray(q, dtype=float)))[0]
        qd, qdd = np.asarray(qd, dtype=float), np.asarray(qdd, dtype=float)
        return np.array(pin.rnea(self.arm.model, self._data, config, qd, qdd))

    def coefficients(
        self, spline: PeriodicSpline, s: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """a(s), b(s), c(s) (each (N, nv)) of the torque a sdd + b sd² + c along the path.

        a = M(q) p', b = M(q) p'' + C(q, p') p' and c = g(q) [N m per unit], q = q(s).
        """
        s = np.atleast_1d(np.asarray(s, dtype=float))
        p, dp, ddp = spline(s), spline(s, 1), spline(s, 2)
        configs = np.asarray(configurations_of(self.arm, p))
        model, data = self.arm.model, self._data
        zero = np.zeros(model.nv)
        a, b, c = (np.empty((len(s), model.nv)) for _ in range(3))
        for k, config in enumerate(configs):
            c[k] = pin.rnea(model, data, config, zero, zero)
            a[k] = pin.rnea(model, data, config, zero, dp[k]) - c[k]
            b[k] = pin.rnea(model, data, config, dp[k], ddp[k]) - c[k]
        return a, b, c

    def torque_use(
        self, spline: PeriodicSpline, s: np.ndarray, x: np.ndarray, u: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """|tau| / tau_max (N, nv) at points s with sd² = x and sdd = u, and the stretch.

        The stretch is the factor c >= 0 by which the path speed must be divided there to
        bring the torque within its limit (c <= 1 inside): the dynamic part a u + b x scales
        by 1/c², gravity does not, so c² = |d| / (tau_max - sign(d) g); infinite where
        gravity alone exceeds the limit.
        """
        a, b, c = self.coefficients(spline, s)
        dynamic = a * u[:, None] + b * x[:, None]
        use = np.abs(dynamic + c) / self.torque
        room = self.torque - np.sign(dynamic) * c
        with np.errstate(divide="ignore", invalid="ignore"):
            stretch = np.where(
                room > 0, np.sqrt(np.abs(dynamic) / np.where(room > 0, room, 1.0)), np.inf
            )
        stretch = np.where((dynamic == 0) & (np.abs(c) <= self.torque), 0.0, stretch)
        return use, stretch


def timing_grid(spline: PeriodicSpline, options: TimingOptions) -> np.ndarray:
    """Grid points [m]: every spline segment cut into equal parts, ``min_grid`` at least.

    The grid the native core cuts itself (:func:`~rik_pin.timing.topp.grid_parts` parts per
    segment), before it tightens any stage.
    """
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
    torque: TorqueOracle | None = None,
) -> np.ndarray:
    """max_j of |qd_j| / v_max,j and sqrt(|qdd_j| / a_max,j) at points s of grid segments i.

    With ``torque``, also the torque's stretch (:meth:`TorqueOracle.torque_use`).
    """
    u = path_accelerations(grid, sd)[i]
    x = np.maximum(sd[i] ** 2 + 2.0 * u * (s - grid[i]), 0.0)
    dp, ddp = spline(s, 1), spline(s, 2)
    velocity = np.abs(dp) * np.sqrt(x)[:, None] / limits.velocity
    acceleration = np.abs(ddp * x[:, None] + dp * u[:, None]) / limits.acceleration
    ratio = np.maximum(np.max(velocity, axis=1), np.sqrt(np.max(acceleration, axis=1)))
    if torque is not None:
        ratio = np.maximum(ratio, np.max(torque.torque_use(spline, s, x, u)[1], axis=1))
    return ratio


def limit_ratio(
    spline: PeriodicSpline,
    grid: np.ndarray,
    sd: np.ndarray,
    limits: TimingLimits,
    torque: TorqueOracle | None = None,
) -> float:
    """The largest limit ratio (:func:`_ratios`) over the cycle: its uniform slow-down.

    Checked at :data:`CHECK_REFINE` points per grid segment, then on a grid 64 times finer
    around every check point within 1e-4 of the largest (the peak between check points is
    higher by less than that).
    """
    steps = len(grid) - 1
    ts = np.linspace(0.0, 1.0, CHECK_REFINE + 1)
    i = np.repeat(np.arange(steps), len(ts))
    h = np.diff(grid)
    s = (grid[:-1, None] + ts[None, :] * h[:, None]).ravel()
    ratios = _ratios(spline, grid, sd, limits, i, s, torque)
    top = float(np.max(ratios))
    near = np.flatnonzero(ratios >= top - 1e-4)
    zoom = np.linspace(-1.0, 1.0, 65) / CHECK_REFINE
    zi = np.repeat(i[near], len(zoom))
    zs = (s[near, None] + zoom[None, :] * h[i[near], None]).ravel()
    zs = np.clip(zs, grid[zi], grid[zi + 1])
    return max(top, float(np.max(_ratios(spline, grid, sd, limits, zi, zs, torque))))


def toppra_instance(
    spline: PeriodicSpline,
    grid: np.ndarray,
    limits: TimingLimits,
    torque: TorqueOracle | None = None,
) -> toppra.algorithm.TOPPRA:
    """Toppra's TOPP-RA of ``spline`` on ``grid`` within ``limits`` (and ``torque``'s)."""
    constraints = [
        toppra.constraint.JointVelocityConstraint(limits.velocity),
        toppra.constraint.JointAccelerationConstraint(limits.acceleration),
    ]
    if torque is not None:
        constraints.append(
            toppra.constraint.JointTorqueConstraint(
                torque.inverse,
                np.column_stack([-torque.torque, torque.torque]),
                np.zeros(len(torque.torque)),
                discretization_scheme=toppra.constraint.DiscretizationType.Interpolation,
            )
        )
    return toppra.algorithm.TOPPRA(
        constraints,
        SplinePath(spline),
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


def seam_feasible(instance: toppra.algorithm.TOPPRA, speed: float) -> bool:
    """Whether a cycle from and to path speed ``speed`` [m/s] exists."""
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
            if speed >= high or not seam_feasible(instance, speed * (1 + tolerance)):
                return speed
            break  # a larger one is feasible too: bisect above it
        if not np.isfinite(reach) or reach >= speed * (1 - 0.5 * tolerance):
            break  # no progress: bisect below
        high, speed = speed, reach
    else:
        feasible = seam_feasible(instance, speed)
    low = speed if feasible else 0.0
    high = high if feasible else speed
    while high - low > tolerance * high:
        middle = 0.5 * (low + high)
        if seam_feasible(instance, middle):
            low = middle
        else:
            high = middle
    return low


def parametrize(
    instance: toppra.algorithm.TOPPRA, speed: float, tolerance: float, tries: int = 8
) -> np.ndarray | None:
    """Toppra's path speeds [m/s] at the grid points, from and to ``speed``; None if none.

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


def time_path_toppra(
    spline: PeriodicSpline,
    limits: TimingLimits,
    options: TimingOptions = TimingOptions(),  # noqa: B008 - frozen, immutable
    dynamics: Dynamics | None = None,
) -> TimedPath:
    """The time-optimal cycle of ``spline`` within ``limits`` by toppra (see the module).

    The profile is slowed uniformly by its ``stretch`` >= 1 after the fine check and has no
    ``active`` limits. ``dynamics`` (the arm with its payload and torque limits) is required
    when ``limits.torque`` is set.

    Raises:
        TimingError: toppra finds no parametrisation (the message gives its return code),
            gravity exceeds a torque limit between grid points, or torque limits without
            ``dynamics``.
    """
    if spline.dof != len(limits.velocity):
        raise TimingError(f"the path has {spline.dof} joints and the limits {len(limits.velocity)}")
    if limits.torque is not None and dynamics is None:
        raise TimingError("torque limits need the arm's dynamics (dynamics=)")
    torque = None if dynamics is None else TorqueOracle(dynamics)
    grid = timing_grid(spline, options)
    instance = toppra_instance(spline, grid, limits, torque)
    speed = 0.0
    if options.mode is CycleMode.CONTINUOUS:
        speed = seam_speed(instance, len(grid), options.seam_tolerance)
    sd = parametrize(instance, speed, options.seam_tolerance)
    if sd is None:
        bound = "" if limits.torque is None else f" and torque limits {limits.torque} N m"
        raise TimingError(
            f"toppra found no parametrisation ({instance.problem_data.return_code}) of the "
            f"path within the velocity limits {limits.velocity} rad/s and acceleration limits "
            f"{limits.acceleration} rad/s²{bound}"
        )
    if options.mode is CycleMode.CONTINUOUS:
        sd[-1] = sd[0]  # toppra's forward pass nudges the end by a few 1e-8
    stretch = max(1.0, limit_ratio(spline, grid, sd, limits, torque) * (1.0 + 1e-9))
    if not np.isfinite(stretch):
        raise TimingError("the gravity torque exceeds a torque limit between grid points")
    sd = sd / stretch
    return TimedPath(
        spline=spline, grid=grid, sd=sd, limits=limits, mode=options.mode,
        duration=float(grid_times(grid, sd)[-1]), seam_speed=float(sd[0]), stretch=stretch,
    )  # fmt: skip
