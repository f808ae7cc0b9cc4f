"""Tracking error of a band: how far k(L_cont(s)) strays from the X-loop x(s).

L_cont(s) interpolates the band's nodes (s_k, q_k) with ``pin.interpolate``; each segment
is evaluated on an even grid in s.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..kinematics import Arm
from ..loops import XLoop


class TrackingError(NamedTuple):
    """Tracking error of a band: largest pointwise [m], where [m of s], and integral [m^2]."""

    max_error: float
    s_at_max: float
    integral_error: float


def segment_error(
    arm: Arm, loop: XLoop, s_a: float, q_a: np.ndarray, s_b: float, q_b: np.ndarray, points: int
) -> TrackingError:
    """Max error (inside the segment), its s, and the trapezoid integral over one segment."""
    ts = np.linspace(0.0, 1.0, points + 1)
    s = s_a + ts * (s_b - s_a)
    errors = arm.tracking_errors(arm.interpolate_batch(q_a, q_b, ts), loop.point(s))
    k = int(np.argmax(errors[1:-1])) + 1
    integral = float(np.sum(0.5 * (errors[1:] + errors[:-1])) * (s_b - s_a) / points)
    return TrackingError(float(errors[k]), float(s[k]), integral)


def tracking_error(
    arm: Arm, loop: XLoop, s: np.ndarray, q: np.ndarray, points_per_segment: int = 64
) -> TrackingError:
    """Tracking error of the band with nodes (s, q), each segment at ``points_per_segment``."""
    worst, at, integral = 0.0, 0.0, 0.0
    for k in range(len(s) - 1):
        part = segment_error(arm, loop, s[k], q[k], s[k + 1], q[k + 1], points_per_segment)
        integral += part.integral_error
        if part.max_error > worst:
            worst, at = part.max_error, part.s_at_max
    return TrackingError(worst, at, integral)
