"""Pose loops: a 3-D position loop with an orientation, fixed or following keyframes."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
import pinocchio as pin

from ..errors import InvalidLoopError
from .base import LoopKind, XLoop, as_s, as_tuple, number_text, point_text


@dataclass(frozen=True)
class PoseLoop(XLoop):
    """A position loop with an orientation: fixed, or following closed keyframes.

    Points are 12-vectors (position [m], rotation row by row), the targets of the ``pose``
    task map. The arc length s is the position loop's. Between keyframes (s_k, R_k) the
    orientation turns along the geodesic R(s) = R_k exp(t log(R_k^T R_k+1)); after the last
    keyframe it returns to the first at s_max. Tangents are (dp/ds, w omega) with omega the
    world angular rate [rad/m] and w = ``orientation_weight`` [m/rad], which must equal the
    arm's so that tangents live in the task Jacobian's units.
    """

    position: XLoop
    keyframe_s: tuple[float, ...] = (0.0,)
    keyframe_rotations: tuple[tuple[float, ...], ...] = ((1, 0, 0, 0, 1, 0, 0, 0, 1),)
    orientation_weight: float = 0.1

    def __post_init__(self) -> None:
        if self.position.dim != 3:
            raise InvalidLoopError(
                f"a pose loop needs a 3-D position loop, got {self.position.dim}-D"
            )
        s = np.asarray(self.keyframe_s, dtype=float)
        if len(s) != len(self.keyframe_rotations) or len(s) == 0 or s[0] != 0.0:
            raise InvalidLoopError("pose keyframes need one rotation per s, the first at s = 0")
        if np.any(np.diff(s) <= 0) or s[-1] >= self.position.s_max:
            raise InvalidLoopError("pose keyframe s must increase strictly and stay below s_max")
        rotations = np.array(self.keyframe_rotations, dtype=float).reshape(-1, 3, 3)
        for R in rotations:
            if np.abs(R @ R.T - np.eye(3)).max() > 1e-9 or np.linalg.det(R) < 0:
                raise InvalidLoopError("pose keyframe rotations must be rotation matrices")
        object.__setattr__(self, "keyframe_s", as_tuple(s))
        object.__setattr__(self, "keyframe_rotations", tuple(as_tuple(r) for r in rotations))
        object.__setattr__(self, "orientation_weight", float(self.orientation_weight))

    @property
    def kind(self) -> LoopKind:
        """The position loop's shape."""
        return self.position.kind

    @property
    def record_kind(self) -> str:
        """``pose-<shape>``."""
        return f"pose-{self.position.kind.value}"

    @cached_property
    def _keys(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        rotations = np.array(self.keyframe_rotations).reshape(-1, 3, 3)
        closed_s = np.append(np.array(self.keyframe_s), self.position.s_max)
        closed_r = np.concatenate([rotations, rotations[:1]])
        logs = np.array([pin.log3(closed_r[k].T @ closed_r[k + 1]) for k in range(len(rotations))])
        return closed_s, closed_r, logs.reshape(len(rotations), 3)

    @property
    def s_max(self) -> float:
        """The position loop's arc length [m]."""
        return self.position.s_max

    @property
    def fixed_orientation(self) -> bool:
        """Whether the orientation never changes."""
        return len(self.keyframe_s) == 1

    def _segment(self, s: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        keys_s, _, logs = self._keys
        s = as_s(s, self.s_max)
        k = np.clip(np.searchsorted(keys_s, s, side="right") - 1, 0, len(logs) - 1)
        return s, k, (s - keys_s[k]) / (keys_s[k + 1] - keys_s[k])

    def rotation(self, s: np.ndarray | float) -> np.ndarray:
        """Orientations R(s), shape (len(s), 3, 3)."""
        _, rotations, logs = self._keys
        s, k, t = self._segment(s)
        out = np.array(
            [rotations[ki] @ pin.exp3(ti * logs[ki]) for ki, ti in zip(k, t, strict=True)]
        )
        out[s >= self.s_max] = rotations[0]
        return out

    def point(self, s: np.ndarray | float) -> np.ndarray:
        """Targets (len(s), 12): position, then rotation row by row; x(s_max) = x(0) exactly."""
        positions = self.position.point(s)
        return np.hstack([positions, self.rotation(s).reshape(len(positions), 9)])

    def tangent(self, s: np.ndarray | float) -> np.ndarray:
        """(dp/ds, w omega) for each s, shape (len(s), 6)."""
        keys_s, _, logs = self._keys
        s_arr, k, _ = self._segment(s)
        rotations = self.rotation(s_arr)
        rates = np.array(
            [
                R @ logs[ki] / (keys_s[ki + 1] - keys_s[ki])
                for R, ki in zip(rotations, k, strict=True)
            ]
        )
        return np.hstack([self.position.tangent(s_arr), self.orientation_weight * rates])

    @property
    def directions(self) -> np.ndarray:
        """Position run directions padded with zero rotation (fixed orientation only)."""
        if not self.fixed_orientation or not len(self.position.directions):
            return np.zeros((0, 6))
        runs = self.position.directions
        return np.hstack([runs, np.zeros((len(runs), 3))])

    @property
    def weights(self) -> np.ndarray:
        """The position loop's weights (if the orientation is fixed)."""
        return self.position.weights if len(self.directions) else np.zeros(0)

    @cached_property
    def farthest_s(self) -> float:
        """The position loop's farthest point from x(0)."""
        return self.position.farthest_s

    def outline(self) -> str:
        """The position loop, then the orientation as roll, pitch, yaw [deg].

        ``...; orientation held at rpy (180, 0, 90) [deg]``, or the keyframes it turns
        through.
        """
        rpy = [point_text(np.degrees(pin.rpy.matrixToRpy(R)))
               for R in np.array(self.keyframe_rotations).reshape(-1, 3, 3)]  # fmt: skip
        if self.fixed_orientation:
            turn = f"orientation held at rpy {rpy[0]} [deg]"
        else:
            stops = ", ".join(
                f"{r} at s = {number_text(s)} m"
                for r, s in zip(rpy[1:], self.keyframe_s[1:], strict=True)
            )
            turn = f"orientation from rpy {rpy[0]} through {stops} and back [deg]"
        return f"{self.position.outline()}; {turn}"

    def parameters(self) -> dict[str, Any]:
        """The position loop's kind and parameters, and the orientation keyframes."""
        return {
            "position_kind": self.position.record_kind,
            "position": self.position.parameters(),
            "keyframe_s": list(self.keyframe_s),
            "keyframe_rotations": [list(r) for r in self.keyframe_rotations],
            "orientation_weight": self.orientation_weight,
        }


def pose_loop(
    position: XLoop,
    rotation: np.ndarray,
    orientation_weight: float,
    keyframes: Sequence[tuple[float, np.ndarray]] = (),
) -> PoseLoop:
    """A pose loop: ``position`` with the fixed ``rotation``, or with orientation keyframes.

    Args:
        position: 3-D position loop.
        rotation: orientation at s = 0 (3 x 3).
        orientation_weight: the arm's w [m/rad].
        keyframes: further (s [m], rotation) pairs after s = 0; the orientation returns to
            ``rotation`` at s_max.
    """
    s = (0.0, *(float(k[0]) for k in keyframes))
    rotations = (as_tuple(rotation), *(as_tuple(k[1]) for k in keyframes))
    return PoseLoop(position, s, rotations, float(orientation_weight))
