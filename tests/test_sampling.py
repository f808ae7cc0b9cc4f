import numpy as np
import pytest

from rik_pin import (
    PAPER_TABLE1,
    RikError,
    UnreachableTargetError,
    pendulum_grid,
    sample_entry_configurations,
)


@pytest.mark.parametrize(
    "name, x0", [("pend3", [2.0, 0.1]), ("pend5", [3.5, 0.1]), ("arm22", [1.0, 0.0, 0.5])]
)
def test_samples_lie_on_the_self_motion_manifold(name, x0, request):
    arm = request.getfixturevalue(name)
    entries = sample_entry_configurations(arm, x0, 40, np.random.default_rng(3))
    Q = entries.configurations
    assert len(Q) == 40
    np.testing.assert_allclose(arm.fk_batch(Q), np.tile(x0, (40, 1)), atol=1e-10)
    assert np.all(Q >= arm.lower) and np.all(Q <= arm.upper)
    distances = [arm.distance(a, b) for i, a in enumerate(Q) for b in Q[i + 1 :]]
    assert min(distances) >= 1e-3


def test_same_seed_same_samples(pend5):
    a = sample_entry_configurations(pend5, [3.5, 0.1], 25, np.random.default_rng(7)).configurations
    b = sample_entry_configurations(pend5, [3.5, 0.1], 25, np.random.default_rng(7)).configurations
    c = sample_entry_configurations(pend5, [3.5, 0.1], 25, np.random.default_rng(8)).configurations
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


def test_unreachable_start_is_an_error(pend3):
    with pytest.raises(UnreachableTargetError, match=r"x\(0\) = \[3.5, 0.0\]"):
        sample_entry_configurations(pend3, [3.5, 0.0], 5, np.random.default_rng(0))
    with pytest.raises(UnreachableTargetError, match="reach 3"):
        pendulum_grid(pend3, [3.5, 0.0])


def test_pendulum_grid_is_on_the_manifold_with_both_branches(pend5):
    Q = pendulum_grid(pend5, [3.5, 0.1])
    np.testing.assert_allclose(pend5.fk_batch(Q), np.tile([3.5, 0.1], (len(Q), 1)), atol=1e-10)
    assert np.all(np.abs(Q) <= np.pi)
    assert np.any(Q[:, -1] > 0) and np.any(Q[:, -1] < 0)


@pytest.mark.parametrize("R", sorted(PAPER_TABLE1))
def test_pend5_grid_counts_are_close_to_table1(pend5, R):
    count = len(pendulum_grid(pend5, [R, 0.1], 22.5))
    paper = PAPER_TABLE1[R][0]
    assert abs(count - paper) / paper < 0.1


def test_pendulum_grid_refuses_other_arms(arm22):
    with pytest.raises(RikError, match="planar pendulum"):
        pendulum_grid(arm22, [1.0, 0.0, 0.5])
