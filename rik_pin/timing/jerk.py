"""Jerk-limited timing of a periodic joint path: sequential LPs over the path speed.

The native TOPP-RA profile is time-optimal under velocity, acceleration (and torque) limits,
so its path acceleration jumps wherever it switches between bounds: a controller that checks
jerk refuses it. Here the squared path speed x(s) = sd² is a C² cubic spline on the TOPP-RA
grid (its values x_i and second derivatives M_i at the grid points, tied by the spline's C¹
equations), so that along the path

    sd = sqrt(x),   sdd = x' / 2,   sddd = sqrt(x) x'' / 2,
    q'   = p' sd,   q'' = p'' x + p' x' / 2,
    q''' = sqrt(x) (p''' x + 3/2 p'' x' + 1/2 p' x'')          (p = p(s), the joint path)

are continuous. Each LP (scipy's HiGHS) maximises the time-weighted sum of x over check
points (the grid points and the middle of every segment) within the velocity, acceleration,
(torque) and jerk limits there; the jerk's factor sqrt(x) is replaced by sqrt(x_max), x_max
>= x the LP's own bound on x at that point (the last iterate times 1 + delta, delta halved
every pass, and the TOPP-RA value), so every iterate keeps the jerk limits conservatively
(an inner approximation, as in Lee, Bylard, Sun and Sentis, 2024). The passes stop when T
changes by less than ``tolerance`` (relative).

The time law s(t) is then a C² piecewise quintic through the states (s, sd, sdd) of the
x-spline at ``SUBDIVISIONS`` points per grid segment, times from Gauss-Legendre quadrature of
dt = ds / sqrt(x). In ``stop`` mode the first and last grid segments are quintics from and to
rest (sd = sdd = 0), their durations the shortest on a scan that keeps the limits. Last, the
law is certified: its velocity, acceleration and jerk (analytic) on a fine time grid must be
within the limits, else it is slowed uniformly by the factor that puts them there (velocity
scales by 1/c, acceleration 1/c², jerk 1/c³); that factor is reported (``stretch``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from .._values import ArrayValue
from ..errors import TimingError
from .dynamics import Dynamics
from .limits import CycleMode
from .profile import ActiveLimit, LimitKind, TimedPath, TimeLaw
from .spline import PeriodicSpline, configurations_of

if TYPE_CHECKING:
    import scipy.sparse


def _sparse() -> Any:
    """scipy.sparse, imported on first use (0.2 s: not for a job without jerk limits)."""
    import scipy.sparse

    return scipy.sparse


#: Where in each grid segment the LP checks the limits (both ends, for the path's knots).
CHECK_THETA = np.array([0.0, 0.5, 1.0])
#: Time-law pieces per grid segment (the quintics' knots).
SUBDIVISIONS = 4
#: Gauss-Legendre points per piece for t(s).
QUADRATURE = 6
#: Relative change of T that ends the passes; and the most passes.
TOLERANCE = 1e-3
MAX_PASSES = 16
#: The first trust factor on x (halved every pass).
TRUST = 0.5
#: Slow-down steps of the torque certification at most.
TORQUE_PASSES = 40
#: A law more than this many times slower than the jerk-free profile is a failure.
MAX_SLOWDOWN = 100.0
#: Fine samples per time-law piece for the final certification.
CERTIFY_POINTS = 16
#: The certified law keeps every ratio value / limit at or below this.
CERTIFY_TARGET = 1.0 - 1e-3


@dataclass(frozen=True, eq=False)
class JerkTiming(ArrayValue):
    """A jerk-limited time law of a timed path and how it was found.

    Attributes:
        law: the time law s(t).
        jerk_free_duration: T of the velocity/acceleration(/torque) profile it started from [s].
        passes: LPs solved.
        stretch: the uniform slow-down the certification applied (1: none needed).
        ratios: the largest velocity, acceleration and jerk over limit on the fine check.
        seconds: wall time [s].
    """

    law: TimeLaw
    jerk_free_duration: float
    passes: int
    stretch: float
    ratios: tuple[float, float, float]
    seconds: float

    @property
    def duration(self) -> float:
        """T [s]."""
        return self.law.duration


class _Spline:
    """x(s) as a cubic spline: the linear maps from (x, M) at the knots to x, x', x'' at points."""

    def __init__(self, grid: np.ndarray, periodic: bool, theta: np.ndarray):
        self.grid, self.periodic = grid, periodic
        N = len(grid) - 1
        self.n = N if periodic else N + 1  # knot values (periodic: x_N = x_0)
        segment = np.repeat(np.arange(N), len(theta))
        th = np.tile(theta, N)
        self.segment, self.theta = segment, th
        self.points = grid[segment] + th * np.diff(grid)[segment]
        h = np.diff(grid)[segment]
        a, b = segment, (segment + 1) % self.n if periodic else segment + 1
        rows = np.arange(len(segment))
        u = 1.0 - th
        cols = np.concatenate([a, b, self.n + a, self.n + b])
        size = (len(segment), 2 * self.n)

        sparse = _sparse()

        def build(values: list[np.ndarray]) -> scipy.sparse.csr_matrix:
            return sparse.csr_matrix((np.concatenate(values), (np.tile(rows, 4), cols)), shape=size)

        self.X = build([u, th, h**2 / 6 * (u**3 - u), h**2 / 6 * (th**3 - th)])
        self.X1 = build([-1 / h, 1 / h, h / 6 * -(3 * u**2 - 1), h / 6 * (3 * th**2 - 1)])
        self.X2 = build([0 * h, 0 * h, u, th])
        self.C1 = self._continuity()

    def _continuity(self) -> scipy.sparse.csr_matrix:
        """The spline's C¹ equations at the inner knots (every knot when periodic)."""
        grid, N, n = self.grid, len(self.grid) - 1, self.n
        knots = np.arange(N) if self.periodic else np.arange(1, N)
        hm = np.where(knots > 0, grid[knots] - grid[knots - 1], grid[N] - grid[N - 1])
        hp = grid[knots + 1] - grid[knots]
        left, right = (knots - 1) % N, (knots + 1) % n if self.periodic else knots + 1
        rows = np.tile(np.arange(len(knots)), 6)
        cols = np.concatenate([n + left, n + knots, n + right, right, knots, left])
        values = np.concatenate(
            [hm, 2 * (hm + hp), hp, -6 / hp, 6 / hp + 6 / hm, -6 / hm]
        )  # fmt: skip
        return _sparse().csr_matrix((values, (rows, cols)), shape=(len(knots), 2 * n))


def _lp(
    spline: _Spline,
    derivatives: tuple[np.ndarray, np.ndarray, np.ndarray],
    limits: tuple[np.ndarray, np.ndarray, np.ndarray],
    x_max: np.ndarray,
    weights: np.ndarray,
    skip: np.ndarray,
    torque: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """One LP: the variables (x, M) at the knots; x at the check points, or an error."""
    from scipy.optimize import linprog  # on first use, as scipy.sparse

    sparse = _sparse()
    dp, ddp, dddp = derivatives
    _, a_max, j_max = limits
    blocks, bounds = [], []
    keep = ~skip
    if torque is not None:  # |A x' / 2 + B x + g| <= tau per joint
        A_t, B_t, g, tau = torque
        for j in range(dp.shape[1]):
            row = sparse.diags(B_t[:, j]) @ spline.X + sparse.diags(0.5 * A_t[:, j]) @ spline.X1
            blocks += [row, -row]
            bounds += [tau[j] - g[:, j], tau[j] + g[:, j]]
    for j in range(dp.shape[1]):
        acc = sparse.diags(ddp[:, j]) @ spline.X + sparse.diags(0.5 * dp[:, j]) @ spline.X1
        blocks += [acc, -acc]
        bounds += [np.full(len(dp), a_max[j])] * 2
        jerk = (
            sparse.diags(dddp[keep, j]) @ spline.X[keep]
            + sparse.diags(1.5 * ddp[keep, j]) @ spline.X1[keep]
            + sparse.diags(0.5 * dp[keep, j]) @ spline.X2[keep]
        )
        room = j_max[j] / np.sqrt(np.maximum(x_max[keep], 1e-300))
        blocks += [jerk, -jerk]
        bounds += [room, room]
    blocks += [spline.X, -spline.X]
    bounds += [x_max, np.zeros(len(x_max))]
    scale = float(np.max(x_max)) or 1.0  # the LP in x / scale: every row of order one
    A = sparse.vstack(blocks, format="csr") * scale
    b = np.concatenate(bounds)
    c = -(spline.X.T @ (weights / np.max(weights)))
    n = spline.n
    box = np.full((2 * n, 2), None, dtype=object)
    box[:n, 0] = 0.0
    if not spline.periodic:  # at rest at both ends
        box[0, 1] = box[n - 1, 1] = 0.0
    result = linprog(
        c, A_ub=A, b_ub=b, A_eq=spline.C1, b_eq=np.zeros(spline.C1.shape[0]),
        bounds=[tuple(r) for r in box], method="highs",
    )  # fmt: skip
    if result.status != 0 or result.x is None:
        raise TimingError(f"the jerk-limited LP has no solution ({result.message})")
    return scale * np.asarray(result.x)


def _torque_rows(
    dynamics: Dynamics, path: PeriodicSpline, probe: np.ndarray, derivatives: tuple[np.ndarray, ...]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A = M p', B = M p'' + C(q, p') p' and g at the check points (RNEA), and tau_max."""
    model, data = dynamics.arm.model, dynamics.arm.model.createData()
    configs = np.asarray(configurations_of(dynamics.arm, path(probe)))
    dp, ddp = derivatives[0], derivatives[1]
    zero = np.zeros(model.nv)
    g = np.array([pin.rnea(model, data, q, zero, zero) for q in configs])
    A = np.array([pin.rnea(model, data, q, zero, v) for q, v in zip(configs, dp, strict=True)]) - g
    B = (
        np.array([pin.rnea(model, data, q, v, a) for q, v, a in zip(configs, dp, ddp, strict=True)])
        - g
    )
    return A, B, g, np.asarray(dynamics.torque, dtype=float)


def _piece_times(spline: _Spline, z: np.ndarray, pieces: int) -> np.ndarray:
    """Durations [s] of ``pieces`` equal parts of every segment, in path order.

    Each is the integral of ds / sqrt(x(s)) over its part, by Gauss-Legendre.
    """
    nodes, w = np.polynomial.legendre.leggauss(QUADRATURE)
    theta = (np.arange(pieces)[:, None] + 0.5 * (nodes[None, :] + 1)) / pieces
    probe = _Spline(spline.grid, spline.periodic, theta.ravel())
    x = np.maximum(probe.X @ z, 1e-300).reshape(-1, QUADRATURE)
    grid = spline.grid
    segment = np.repeat(np.arange(len(grid) - 1), pieces)
    starts = (
        grid[segment] + np.tile(np.arange(pieces) / pieces, len(grid) - 1) * np.diff(grid)[segment]
    )
    h = np.diff(np.append(starts, grid[-1]))  # the parts as the time law's knots cut them
    return 0.5 * h * np.sum(w[None, :] / np.sqrt(x), axis=1)


def _duration(spline: _Spline, z: np.ndarray) -> float:
    """T [s] of the x-spline: the sum of its segments' durations."""
    return float(np.sum(_piece_times(spline, z, 1)))


def jerk_limited(
    timed: TimedPath, jerk: np.ndarray, dynamics: Dynamics | None = None
) -> JerkTiming:
    """The jerk-limited cycle of ``timed`` (its path, grid, limits and mode), |q'''| <= jerk.

    With ``dynamics`` (torque limits) the LP keeps |A(s) sdd + B(s) sd² + g(s)| <= tau_max
    too, its coefficients from Pinocchio's RNEA at the check points (exact: linear in x, x'),
    and the certification checks the torque of the fine samples.

    Raises:
        TimingError: an LP fails, or no time law within the limits is found.
    """
    start = time.perf_counter()
    j_max = np.asarray(jerk, dtype=float)
    periodic = timed.mode is CycleMode.CONTINUOUS
    grid, path = timed.grid, timed.spline
    spline = _Spline(grid, periodic, CHECK_THETA)
    s = spline.points
    # the path's third derivative jumps at its knots (grid points): each end of a segment
    # takes the segment's own side
    inside = np.clip(spline.theta, 1e-9, 1 - 1e-9)
    probe = grid[spline.segment] + inside * np.diff(grid)[spline.segment]
    derivatives = (path(probe, 1), path(probe, 2), path(probe, 3))
    limits = (timed.limits.velocity, timed.limits.acceleration, j_max)
    speed = np.max(np.abs(derivatives[0]) / limits[0], axis=1)
    x_velocity = 1.0 / np.maximum(speed, 1e-300) ** 2
    x_topp = np.interp(s, grid, timed.sd**2)
    x_bar = np.minimum(x_topp, x_velocity)
    N = len(grid) - 1
    skip = np.zeros(len(s), dtype=bool)
    if not periodic:  # the end segments are the quintics from and to rest
        skip[(spline.segment == 0) | (spline.segment == N - 1)] = True
    ds = np.diff(grid)[spline.segment] / len(CHECK_THETA)
    torque = None if dynamics is None else _torque_rows(dynamics, path, probe, derivatives)
    T_prev, delta, passes = np.inf, TRUST, 0
    z = np.zeros(2 * spline.n)
    for passes in range(1, MAX_PASSES + 1):  # noqa: B007 - the count is reported
        x_max = np.minimum(x_velocity, (1 + delta) * x_bar if passes > 1 else x_topp)
        weights = ds / np.maximum(x_bar, 1e-3 * np.max(x_bar)) ** 1.5
        z = _lp(spline, derivatives, limits, x_max, weights, skip, torque)
        x_bar = np.maximum(spline.X @ z, 0.0)
        T = _duration(spline, z)
        if abs(T_prev - T) <= TOLERANCE * T and delta < 0.05:
            break
        T_prev, delta = T, delta / 2
    law = _time_law(spline, z, timed, limits)
    law, stretch, ratios = _certify(law, timed, limits, dynamics)
    return JerkTiming(law, timed.duration, passes, stretch, ratios, time.perf_counter() - start)


def _time_law(
    spline: _Spline, z: np.ndarray, timed: TimedPath, limits: tuple[np.ndarray, ...]
) -> TimeLaw:
    """The quintic time law through the x-spline's states; rest ramps at the stop ends."""
    N = len(spline.grid) - 1
    theta = np.arange(SUBDIVISIONS) / SUBDIVISIONS
    knots = _Spline(spline.grid, spline.periodic, theta)
    x = np.maximum(knots.X @ z, 0.0)
    s = np.append(knots.points, spline.grid[-1])
    x = np.append(x, 0.0 if not spline.periodic else x[0])
    dx = np.append(knots.X1 @ z, (knots.X1 @ z)[0] if spline.periodic else 0.0)
    sd, sdd = np.sqrt(x), 0.5 * dx
    pieces = len(s) - 1
    dt = _piece_times(spline, z, SUBDIVISIONS)
    if not spline.periodic:
        sdd[0] = sdd[-1] = 0.0
        first, last = SUBDIVISIONS, pieces - SUBDIVISIONS  # the end segments' knots
        s = np.concatenate([s[:1], s[first : last + 1], s[-1:]])
        sd = np.concatenate([[0.0], sd[first : last + 1], [0.0]])
        sdd = np.concatenate([[0.0], sdd[first : last + 1], [0.0]])
        inner = dt[first:last]
        dt = np.concatenate([[np.sum(dt[:first])], inner, [np.sum(dt[last:])]])
    t = np.concatenate([[0.0], np.cumsum(dt)])
    law = TimeLaw(t, s, sd, sdd)
    if not spline.periodic and N >= 3:
        law = _ramps(law, timed, limits)
    return law


def _ramps(law: TimeLaw, timed: TimedPath, limits: tuple[np.ndarray, ...]) -> TimeLaw:
    """The stop mode's first and last pieces: the shortest duration on a scan within limits."""
    t = law.t.copy()
    for piece in (0, len(t) - 2):
        base = t[piece + 1] - t[piece]
        best, best_ratio = base, np.inf
        for factor in np.linspace(0.6, 3.0, 49):
            trial = t.copy()
            trial[piece + 1 :] += (factor - 1) * base
            candidate = TimeLaw(trial, law.s, law.sd, law.sdd)
            ratio = _piece_ratio(candidate, piece, timed, limits)
            if ratio <= CERTIFY_TARGET:
                best, best_ratio = factor * base, ratio
                break
            if ratio < best_ratio:
                best, best_ratio = factor * base, ratio
        t[piece + 1 :] += best - base
    return TimeLaw(t, law.s, law.sd, law.sdd)


def _piece_ratio(
    law: TimeLaw, piece: int, timed: TimedPath, limits: tuple[np.ndarray, ...]
) -> float:
    tq = np.linspace(law.t[piece], law.t[piece + 1], 4 * CERTIFY_POINTS)
    s, sd, _, _ = law.path_state(tq)
    if np.any(np.diff(s) < -1e-12) or np.any(sd < -1e-9):
        return np.inf  # not monotone along the path
    return max(_ratios(law, tq, timed, limits))


def _with_law(timed: TimedPath, law: TimeLaw) -> TimedPath:
    """``timed`` moving by ``law``."""
    return replace(timed, law=law, duration=law.duration)


def _fine_times(law: TimeLaw) -> np.ndarray:
    """:data:`CERTIFY_POINTS` equal steps of every piece of ``law``, its end included."""
    fine = np.linspace(0.0, 1.0, CERTIFY_POINTS + 1)[:-1]
    inner = law.t[:-1, None] + fine[None, :] * np.diff(law.t)[:, None]
    return np.append(inner.ravel(), law.t[-1])


def _torque_ratio(law: TimeLaw, tq: np.ndarray, timed: TimedPath, dynamics: Dynamics) -> float:
    """The largest |RNEA torque| / tau_max at times tq."""
    q, qd, qdd = _with_law(timed, law).state(tq)
    return float(np.max(np.abs(dynamics.effort(q, qd, qdd)) / dynamics.torque))


def _ratios(
    law: TimeLaw, tq: np.ndarray, timed: TimedPath, limits: tuple[np.ndarray, ...]
) -> tuple[float, float, float]:
    """The largest |q'| / v, |q''| / a and |q'''| / j at times tq."""
    _, qd, qdd, qddd = _with_law(timed, law).motion(tq)
    v, a, j = limits
    return (
        float(np.max(np.abs(qd) / v)),
        float(np.max(np.abs(qdd) / a)),
        float(np.max(np.abs(qddd) / j)),
    )


def _certify(
    law: TimeLaw,
    timed: TimedPath,
    limits: tuple[np.ndarray, ...],
    dynamics: Dynamics | None = None,
) -> tuple[TimeLaw, float, tuple[float, float, float]]:
    """The law, slowed uniformly where its fine samples exceed a limit, and the ratios."""
    tq = _fine_times(law)
    rv, ra, rj = _ratios(law, tq, timed, limits)
    target = CERTIFY_TARGET
    stretch = max(1.0, rv / target, np.sqrt(ra / target), np.cbrt(rj / target))
    if dynamics is not None:  # torque: gravity does not scale, so slow down until it fits
        coarse = tq[:: max(1, CERTIFY_POINTS // 4)]
        for _ in range(TORQUE_PASSES):
            ratio = _torque_ratio(law.stretched(stretch), coarse * stretch, timed, dynamics)
            if ratio <= target:
                break
            stretch *= min(np.sqrt(ratio / target), 1.5) * (1 + 1e-4)
        else:
            raise TimingError("no jerk-limited time law within the torque limits was found")
    if stretch > 1.0:
        law = law.stretched(stretch)
        rv, ra, rj = _ratios(law, tq * stretch, timed, limits)
    if not (np.all(np.isfinite((rv, ra, rj))) and 0 < law.duration < MAX_SLOWDOWN * timed.duration):
        raise TimingError(
            "no jerk-limited time law within the limits was found (the LP's path speed falls "
            f"to zero inside the path: T would be {law.duration:.3g} s against "
            f"{timed.duration:.3g} s without jerk limits)"
        )
    return law, float(stretch), (rv, ra, rj)


#: A limit counts as active on the jerk-limited law where it is within this of its bound.
ACTIVE_SHARE = 2e-2


def jerk_timed(timed: TimedPath, jerk: np.ndarray, dynamics: Dynamics | None = None) -> TimedPath:
    """``timed`` with its jerk-limited time law: T, the law and the limits active on it.

    The active limits are read off the law on its fine check (within :data:`ACTIVE_SHARE` of
    the bound), by the s measure where each is, longest first.

    Raises:
        TimingError: as :func:`jerk_limited`.
    """
    found = jerk_limited(timed, jerk, dynamics)
    law = found.law
    active = _active(_with_law(timed, law), _fine_times(law), np.asarray(jerk), dynamics)
    return replace(
        timed, duration=law.duration, law=law, jerk_free_duration=timed.duration,
        active=active, seam_speed=float(law.sd[0]), stretch=found.stretch,
    )  # fmt: skip


def _active(
    timed: TimedPath, tq: np.ndarray, jerk: np.ndarray, dynamics: Dynamics | None
) -> tuple[ActiveLimit, ...]:
    """The limits within :data:`ACTIVE_SHARE` of their bound at times tq, longest first."""
    s = timed.path_state(tq)[0]
    q, qd, qdd, qddd = timed.motion(tq)
    limits = timed.limits
    weight = np.gradient(s)
    kinds = [
        (LimitKind.VELOCITY, qd, limits.velocity),
        (LimitKind.ACCELERATION, qdd, limits.acceleration),
        (LimitKind.JERK, qddd, jerk),
    ]
    if dynamics is not None:
        kinds.append((LimitKind.TORQUE, dynamics.effort(q, qd, qdd), dynamics.torque))
    out = []
    for kind, values, bound in kinds:
        near = np.abs(values) >= (1 - ACTIVE_SHARE) * bound
        for j, name in enumerate(limits.joint_names):
            where = np.flatnonzero(near[:, j])
            if len(where):
                length = float(np.sum(weight[where]))
                out.append(ActiveLimit(kind, name, float(s[where[0]]), float(s[where[-1]]), length))
    return tuple(sorted(out, key=lambda a: -a.length))
