"""Joint torques of a timed path: the payload, Pinocchio's inverse dynamics, the binding limit.

:func:`with_payload` adds a point mass at the tool frame to a copy of an arm's model (the
kinematics unchanged). :class:`Dynamics` is that arm with its torque limits: the inverse
dynamics tau = rnea(q, qd, qdd) in joint coordinates (toppra's ``JointTorqueConstraint``),
the torque along a path p(s) as a(s) sdd + b(s) sd² + c(s) with a = M(q) p',
b = M(q) p'' + C(q, p') p' and c = g(q) (:meth:`Dynamics.coefficients`), the effort along a
sampled trajectory, and the check that the path is feasible at rest at all
(:meth:`Dynamics.check_at_rest`: |g(q(s))| <= tau_max).

:func:`binding_constraint` reads the limit that decides the cycle time from the native
timing's active limits (:attr:`~.parametrize.TimedPath.active`): the joint and kind
(velocity, acceleration, torque) whose limit is active over the greatest length of path, the
s range where it is active and its share of the path; no inverse dynamics is evaluated for it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from .._values import without_caches
from ..errors import InvalidOptionError, TimingError
from ..kinematics import Arm
from .limits import TimingLimits
from .spline import PeriodicSpline, configurations_of

if TYPE_CHECKING:
    from .parametrize import TimedPath

#: Radius [m] of the sphere the payload's point mass is spread over (its inertia about its
#: centre, m r² 2/5, is then negligible).
POINT_RADIUS = 1e-6

#: The kinds of limit, as :attr:`BindingConstraint.kind` names them.
KINDS = ("velocity", "acceleration", "torque")


def with_payload(arm: Arm, kg: float) -> Arm:
    """``arm`` with a point mass of ``kg`` [kg] at its tool frame (a copy; ``arm`` unchanged).

    The mass is added to the body of the frame's parent joint at the frame's placement
    (``pin.Inertia.FromSphere(kg, POINT_RADIUS)`` moved there), so the kinematics (joints,
    frames, limits) are those of ``arm`` and only the inertias of that body change. ``kg``
    = 0 returns ``arm`` itself.

    Raises:
        InvalidOptionError: ``kg`` is negative or not finite.
    """
    if isinstance(kg, bool) or not (isinstance(kg, int | float) and np.isfinite(kg) and kg >= 0):
        raise InvalidOptionError(f"payload must be a finite mass >= 0 [kg], got {kg!r}")
    if kg == 0:
        return arm
    model = pin.Model(arm.model)
    frame = model.frames[arm.frame_id]
    joint = frame.parentJoint
    mass = frame.placement.act(pin.Inertia.FromSphere(float(kg), POINT_RADIUS))
    model.inertias[joint] = model.inertias[joint] + mass
    other = object.__new__(Arm)
    other.__dict__.update(without_caches(arm.__dict__))
    other.model = model
    other._data = model.createData()
    other.notes = (*arm.notes, f"a payload of {kg:g} kg at the tool frame {arm.frame_name!r}")
    return other


class Dynamics:
    """The (payload) arm's inverse dynamics and torque limits, in joint coordinates.

    Attributes:
        arm: the arm the torques are computed with (its payload added).
        torque: tau_max per joint coordinate [N m or N].
        names: one name per joint coordinate.
        payload: the payload [kg] of ``arm`` (for messages).
    """

    def __init__(self, arm: Arm, limits: TimingLimits):
        if limits.torque is None:
            raise InvalidOptionError("the limits have no torque limits (torque_limits=False)")
        self.arm = arm
        self.torque = np.asarray(limits.torque, dtype=float)
        self.names = limits.joint_names
        self.payload = float(limits.payload)
        self._cached_data: Any = None

    @classmethod
    def of(cls, arm: Arm, limits: TimingLimits) -> Dynamics | None:
        """The dynamics of ``arm`` with the limits' payload; None without torque limits."""
        if limits.torque is None:
            return None
        return cls(with_payload(arm, limits.payload), limits)

    def __getstate__(self) -> dict[str, Any]:
        return without_caches(self.__dict__)

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._cached_data = None

    @property
    def _data(self) -> Any:
        if self._cached_data is None:
            self._cached_data = self.arm.model.createData()
        return self._cached_data

    def _configuration(self, q: np.ndarray) -> np.ndarray:
        if self.arm.is_vector_space:
            return np.asarray(q, dtype=float)
        return np.asarray(configurations_of(self.arm, np.atleast_2d(q))[0])

    def inverse(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Tau = rnea(q, qd, qdd) [N m] at joint coordinates q (toppra's ``inv_dyn``)."""
        model, data = self.arm.model, self._data
        config = self._configuration(np.asarray(q, dtype=float))
        return np.array(
            pin.rnea(model, data, config, np.asarray(qd, float), np.asarray(qdd, float))
        )

    def effort(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """The torque of every sample (N, nv) [N m] of positions, velocities, accelerations."""
        model, data = self.arm.model, self._data
        configs = np.asarray(configurations_of(self.arm, np.atleast_2d(q)))
        return np.array(
            [pin.rnea(model, data, c, v, a) for c, v, a in zip(configs, qd, qdd, strict=True)]
        )

    def coefficients(
        self, spline: PeriodicSpline, s: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """a(s), b(s), c(s) (each (N, nv)) of the torque a sdd + b sd² + c along the path."""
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

    def check_at_rest(self, spline: PeriodicSpline, grid: np.ndarray) -> None:
        """Raise :class:`TimingError` if the gravity torque exceeds a limit on the grid.

        Such a path cannot be run at any speed; the message names the joint, the s where
        its gravity torque is largest against its limit, the torque and the limit.
        """
        model, data = self.arm.model, self._data
        configs = np.asarray(configurations_of(self.arm, spline(np.asarray(grid, float))))
        gravity = np.array([pin.computeGeneralizedGravity(model, data, c) for c in configs])
        use = np.abs(gravity) / self.torque
        k, j = np.unravel_index(int(np.argmax(use)), use.shape)
        if use[k, j] > 1.0:
            raise TimingError(
                f"infeasible even at rest: the gravity torque of joint {self.names[j]!r} at "
                f"s = {float(grid[k]):.3f} m is {abs(gravity[k, j]):.3g} N m, above its limit "
                f"{self.torque[j]:.3g} N m (payload {self.payload:g} kg)"
            )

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


@dataclass(frozen=True)
class BindingConstraint:
    """The limit that decides a cycle's time: the native timing's longest active limit.

    Attributes:
        joint: the joint coordinate's name.
        index: its index (0-based) among the arm's joint coordinates.
        kind: ``velocity``, ``acceleration`` or ``torque``.
        s_start: the first gridpoint s where the limit is active [m].
        s_end: the last one [m] (the limit need not be active all the way between).
        share: the fraction of the path's length where the limit is active (in [0, 1]).
    """

    joint: str
    index: int
    kind: str
    s_start: float
    s_end: float
    share: float

    @property
    def label(self) -> str:
        """Short form for a table: ``j3 torque`` (the joint's 1-based index)."""
        return f"j{self.index + 1} {self.kind}"

    def describe(self) -> str:
        """A sentence part: ``the torque limit of joint 'joint3' (active over 40% ...)``."""
        return (
            f"the {self.kind} limit of joint {self.joint!r} (active over "
            f"{100 * self.share:.0f}% of the path, between s = {self.s_start:.3f} and "
            f"{self.s_end:.3f} m)"
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record."""
        return {
            "joint": self.joint,
            "index": self.index,
            "kind": self.kind,
            "s_start": self.s_start,
            "s_end": self.s_end,
            "share": self.share,
        }

    @classmethod
    def from_dict(cls, record: dict[str, Any]) -> BindingConstraint:
        """Rebuild from :meth:`to_dict` output (an older record's ``peak`` is ignored)."""
        return cls(
            str(record["joint"]), int(record["index"]), str(record["kind"]),
            float(record["s_start"]), float(record["s_end"]), float(record["share"]),
        )  # fmt: skip


def binding_constraint(timed: TimedPath) -> BindingConstraint | None:
    """The limit active over the greatest length of a natively timed cycle.

    Read from the native TOPP-RA's active limits (``timed.active``, longest first: a limit is
    active at a gridpoint where it is within :data:`~.topp.ACTIVE_TOLERANCE` of its bound):
    the first one's joint and kind, its first and last active s, and its active length as a
    share of the path's. No inverse dynamics runs here. None where no limit is active
    (a profile timed by toppra, which reports none).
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
