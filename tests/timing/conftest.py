"""Solved loops shared by the timing tests: pend5's main job, a ur5 square, a panda pose
square and a kinova square (continuous joints)."""

from typing import NamedTuple

import numpy as np
import pytest

import rik_pin as rk


class Case(NamedTuple):
    arm: rk.Arm
    loop: rk.XLoop
    qloop: rk.QLoop


def tool_square(arm: rk.Arm) -> Case:
    ready = rk.start_posture(arm)
    loop = rk.tool_loop(arm, "rectangle", ready, width=0.1, height=0.1)
    qloop = rk.solve(arm, loop, ready)
    assert qloop.converged
    return Case(arm, loop, qloop)


@pytest.fixture(scope="session")
def pend5_case(pend5) -> Case:
    loop = rk.line(start=[3.5, 0.1], delta=[0.0, 1.0])
    entries = rk.sample_entry_configurations(pend5, loop.start, 4, np.random.default_rng(0))
    qloop = rk.solve(pend5, loop, entries.configurations[0])
    assert qloop.converged
    return Case(pend5, loop, qloop)


@pytest.fixture(scope="session")
def pend5_candidates(pend5) -> tuple[rk.XLoop, tuple[rk.QLoop, ...]]:
    loop = rk.line(start=[3.5, 0.1], delta=[0.0, 1.0])
    entries = rk.sample_entry_configurations(pend5, loop.start, 6, np.random.default_rng(1))
    return loop, tuple(rk.solve_all(pend5, loop, entries.configurations))


@pytest.fixture(scope="session")
def ur5_case(ur5) -> Case:
    return tool_square(ur5)


@pytest.fixture(scope="session")
def panda_case(panda) -> Case:
    return tool_square(panda)


@pytest.fixture(scope="session")
def kinova_case(kinova) -> Case:
    return tool_square(kinova)
