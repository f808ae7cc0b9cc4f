"""Joint position limits of a model, as one object used by Newton, the band and the sampler.

Only one-dof joints with nq = nv = 1 (revolute, prismatic) carry limits; continuous joints
(nq = 2, nv = 1) and others are unbounded here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .._values import ArrayValue

#: How close [rad or m] to a limit a joint counts as at it.
AT_LIMIT = 1e-12


@dataclass(frozen=True, eq=False)
class JointLimits(ArrayValue):
    """Position limits of the bounded joints of a model (compared and hashed by content).

    Attributes:
        lower, upper: limits of every configuration coordinate (nq,) [rad or m]; inf where
            unbounded.
        v_index, q_index: tangent and configuration index of each bounded joint.
        names: names of the bounded joints, in the order of ``v_index``.
    """

    lower: np.ndarray
    upper: np.ndarray
    v_index: np.ndarray
    q_index: np.ndarray
    names: tuple[str, ...]

    @classmethod
    def from_model(cls, model: pin.Model) -> JointLimits:
        """The limits of a Pinocchio model (``lowerPositionLimit``/``upperPositionLimit``)."""
        bounded = [
            (joint.idx_v, joint.idx_q, model.names[j])
            for j, joint in enumerate(model.joints)
            if j > 0 and joint.nq == 1 and joint.nv == 1
        ]
        return cls(
            lower=np.array(model.lowerPositionLimit, dtype=float),
            upper=np.array(model.upperPositionLimit, dtype=float),
            v_index=np.array([b[0] for b in bounded], dtype=int),
            q_index=np.array([b[1] for b in bounded], dtype=int),
            names=tuple(b[2] for b in bounded),
        )

    def clamp(self, q: np.ndarray) -> np.ndarray:
        """Q with every bounded joint clipped into its limits."""
        out = np.array(q, dtype=float)
        i = self.q_index
        out[i] = np.minimum(np.maximum(out[i], self.lower[i]), self.upper[i])
        return out

    def contains(self, q: np.ndarray, margin: float = 0.0) -> bool:
        """Whether every bounded joint lies inside its limits shrunk by ``margin``."""
        values = np.asarray(q)[self.q_index]
        i = self.q_index
        return bool(
            np.all(values >= self.lower[i] + margin) & np.all(values <= self.upper[i] - margin)
        )

    def contain(self, Q: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """(N,) :meth:`contains` of each row of stacked configurations ``Q`` (N, nq)."""
        values = np.asarray(Q)[:, self.q_index]
        i = self.q_index
        return np.all(values >= self.lower[i] + margin, axis=1) & np.all(
            values <= self.upper[i] - margin, axis=1
        )

    def outside(self, q: np.ndarray) -> list[str]:
        """``name = value outside [lower, upper]`` for every bounded joint beyond its limits."""
        values = np.asarray(q, dtype=float)[self.q_index]
        low, high = self.lower[self.q_index], self.upper[self.q_index]
        return [
            f"{name} = {v:.6g} outside [{lo:.6g}, {hi:.6g}]"
            for name, v, lo, hi in zip(self.names, values, low, high, strict=True)
            if not lo <= v <= hi
        ]

    def _at_lower_upper(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        values = np.asarray(q)[self.q_index]
        i = self.q_index
        return values <= self.lower[i] + AT_LIMIT, values >= self.upper[i] - AT_LIMIT

    def at_limit(self, q: np.ndarray) -> list[str]:
        """Names of the joints at (or beyond) a limit."""
        low, high = self._at_lower_upper(q)
        return [name for name, hit in zip(self.names, low | high, strict=True) if hit]

    def blocked(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Tangent indices of joints at a limit that the step ``dq`` pushes further out."""
        low, high = self._at_lower_upper(q)
        step = np.asarray(dq)[self.v_index]
        return self.v_index[(low & (step < 0)) | (high & (step > 0))]

    def sampling_box(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) of every bounded joint, infinite limits replaced by -pi and pi."""
        i = self.q_index
        low = np.where(np.isfinite(self.lower[i]), self.lower[i], -np.pi)
        high = np.where(np.isfinite(self.upper[i]), self.upper[i], np.pi)
        return low, high

    def bounds(self) -> list[tuple[float | None, float | None]]:
        """Per configuration coordinate (lower, upper), None where unbounded (for scipy)."""
        return scipy_bounds(self.lower, self.upper)


def scipy_bounds(lower: np.ndarray, upper: np.ndarray) -> list[tuple[float | None, float | None]]:
    """(lower, upper) pairs as scipy.optimize.minimize takes them: None where infinite."""
    return [
        (float(lo) if np.isfinite(lo) else None, float(hi) if np.isfinite(hi) else None)
        for lo, hi in zip(lower, upper, strict=True)
    ]
