"""Task maps k(q): what of the tip frame's placement a loop prescribes.

A task map turns the tip placement (p, R) into a *target vector* and compares two of them:

* :class:`PositionMap` with axes (0, 1) (``xy``) or (0, 1, 2) (``xyz``): k(q) = p[axes] [m];
  the residual is p* - p and the Jacobian the matching rows of the
  ``LOCAL_WORLD_ALIGNED`` frame Jacobian [m/rad].
* :class:`PoseMap`: the target is the 12-vector (p [m], R row by row); the residual is
  (p* - p, w log3(R* R^T)) and the Jacobian the 6 x nv frame Jacobian with its angular rows
  scaled by w = ``orientation_weight`` [m/rad], the metres one radian of orientation error
  counts for (0.1 m/rad by default: a 1 mm tolerance allows 0.01 rad = 0.57 deg).

In both cases a Newton step dq = J# e moves k(q) towards the target.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from enum import Enum

import numpy as np
import pinocchio as pin

from .._enums import parse_choice
from ..errors import InvalidOptionError, UnknownTaskMapError

#: Default orientation weight of the pose task map [m/rad].
ORIENTATION_WEIGHT = 0.1


class TaskMapKind(str, Enum):
    """The task maps rik_pin knows, by their names in files and on the command line."""

    POSE = "pose"
    XY = "xy"
    XYZ = "xyz"


class TaskMap(ABC):
    """Base of every task map: target of a placement, residual, Jacobian rows."""

    @property
    @abstractmethod
    def kind(self) -> TaskMapKind:
        """Which task map this is."""

    @property
    @abstractmethod
    def m(self) -> int:
        """Task-space dimension (rows of the Jacobian)."""

    @property
    @abstractmethod
    def target_size(self) -> int:
        """Size of a target vector (m, except 12 for a pose)."""

    @property
    def needs_rotation(self) -> bool:
        """Whether targets depend on the tip's rotation."""
        return False

    @property
    def orientation_weight(self) -> float:
        """W [m/rad] (only the pose map uses it)."""
        return ORIENTATION_WEIGHT

    @abstractmethod
    def targets(self, translations: np.ndarray, rotations: np.ndarray | None) -> np.ndarray:
        """Target vectors of stacked placements: translations (N, 3), rotations (N, 3, 3)."""

    @abstractmethod
    def residuals(
        self, translations: np.ndarray, rotations: np.ndarray | None, targets: np.ndarray
    ) -> np.ndarray:
        """Residuals e = target - k (N, m) [m] of stacked placements against targets."""

    @abstractmethod
    def jacobian(self, frame_jacobian: np.ndarray) -> np.ndarray:
        """Task Jacobians (..., m, nv) from ``LOCAL_WORLD_ALIGNED`` frame ones (..., 6, nv)."""

    def target(self, placement: pin.SE3) -> np.ndarray:
        """Target vector of one placement."""
        return self.targets(placement.translation[None], placement.rotation[None])[0]

    def residual(self, placement: pin.SE3, target: np.ndarray) -> np.ndarray:
        """Residual e = target - k (m,) [m] of one placement."""
        return self.residuals(
            placement.translation[None], placement.rotation[None], np.asarray(target)[None]
        )[0]


@dataclass(frozen=True)
class PositionMap(TaskMap):
    """k(q) = the tip position's coordinates ``axes`` [m]: (0, 1) is ``xy``, (0, 1, 2) ``xyz``."""

    axes: tuple[int, ...] = (0, 1, 2)

    def __post_init__(self) -> None:
        if tuple(self.axes) not in ((0, 1), (0, 1, 2)):
            raise UnknownTaskMapError(f"position axes {self.axes}", ["(0, 1)", "(0, 1, 2)"])
        object.__setattr__(self, "axes", tuple(int(a) for a in self.axes))

    @property
    def kind(self) -> TaskMapKind:
        """``xy`` or ``xyz``."""
        return TaskMapKind.XY if len(self.axes) == 2 else TaskMapKind.XYZ

    @property
    def m(self) -> int:
        """Number of axes."""
        return len(self.axes)

    @property
    def target_size(self) -> int:
        """Number of axes."""
        return len(self.axes)

    def targets(self, translations: np.ndarray, rotations: np.ndarray | None) -> np.ndarray:
        """p[axes] of each placement, (N, m) [m]."""
        return translations[:, : self.m].copy()

    def residuals(
        self, translations: np.ndarray, rotations: np.ndarray | None, targets: np.ndarray
    ) -> np.ndarray:
        """p* - p[axes], (N, m) [m]."""
        return targets - translations[:, : self.m]

    def jacobian(self, frame_jacobian: np.ndarray) -> np.ndarray:
        """The linear rows ``axes`` of the frame Jacobian [m/rad]."""
        return frame_jacobian[..., : self.m, :]


@dataclass(frozen=True)
class PoseMap(TaskMap):
    """k(q) = the tip placement; orientation error weighted by ``orientation_weight`` [m/rad]."""

    orientation_weight: float = ORIENTATION_WEIGHT

    def __post_init__(self) -> None:
        w = float(self.orientation_weight)
        if not (np.isfinite(w) and w > 0):
            raise InvalidOptionError(
                f"orientation_weight must be a positive number of metres per radian, got {w}"
            )
        object.__setattr__(self, "orientation_weight", w)

    @property
    def kind(self) -> TaskMapKind:
        """``pose``."""
        return TaskMapKind.POSE

    @property
    def m(self) -> int:
        """6: position and rotation."""
        return 6

    @property
    def target_size(self) -> int:
        """12: position, then the rotation matrix row by row."""
        return 12

    @property
    def needs_rotation(self) -> bool:
        """True."""
        return True

    def targets(self, translations: np.ndarray, rotations: np.ndarray | None) -> np.ndarray:
        """(p, R row by row) of each placement, (N, 12)."""
        assert rotations is not None
        return np.hstack([translations, rotations.reshape(len(rotations), 9)])

    def residuals(
        self, translations: np.ndarray, rotations: np.ndarray | None, targets: np.ndarray
    ) -> np.ndarray:
        """(p* - p, w log3(R* R^T)), (N, 6) [m]."""
        assert rotations is not None
        wanted = targets[:, 3:].reshape(-1, 3, 3)
        relative = wanted @ np.transpose(rotations, (0, 2, 1))
        logs = np.array([pin.log3(r) for r in relative]).reshape(len(relative), 3)
        return np.hstack([targets[:, :3] - translations, self.orientation_weight * logs])

    def jacobian(self, frame_jacobian: np.ndarray) -> np.ndarray:
        """The frame Jacobian with its angular rows times w."""
        out = np.array(frame_jacobian, dtype=float)
        out[..., 3:, :] *= self.orientation_weight
        return out


def task_map(
    kind: TaskMap | TaskMapKind | str, orientation_weight: float = ORIENTATION_WEIGHT
) -> TaskMap:
    """The task map of ``kind`` (a :class:`TaskMap` is returned as it is).

    Raises:
        UnknownTaskMapError: ``kind`` is not one of :class:`TaskMapKind` (lists them).
    """
    if isinstance(kind, TaskMap):
        return kind
    parsed = parse_choice(TaskMapKind, kind, error=UnknownTaskMapError)
    if parsed is TaskMapKind.POSE:
        return PoseMap(orientation_weight)
    return PositionMap((0, 1) if parsed is TaskMapKind.XY else (0, 1, 2))


def pose_target(placement: pin.SE3) -> np.ndarray:
    """The 12-vector target of a placement: translation [m], then rotation row by row."""
    return np.concatenate([placement.translation, placement.rotation.ravel()])
