"""Joint velocity, acceleration and torque limits of a timed trajectory, and the timing options.

Velocity limits come from the model (``model.velocityLimit``, the URDF's
``<limit velocity=...>``) unless given; acceleration limits are never in a URDF, so they come
from :attr:`TimingOptions.acceleration` or, by default, from :data:`ACCELERATION_DEFAULTS`
(keyed by the model's name) and else :data:`DEFAULT_ACCELERATION`. Torque limits, with
:attr:`TimingOptions.torque_limits`, come from the model (``model.effortLimit``, the URDF's
``<limit effort=...>``) unless a joint's is overridden by :attr:`TimingOptions.effort`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum
from typing import Any

import numpy as np

from .._enums import parse_choice
from .._values import ArrayValue
from ..errors import DimensionError, InvalidOptionError, MissingJerkLimitError, MissingLimitError
from ..kinematics import Arm

#: Acceleration limit [rad/s²] of every joint of an arm without its own default.
DEFAULT_ACCELERATION = 10.0

#: Acceleration limits [rad/s²] per arm (the model's name): one value, or one per joint name
#: (a joint not listed gets :data:`DEFAULT_ACCELERATION`, so a reduced model still works).
#: The bundled pendula (URDF velocity limit 10 rad/s) get 20 rad/s²; panda the per-joint
#: maxima of Franka's datasheet.
ACCELERATION_DEFAULTS: dict[str, float | dict[str, float]] = {
    "pend3": 20.0,
    "pend5": 20.0,
    "arm22": 20.0,
    "panda": {
        "panda_joint1": 15.0,
        "panda_joint2": 7.5,
        "panda_joint3": 10.0,
        "panda_joint4": 12.5,
        "panda_joint5": 15.0,
        "panda_joint6": 20.0,
        "panda_joint7": 20.0,
    },
}


#: Jerk limits [rad/s³] per arm (the model's name), one per joint name: panda's are the
#: maxima of Franka's datasheet. An arm without an entry needs them given
#: (:attr:`TimingOptions.jerk`, ``--jerk-limit``).
JERK_DEFAULTS: dict[str, dict[str, float]] = {
    "panda": {
        "panda_joint1": 7500.0,
        "panda_joint2": 3750.0,
        "panda_joint3": 5000.0,
        "panda_joint4": 6250.0,
        "panda_joint5": 7500.0,
        "panda_joint6": 10000.0,
        "panda_joint7": 10000.0,
    },
}


def default_acceleration(arm: Arm, names: tuple[str, ...]) -> np.ndarray:
    """The default acceleration limit [rad/s²] of each joint (:data:`ACCELERATION_DEFAULTS`)."""
    entry = ACCELERATION_DEFAULTS.get(str(arm.model.name), DEFAULT_ACCELERATION)
    if isinstance(entry, dict):
        return np.array([entry.get(name, DEFAULT_ACCELERATION) for name in names])
    return np.full(len(names), float(entry))


#: Where each limit can be given instead, for error messages.
VELOCITY_OPTION = "TimingOptions(velocity=...) / --velocity-limit [rad/s]"
ACCELERATION_OPTION = "TimingOptions(acceleration=...) / --accel-limit [rad/s²]"
EFFORT_OPTION = "TimingOptions(effort=((joint, value), ...)) / --effort-limit J=V [N m or N]"
JERK_OPTION = "TimingOptions(jerk=...) / --jerk-limit J [J ...] [rad/s³]"


class CycleMode(str, Enum):
    """How one cycle joins the next.

    ``stop``: the path speed is zero at the entry, each cycle on its own. ``continuous``: the
    speed at the end of a cycle equals that at the start of the next (the largest common
    speed at the seam for which the cycle is feasible), so cycles chain without stopping.
    """

    CONTINUOUS = "continuous"
    STOP = "stop"


Limit = float | Sequence[float] | None


@dataclass(frozen=True)
class TimingOptions:
    """Options of the time-optimal parametrisation.

    Attributes:
        mode: :class:`CycleMode` (default ``stop``).
        acceleration: acceleration limit [rad/s²], one value or one per joint; None for the
            arm's default (:data:`ACCELERATION_DEFAULTS`, else :data:`DEFAULT_ACCELERATION`).
        velocity: velocity limit [rad/s], one value or one per joint; None for the model's.
        velocity_scale: fraction of the velocity limits used, in (0, 1] (default 1).
        grid_per_segment: timing grid segments per spline segment (at least 2; default 8).
        min_grid: timing grid segments over the loop at least (default 256); on a finer
            grid the check between gridpoints tightens fewer stages.
        seam_tolerance: relative precision of the bisection on the seam speed (continuous).
        torque_limits: time within the joint torque limits too (default False): the URDF's
            effort limits (``model.effortLimit``), a joint's replaced by ``effort``.
        effort: torque limits [N m, or N for a prismatic joint] that replace the model's,
            as (joint name, value) pairs; None for the model's (only with
            ``torque_limits``).
        payload: a point mass [kg] at the tool frame, added to the model before the torques
            are computed (default 0; only with ``torque_limits``).
        torque_margin: the fraction of each effort limit kept free for the controller, in
            [0, 1) (default 0; only with ``torque_limits``): the cycle is timed within
            (1 - torque_margin) tau_max, so feedback has that much torque left.
        jerk_limits: time within joint jerk limits too (default False): the arm's
            (:data:`JERK_DEFAULTS`) unless ``jerk`` gives them; the cycle is then the
            jerk-limited time law of :mod:`~.jerk`.
        jerk: jerk limits [rad/s³], one value or one per joint (implies ``jerk_limits``);
            None for the arm's defaults.
    """

    mode: CycleMode = CycleMode.STOP
    acceleration: Limit = None
    velocity: Limit = None
    velocity_scale: float = 1.0
    grid_per_segment: int = 8
    min_grid: int = 256
    seam_tolerance: float = 1e-3
    torque_limits: bool = False
    effort: tuple[tuple[str, float], ...] | None = None
    payload: float = 0.0
    torque_margin: float = 0.0
    jerk_limits: bool = False
    jerk: Limit = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "mode", parse_choice(CycleMode, self.mode, "cycle mode"))
        for name in ("acceleration", "velocity", "jerk"):
            value = getattr(self, name)
            if value is None:
                continue
            array = np.atleast_1d(np.asarray(value, dtype=float))
            if array.ndim != 1 or not (np.all(np.isfinite(array)) and np.all(array > 0)):
                raise InvalidOptionError(
                    f"{name} limit must be positive finite numbers, got {value!r}"
                )
            object.__setattr__(self, name, tuple(float(v) for v in array))
        scale = self.velocity_scale
        if not (np.isfinite(scale) and 0 < scale <= 1):
            raise InvalidOptionError(f"velocity_scale must be in (0, 1], got {scale}")
        if not (np.isfinite(self.seam_tolerance) and 0 < self.seam_tolerance < 1):
            raise InvalidOptionError(f"seam_tolerance must be in (0, 1), got {self.seam_tolerance}")
        for name, least in (("grid_per_segment", 2), ("min_grid", 4)):
            if not float(getattr(self, name)) >= least:
                raise InvalidOptionError(
                    f"{name} must be at least {least}, got {getattr(self, name)}"
                )
        object.__setattr__(self, "torque_limits", bool(self.torque_limits))
        object.__setattr__(self, "jerk_limits", bool(self.jerk_limits) or self.jerk is not None)
        if self.effort is not None:
            object.__setattr__(self, "effort", _effort_pairs(self.effort))
        payload = self.payload
        if isinstance(payload, bool) or not (
            isinstance(payload, int | float) and np.isfinite(payload) and payload >= 0
        ):
            raise InvalidOptionError(f"payload must be a finite mass >= 0 [kg], got {payload!r}")
        object.__setattr__(self, "payload", float(payload))
        margin = self.torque_margin
        if isinstance(margin, bool) or not (
            isinstance(margin, int | float) and np.isfinite(margin) and 0 <= margin < 1
        ):
            raise InvalidOptionError(
                f"torque_margin must be a fraction in [0, 1) of the effort limits, got {margin!r}"
            )
        object.__setattr__(self, "torque_margin", float(margin))
        if not self.torque_limits:
            unused = [n for n in ("effort", "payload", "torque_margin") if getattr(self, n)]
            if unused:
                raise InvalidOptionError(
                    f"{' and '.join(unused)} have no effect without torque_limits=True "
                    "(--torque-limits)"
                )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready copy."""
        return {
            "mode": self.mode.value,
            "acceleration": self.acceleration,
            "velocity": self.velocity,
            "velocity_scale": self.velocity_scale,
            "grid_per_segment": self.grid_per_segment,
            "min_grid": self.min_grid,
            "seam_tolerance": self.seam_tolerance,
            "torque_limits": self.torque_limits,
            "effort": None if self.effort is None else [list(p) for p in self.effort],
            "payload": self.payload,
            "torque_margin": self.torque_margin,
            "jerk_limits": self.jerk_limits,
            "jerk": self.jerk,
        }


def _effort_pairs(value: Any) -> tuple[tuple[str, float], ...]:
    """``value`` as (joint, torque limit) pairs, each name once, each limit positive finite."""
    pairs: list[tuple[str, float]] = []
    try:
        items = list(value.items()) if isinstance(value, dict) else list(value)
        for name, limit in items:
            pairs.append((str(name), float(limit)))
    except (TypeError, ValueError):
        raise InvalidOptionError(
            f"effort must be (joint name, limit) pairs, got {value!r}"
        ) from None
    names = [n for n, _ in pairs]
    for name, limit in pairs:
        if not (np.isfinite(limit) and limit > 0):
            raise InvalidOptionError(
                f"effort limit of {name!r} must be a positive finite number [N m], got {limit!r}"
            )
        if names.count(name) > 1:
            raise InvalidOptionError(f"effort limit of {name!r} given more than once")
    return tuple(pairs)


@dataclass(frozen=True, eq=False)
class TimingLimits(ArrayValue):
    """The limits a trajectory is timed within, one per joint coordinate.

    Attributes:
        joint_names: names of the joints (nv).
        velocity: velocity limits used [rad/s] (after ``velocity_scale``).
        acceleration: acceleration limits [rad/s²].
        velocity_scale: the fraction of the model's (or given) velocity limits in ``velocity``.
        torque: torque limits tau_max [N m or N] per joint coordinate; None when the cycle
            is not timed within torque limits.
        payload: the point mass at the tool frame the torques are computed with [kg].
        torque_margin: the fraction of ``torque`` kept free for the controller: the cycle is
            timed within :attr:`timed_torque` = (1 - torque_margin) ``torque``.
        jerk: jerk limits [rad/s³] per joint coordinate; None when the cycle is not
            jerk-limited.
    """

    joint_names: tuple[str, ...]
    velocity: np.ndarray
    acceleration: np.ndarray
    velocity_scale: float
    torque: np.ndarray | None = None
    payload: float = 0.0
    torque_margin: float = 0.0
    jerk: np.ndarray | None = None

    @property
    def timed_torque(self) -> np.ndarray | None:
        """The torque limits the cycle is timed within [N m]: (1 - torque_margin) tau_max."""
        return None if self.torque is None else (1.0 - self.torque_margin) * self.torque

    @classmethod
    def for_arm(cls, arm: Arm, options: TimingOptions = TimingOptions()) -> TimingLimits:  # noqa: B008
        """The limits of ``arm`` under ``options``.

        Raises:
            MissingLimitError: a joint's velocity limit (or, with ``torque_limits``, its
                effort limit) is zero, missing or infinite in the model and none is given
                (the message names the joint and the option).
            DimensionError: a per-joint option has the wrong length.
            InvalidOptionError: ``effort`` names a joint the arm does not have (the
                message lists its joints).
        """
        names = _coordinate_names(arm)
        if options.velocity is None:
            velocity = np.array(arm.model.velocityLimit, dtype=float)
            for name, value in zip(names, velocity, strict=True):
                if not (np.isfinite(value) and value > 0):
                    raise MissingLimitError(name, "velocity", float(value), VELOCITY_OPTION)
        else:
            velocity = _per_joint(options.velocity, names, "velocity")
        if options.acceleration is None:
            acceleration = default_acceleration(arm, names)
        else:
            acceleration = _per_joint(options.acceleration, names, "acceleration")
        torque = _torque_limits(arm, names, options) if options.torque_limits else None
        return cls(
            joint_names=names,
            velocity=velocity * options.velocity_scale,
            acceleration=acceleration,
            velocity_scale=float(options.velocity_scale),
            torque=torque,
            payload=float(options.payload) if options.torque_limits else 0.0,
            torque_margin=float(options.torque_margin) if options.torque_limits else 0.0,
            jerk=_jerk_limits(arm, names, options) if options.jerk_limits else None,
        )

    def scaled(self, factor: float) -> TimingLimits:
        """These limits with velocity times ``factor`` and acceleration times ``factor``²."""
        return TimingLimits(
            self.joint_names, self.velocity * factor, self.acceleration * factor**2,
            self.velocity_scale, self.torque, self.payload, self.torque_margin, self.jerk,
        )  # fmt: skip

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record."""
        return {
            "joint_names": list(self.joint_names),
            "velocity": self.velocity.tolist(),
            "acceleration": self.acceleration.tolist(),
            "velocity_scale": self.velocity_scale,
            "torque": None if self.torque is None else self.torque.tolist(),
            "payload": self.payload,
            "torque_margin": self.torque_margin,
            "jerk": None if self.jerk is None else self.jerk.tolist(),
        }

    @classmethod
    def from_dict(cls, record: dict[str, Any]) -> TimingLimits:
        """Rebuild from :meth:`to_dict` output (without ``torque``: None; without a margin: 0)."""
        torque = record.get("torque")
        return cls(
            tuple(str(n) for n in record["joint_names"]),
            np.array(record["velocity"], dtype=float),
            np.array(record["acceleration"], dtype=float),
            float(record["velocity_scale"]),
            None if torque is None else np.array(torque, dtype=float),
            float(record.get("payload", 0.0)),
            float(record.get("torque_margin", 0.0)),
            None if record.get("jerk") is None else np.array(record["jerk"], dtype=float),
        )


def _jerk_limits(arm: Arm, names: tuple[str, ...], options: TimingOptions) -> np.ndarray:
    """j_max per coordinate: ``options.jerk``, else the arm's :data:`JERK_DEFAULTS`.

    Raises:
        MissingLimitError: the arm has no default for a joint and none is given.
    """
    if options.jerk is not None:
        return _per_joint(options.jerk, names, "jerk")
    defaults = JERK_DEFAULTS.get(str(arm.model.name), {})
    for name in names:
        if name not in defaults:
            raise MissingJerkLimitError(str(arm.model.name), name, JERK_DEFAULTS, JERK_OPTION)
    return np.array([defaults[name] for name in names])


def _torque_limits(arm: Arm, names: tuple[str, ...], options: TimingOptions) -> np.ndarray:
    """tau_max per coordinate: the model's effort limits, replaced where ``effort`` names one.

    Raises:
        InvalidOptionError: ``effort`` names no joint of the arm (the message lists them).
        MissingLimitError: a joint's effort limit is zero, missing or infinite and not given.
    """
    torque = np.array(arm.model.effortLimit, dtype=float)
    given = dict(options.effort or ())
    joints = list(arm.joint_names)
    for name, value in given.items():
        if name in names:
            torque[names.index(name)] = value
        elif name in joints:  # a joint of several coordinates: all of them
            for i, coordinate in enumerate(names):
                if coordinate == name or coordinate.startswith(f"{name}_"):
                    torque[i] = value
        else:
            raise InvalidOptionError(
                f"effort limit for unknown joint {name!r}; joints of this arm: {', '.join(joints)}"
            )
    for name, value in zip(names, torque, strict=True):
        if not (np.isfinite(value) and value > 0):
            raise MissingLimitError(name, "effort", float(value), EFFORT_OPTION)
    return torque


def _coordinate_names(arm: Arm) -> tuple[str, ...]:
    """One name per tangent coordinate (a joint with nv > 1 gets name_0, name_1, ...)."""
    names: list[str] = []
    for joint, name in zip(arm.model.joints[1:], arm.joint_names, strict=True):
        names += [name] if joint.nv == 1 else [f"{name}_{i}" for i in range(joint.nv)]
    return tuple(names)


def _per_joint(value: float | Sequence[float], names: tuple[str, ...], what: str) -> np.ndarray:
    array = np.atleast_1d(np.asarray(value, dtype=float))
    if len(array) == 1:
        return np.full(len(names), float(array[0]))
    if len(array) != len(names):
        raise DimensionError(
            f"{len(array)} {what} limits for {len(names)} joints ({', '.join(names)}); "
            "give one value or one per joint"
        )
    return array.copy()
