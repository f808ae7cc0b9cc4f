from pathlib import Path

import numpy as np
import pytest

from rik_pin import Arm

ROOT = Path(__file__).resolve().parent.parent
URDF = ROOT / "urdf"


@pytest.fixture(scope="session")
def pend3() -> Arm:
    return Arm.from_urdf(URDF / "pend3.urdf", task="xy")


@pytest.fixture(scope="session")
def pend5() -> Arm:
    return Arm.from_urdf(URDF / "pend5.urdf", task="xy")


@pytest.fixture(scope="session")
def arm22() -> Arm:
    return Arm.from_urdf(URDF / "arm22.urdf", task="xyz")


@pytest.fixture()
def rng() -> np.random.Generator:
    return np.random.default_rng(20261212)


def pendulum_fk(q: np.ndarray, lengths=None) -> np.ndarray:
    """Eq. (19): x = sum a_i cos(q_1 + ... + q_i), y = sum a_i sin(...)."""
    lengths = np.ones(len(q)) if lengths is None else np.asarray(lengths)
    angles = np.cumsum(q)
    return np.array([lengths @ np.cos(angles), lengths @ np.sin(angles)])


def arm22_fk(q: np.ndarray) -> np.ndarray:
    """Eq. (23) with unit links."""
    q1, q2, q3, q4 = q
    r = np.cos(q3) + np.cos(q3 + q4)
    return np.array(
        [
            np.cos(q1) + np.cos(q1 + q2) - r * np.sin(q1 + q2),
            np.sin(q1) + np.sin(q1 + q2) + r * np.cos(q1 + q2),
            np.sin(q3) + np.sin(q3 + q4),
        ]
    )
