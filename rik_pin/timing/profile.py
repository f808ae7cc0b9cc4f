"""A timed cycle's path-speed profile and the limits active on it.

:class:`TimedPath` is a periodic joint path p(s) with its time-optimal path speed sd(s) on a
grid s_0 < ... < s_N [m]: between grid points the path acceleration sdd = u_i is constant,
so sd² is linear in s and segment i lasts 2 (s_i+1 - s_i) / (sd_i + sd_i+1) [s].
:class:`ActiveLimit` is a limit within tolerance of its bound on that profile (of the kind
:class:`LimitKind`), and :class:`BindingConstraint` (:func:`binding_constraint`) the one
active over the greatest length of path: the limit that decides the cycle time.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Any

import numpy as np

from .._enums import parse_choice
from .._values import ArrayValue
from .limits import CycleMode, TimingLimits
from .spline import PeriodicSpline


class LimitKind(str, Enum):
    """The kind of a joint limit; the values are the names shown to users."""

    VELOCITY = "velocity"
    ACCELERATION = "acceleration"
    TORQUE = "torque"
    JERK = "jerk"

    def __str__(self) -> str:
        """The value, as a user reads it (``f"{kind}"`` too): ``torque``."""
        return self.value


@dataclass(frozen=True, eq=False)
class ActiveLimit(ArrayValue):
    """A limit active on the timed profile (within :data:`~.topp.ACTIVE_TOLERANCE` of its bound).

    Attributes:
        kind: :class:`LimitKind` (a value string is parsed).
        joint: the joint coordinate's name.
        s_first, s_last: the first and last gridpoint s where it is active [m].
        length: the s measure of the gridpoints where it is active [m].
    """

    kind: LimitKind
    joint: str
    s_first: float
    s_last: float
    length: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "kind", parse_choice(LimitKind, self.kind, "limit kind"))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record."""
        return {
            "kind": self.kind.value, "joint": self.joint, "s_first": self.s_first,
            "s_last": self.s_last, "length": self.length,
        }  # fmt: skip


@dataclass(frozen=True, eq=False)
class TimeLaw(ArrayValue):
    """s(t) as a C² piecewise quintic through states at knots t_0 = 0 < ... < t_K = T.

    Attributes:
        t: knot times [s] (K + 1,).
        s: path positions at the knots [m].
        sd: path speeds [m/s].
        sdd: path accelerations [m/s²].
    """

    t: np.ndarray
    s: np.ndarray
    sd: np.ndarray
    sdd: np.ndarray

    @property
    def duration(self) -> float:
        """T [s]."""
        return float(self.t[-1])

    def stretched(self, factor: float) -> TimeLaw:
        """The same path run ``factor`` times slower (t * c, sd / c, sdd / c²)."""
        return TimeLaw(self.t * factor, self.s, self.sd / factor, self.sdd / factor**2)

    def path_state(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """S [m], sd [m/s], sdd [m/s²] and sddd [m/s³] at times t [s] (clipped to [0, T])."""
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        i = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, len(self.t) - 2)
        h = self.t[i + 1] - self.t[i]
        c = _quintic(self, i)
        tau = (t - self.t[i]) / h
        s = ((((c[5] * tau + c[4]) * tau + c[3]) * tau + c[2]) * tau + c[1]) * tau + c[0]
        ds = (((5 * c[5] * tau + 4 * c[4]) * tau + 3 * c[3]) * tau + 2 * c[2]) * tau + c[1]
        dds = ((20 * c[5] * tau + 12 * c[4]) * tau + 6 * c[3]) * tau + 2 * c[2]
        ddds = (60 * c[5] * tau + 24 * c[4]) * tau + 6 * c[3]
        return s, ds / h, dds / h**2, ddds / h**3


def _quintic(law: TimeLaw, i: np.ndarray) -> tuple[np.ndarray, ...]:
    """Coefficients c_0..c_5 in tau = (t - t_i) / h of the quintic Hermite piece i."""
    h = law.t[i + 1] - law.t[i]
    p0, v0, a0 = law.s[i], law.sd[i] * h, law.sdd[i] * h * h
    p1, v1, a1 = law.s[i + 1], law.sd[i + 1] * h, law.sdd[i + 1] * h * h
    d = p1 - p0
    c3 = 10 * d - 6 * v0 - 4 * v1 - 1.5 * a0 + 0.5 * a1
    c4 = -15 * d + 8 * v0 + 7 * v1 + 1.5 * a0 - a1
    c5 = 6 * d - 3 * v0 - 3 * v1 - 0.5 * a0 + 0.5 * a1
    return p0, v0, 0.5 * a0, c3, c4, c5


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
        stretch: the uniform slow-down c >= 1 applied to sd after timing (1 for the
            native timing, which tightens the limits of the stages whose profile exceeds
            them instead; above 1 only from the toppra oracle of the tests).
        active: the limits active on the profile, longest first (the native timing's;
            () from the toppra oracle).
        law: under jerk limits, the jerk-limited time law s(t) that replaces the profile
            (:mod:`~.jerk`; ``duration`` is its T); None otherwise.
        jerk_free_duration: under jerk limits, T of the velocity/acceleration(/torque)
            profile (``grid``, ``sd``) the law was found from [s]; None otherwise.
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
    law: TimeLaw | None = None
    jerk_free_duration: float | None = None

    @property
    def times(self) -> np.ndarray:
        """Time t_i at each grid point [s], from 0 to T."""
        return grid_times(self.grid, self.sd)

    def path_state(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Path position s [m], speed sd [m/s] and acceleration sdd [m/s²] at times t [s]."""
        if self.law is not None:
            return self.law.path_state(t)[:3]
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        times, grid, sd = self.times, self.grid, self.sd
        u = path_accelerations(grid, sd)
        i = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(u) - 1)
        dt = t - times[i]
        s = np.minimum(grid[i] + sd[i] * dt + 0.5 * u[i] * dt**2, grid[i + 1])
        speed = sd[i] + u[i] * dt
        end = t >= times[-1]  # the seam exactly: s = s_max, sd = sd_N
        return np.where(end, grid[-1], s), np.where(end, sd[-1], speed), u[i]

    def state(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint positions [rad], velocities [rad/s] and accelerations [rad/s²] at times t."""
        q, qd, qdd, _ = self.motion(t)
        return q, qd, qdd

    def jerk(self, t: np.ndarray) -> np.ndarray:
        """Joint jerks [rad/s³] at times t (see :meth:`motion`)."""
        return self.motion(t)[3]

    def motion(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Q [rad], q' [rad/s], q'' [rad/s²] and q''' [rad/s³] at times t, from the path's.

        q' = p' sd, q'' = p'' sd² + p' sdd, q''' = p''' sd³ + 3 p'' sd sdd + p' sddd. Without a
        time law the path acceleration is constant on each grid segment: sddd = 0 between
        grid points and its jumps at them are left out.
        """
        if self.law is None:
            s, sd, sdd = self.path_state(t)
            sddd = np.zeros_like(s)
        else:
            s, sd, sdd, sddd = self.law.path_state(t)
        dp, ddp, dddp = self.spline(s, 1), self.spline(s, 2), self.spline(s, 3)
        qd = dp * sd[:, None]
        qdd = ddp * (sd**2)[:, None] + dp * sdd[:, None]
        qddd = dddp * (sd**3)[:, None] + 3 * ddp * (sd * sdd)[:, None] + dp * sddd[:, None]
        return self.spline(s), qd, qdd, qddd


def grid_times(grid: np.ndarray, sd: np.ndarray) -> np.ndarray:
    """Time t_i [s] at grid points s_i [m] with path speeds sd_i [m/s], from t_0 = 0."""
    return np.concatenate([[0.0], np.cumsum(2.0 * np.diff(grid) / (sd[:-1] + sd[1:]))])


def path_accelerations(grid: np.ndarray, sd: np.ndarray) -> np.ndarray:
    """The constant path acceleration sdd [m/s²] of each grid segment (N,)."""
    return 0.5 * np.diff(sd**2) / np.diff(grid)


@dataclass(frozen=True)
class BindingConstraint:
    """The limit that decides a cycle's time: the native timing's longest active limit.

    Attributes:
        joint: the joint coordinate's name.
        index: its index (0-based) among the arm's joint coordinates.
        kind: :class:`LimitKind` (a value string is parsed).
        s_start: the first gridpoint s where the limit is active [m].
        s_end: the last one [m] (the limit need not be active all the way between).
        share: the fraction of the path's length where the limit is active (in [0, 1]).
    """

    joint: str
    index: int
    kind: LimitKind
    s_start: float
    s_end: float
    share: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "kind", parse_choice(LimitKind, self.kind, "limit kind"))

    @property
    def label(self) -> str:
        """Short form for a table: ``j3 torque`` (the joint's 1-based index)."""
        return f"j{self.index + 1} {self.kind.value}"

    def describe(self) -> str:
        """A sentence part: ``the torque limit of joint 'joint3' (active over 40% ...)``."""
        return (
            f"the {self.kind.value} limit of joint {self.joint!r} (active over "
            f"{100 * self.share:.0f}% of the path, between s = {self.s_start:.3f} and "
            f"{self.s_end:.3f} m)"
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record."""
        return {
            "joint": self.joint,
            "index": self.index,
            "kind": self.kind.value,
            "s_start": self.s_start,
            "s_end": self.s_end,
            "share": self.share,
        }

    @classmethod
    def from_dict(cls, record: dict[str, Any]) -> BindingConstraint:
        """Rebuild from :meth:`to_dict` output (an older record's ``peak`` is ignored)."""
        return cls(
            str(record["joint"]), int(record["index"]),
            parse_choice(LimitKind, str(record["kind"]), "limit kind"),
            float(record["s_start"]), float(record["s_end"]), float(record["share"]),
        )  # fmt: skip


def binding_constraint(timed: TimedPath) -> BindingConstraint | None:
    """The limit active over the greatest length of a natively timed cycle.

    Read from the native TOPP-RA's active limits (``timed.active``, longest first: a limit is
    active at a gridpoint where it is within :data:`~.topp.ACTIVE_TOLERANCE` of its bound):
    the first one's joint and kind, its first and last active s, and its active length as a
    share of the path's. No inverse dynamics runs here. None where no limit is active
    (a profile timed by the toppra oracle, which reports none).
    """
    if not timed.active:
        return None
    top = timed.active[0]
    names = list(timed.limits.joint_names)
    length = float(timed.grid[-1] - timed.grid[0])
    return BindingConstraint(
        joint=top.joint,
        index=names.index(top.joint),
        kind=top.kind,
        s_start=float(top.s_first),
        s_end=float(top.s_last),
        share=float(min(max(top.length / length, 0.0), 1.0)) if length > 0 else 0.0,
    )
