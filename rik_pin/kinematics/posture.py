"""The start posture of an arm: a known arm's ready posture, else a well-conditioned one."""

from __future__ import annotations

import numpy as np

from .arm import Arm
from .registry import ROBOT_DEFAULTS, robot_name


def start_posture(arm: Arm, name: str | None = None, samples: int = 256) -> np.ndarray:
    """A start configuration with room to move.

    A known arm's ready posture (clamped into the limits); for any other arm, among
    ``samples`` configurations drawn inside the limits (seed 0, so the choice is
    reproducible) the one whose task Jacobian has the largest smallest singular value d_min
    [m/rad]: the posture that moves the tool most easily along its weakest task direction.
    ``name`` defaults to the robot name of an arm loaded by :func:`~.loading.load_robot`.
    """
    defaults = ROBOT_DEFAULTS.get(name or robot_name(arm) or "")
    if defaults is not None and len(defaults.start) == arm.nv:
        return arm.limits.clamp(arm.configuration_from_angles(np.array(defaults.start)))
    rng = np.random.default_rng(0)
    candidates = np.array([arm.random_configuration(rng) for _ in range(samples)])
    d_min = np.linalg.svd(arm.jacobian_batch(candidates), compute_uv=False)[:, -1]
    return np.asarray(candidates[int(np.argmax(d_min))])
