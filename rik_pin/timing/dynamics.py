"""Joint torques of a timed path: the payload and Pinocchio's inverse dynamics.

:func:`with_payload` adds a point mass at the tool frame to a copy of an arm's model (the
kinematics unchanged). :class:`Dynamics` is that arm with its torque limits: the native
timing takes its arm and ``torque`` (the core evaluates the RNEA itself), and
:meth:`Dynamics.effort` gives the torque tau = rnea(q, qd, qdd) of every sample of a
trajectory. The limit that decides the cycle time is read from the native timing's active
limits (:func:`~.profile.binding_constraint`), with no inverse dynamics evaluated for it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from .._values import without_caches
from ..errors import InvalidOptionError
from ..kinematics import Arm
from .limits import TimingLimits
from .spline import configurations_of

#: Radius [m] of the sphere the payload's point mass is spread over (its inertia about its
#: centre, m r² 2/5, is then negligible).
POINT_RADIUS = 1e-6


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
        torque: the torque limits the cycle is timed within, per joint coordinate [N m or N]:
            the effort limits less the limits' ``torque_margin``
            (:attr:`~.limits.TimingLimits.timed_torque`).
    """

    def __init__(self, arm: Arm, limits: TimingLimits):
        if limits.torque is None:
            raise InvalidOptionError("the limits have no torque limits (torque_limits=False)")
        self.arm = arm
        self.torque = np.asarray(limits.timed_torque, dtype=float)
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

    def effort(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """The torque of every sample (N, nv) [N m] of positions, velocities, accelerations."""
        model, data = self.arm.model, self._data
        configs = np.asarray(configurations_of(self.arm, np.atleast_2d(q)))
        return np.array(
            [pin.rnea(model, data, c, v, a) for c, v, a in zip(configs, qd, qdd, strict=True)]
        )
