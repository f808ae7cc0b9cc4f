"""Fixtures of the collision tests: the panda (xyz, fingers locked), its collision model,
a ready posture, a folded posture whose elbow presses the wrist into the base, and loops."""

import numpy as np
import pytest

from rik_pin import Arm, QLoop, StopReason, load_robot, solve, start_posture, tool_loop
from rik_pin.collision import CollisionModel, collision_model


@pytest.fixture(scope="session")
def panda_xyz() -> Arm:
    return load_robot("panda")


@pytest.fixture(scope="session")
def panda_collisions(panda_xyz) -> CollisionModel:
    return collision_model(panda_xyz)


@pytest.fixture(scope="session")
def ready(panda_xyz) -> np.ndarray:
    return start_posture(panda_xyz)


@pytest.fixture(scope="session")
def folded(ready) -> np.ndarray:
    """Shoulder forward, elbow folded to its limit: link 6 is driven into links 0 and 1."""
    q = ready.copy()
    q[1], q[3], q[5] = 1.0, -3.0, 0.0
    return q


@pytest.fixture(scope="session")
def square_loop(panda_xyz, ready) -> QLoop:
    """The 10 cm square in the tool plane at the ready posture, solved from it."""
    loop = tool_loop(panda_xyz, "rectangle", ready, width=0.1, height=0.1)
    result = solve(panda_xyz, loop, ready)
    assert result.converged
    return result


def _path_loop(configurations, s_max: float = 1.0) -> QLoop:
    """A QLoop through the given configurations (closed by hand), s spread evenly [m]."""
    q = np.asarray(configurations, dtype=float)
    s = np.linspace(0.0, s_max, len(q))
    nan = float("nan")
    return QLoop(
        s, q, np.zeros((len(q), 3)), 1.0, 0.0, 0.0, 0, 0, StopReason.CONVERGED, "", q[1] * nan
    )


@pytest.fixture(scope="session")
def path_loop():
    """``path_loop(configurations, s_max=1.0)``: a converged QLoop through them."""
    return _path_loop
