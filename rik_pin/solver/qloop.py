"""The solved Q-loop, why the band stopped, and its JSON record."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from enum import Enum
from typing import Any

import numpy as np

from .._io import from_json_array, from_json_float, to_json_value
from .._values import ArrayValue
from ..loops import XLoop


class StopReason(str, Enum):
    """Why the band stopped (or, for ``COLLISION``, why a converged loop was set aside).

    ``COLLISION`` is never returned by the band itself: the collision check
    (:func:`rik_pin.collision.mark_collision`) gives it to a loop, or to an entry its
    pre-check rejects, that brings two bodies within the collision margin.
    """

    COLLISION = "collision"
    CONVERGED = "converged"
    JOINT_LIMITS = "joint_limits"
    NEWTON_FAILED = "newton_failed"
    NODE_CAP = "node_cap"
    REJECTED = "rejected"
    STALLED = "stalled"


@dataclass(frozen=True, eq=False)
class QLoop(ArrayValue):
    """A solved (or abandoned) Q-loop.

    Attributes:
        s: node parameters s_k [m], increasing from 0 to s_max.
        q: node configurations (K, nq); q[0] = q[-1] = q0.
        x: the X-loop at the nodes (K, target size) [m].
        length_rad: L = sum ||difference(q_k, q_k+1)|| [rad] (NaN unless solved).
        max_error: largest pointwise tracking error of the band [m]: under
            ``Tracking.BOUND`` (the default) the certified upper bound over every s, under
            ``Tracking.GRID`` the largest error on the grid.
        integral_error: integral of the tracking error over s [m^2] (the trapezoid rule
            over the samples of the tracking check).
        newton_iterations: Newton iterations of every band step together.
        band_steps: band steps (Newton runs) taken.
        status: why the band stopped.
        message: a sentence on it.
        q_m: the first band step's configuration (NaN if none was taken).
        recovered_steps: band steps whose Newton run failed from L_cont(s*) and that
            continuation (``BandOptions.continuation``) brought to x(s*) instead.
    """

    s: np.ndarray
    q: np.ndarray
    x: np.ndarray
    length_rad: float
    max_error: float
    integral_error: float
    newton_iterations: int
    band_steps: int
    status: StopReason
    message: str
    q_m: np.ndarray
    recovered_steps: int = 0

    @property
    def length_deg(self) -> float:
        """L in degrees."""
        return float(np.degrees(self.length_rad))

    @property
    def node_count(self) -> int:
        """Number of nodes K."""
        return len(self.s)

    @property
    def converged(self) -> bool:
        """Whether the loop tracks the X-loop within tolerance."""
        return self.status is StopReason.CONVERGED

    @property
    def q0(self) -> np.ndarray:
        """Entry configuration."""
        return self.q[0]

    @classmethod
    def rejected(cls, loop: XLoop, q0: np.ndarray, reason: str) -> QLoop:
        """A loop that was never solved because its entry was rejected (reason given)."""
        q0 = np.asarray(q0, dtype=float).ravel()
        s = np.array([0.0, loop.s_max])
        nan = float("nan")
        return cls(
            s, np.array([q0, q0]), loop.point(s), nan, nan, nan, 0, 0,
            StopReason.REJECTED, reason, np.full(len(q0), np.nan),
        )  # fmt: skip

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record (NaN becomes null)."""
        record = {
            "q0": self.q0,
            "status": self.status.value,
            "message": self.message,
            "length_rad": self.length_rad,
            "length_deg": self.length_deg,
            "max_error": self.max_error,
            "integral_error": self.integral_error,
            "newton_iterations": self.newton_iterations,
            "band_steps": self.band_steps,
            "recovered_steps": self.recovered_steps,
            "node_count": self.node_count,
            "q_m": self.q_m,
            "nodes": {"s": self.s, "q": self.q, "x": self.x},
        }
        return dict(to_json_value(record))

    @classmethod
    def from_dict(cls, record: Mapping[str, Any]) -> QLoop:
        """Rebuild a QLoop from :meth:`to_dict` output (a results file entry)."""
        nodes = record["nodes"]
        return cls(
            s=from_json_array(nodes["s"]),
            q=from_json_array(nodes["q"]),
            x=from_json_array(nodes["x"]),
            length_rad=from_json_float(record["length_rad"]),
            max_error=from_json_float(record["max_error"]),
            integral_error=from_json_float(record["integral_error"]),
            newton_iterations=int(record.get("newton_iterations", 0)),
            band_steps=int(record.get("band_steps", 0)),
            status=StopReason(record["status"]),
            message=str(record.get("message", "")),
            q_m=from_json_array(record["q_m"]),
            recovered_steps=int(record.get("recovered_steps", 0)),
        )
