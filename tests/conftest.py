"""Shared fixtures: the paper's arms, example-robot-data arms, a seeded generator, and
closed-form forward kinematics (the oracles of the kinematics tests)."""

from pathlib import Path

import numpy as np
import pytest

from rik_pin import Arm, load_robot
from rik_pin.kinematics import bundled_urdf

ROOT = Path(__file__).resolve().parent.parent
#: Folder of the bundled URDFs inside the package (``rik_pin/data/urdf``).
URDF = bundled_urdf("pend3").parent


@pytest.fixture(scope="session")
def pend3() -> Arm:
    return load_robot("pend3")


@pytest.fixture(scope="session")
def pend5() -> Arm:
    return load_robot("pend5")


@pytest.fixture(scope="session")
def arm22() -> Arm:
    return load_robot("arm22")


@pytest.fixture(scope="session")
def ur5() -> Arm:
    """UR5 from example-robot-data, xyz task map (n = 6, m = 3)."""
    return load_robot("ur5", task_map="xyz")


@pytest.fixture(scope="session")
def panda() -> Arm:
    """Panda, pose task map, fingers locked (n = 7, m = 6)."""
    return load_robot("panda", task_map="pose")


@pytest.fixture(scope="session")
def kinova() -> Arm:
    """Kinova Jaco (j2s6s200), xyz task map; continuous joints make nq = 9 != nv = 6."""
    return load_robot("kinova", task_map="xyz")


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


def schema_1_record(result) -> dict:
    """A job result's candidates in the JSON layout rik_pin wrote before the ``.npz`` (schema
    1), key by key as the old writer put them; no cycle times and no ``timing`` record."""
    from rik_pin.loops import loop_to_record

    return {
        "schema_version": 1,
        "robot": result.robot,
        "loop": loop_to_record(result.loop),
        "options": result.job.band.to_dict(),
        "seed": 1,
        "candidates": [c.to_dict() for c in result.candidates],
        "shortest": result.shortest,
        "longest": result.longest,
    }
