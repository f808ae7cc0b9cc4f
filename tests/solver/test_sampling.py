"""Entry configurations: random samples on the self-motion manifold, and the pendulum grid."""

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from rik_pin import load_robot
from rik_pin.errors import InvalidOptionError, RikError, UnreachableTargetError
from rik_pin.solver import SamplingOptions, pendulum_grid, sample_entry_configurations
from rik_pin.solver.native import newton_batch
from rik_pin.solver.sampling import project


def pin_positions(arm, Q):
    data = arm.model.createData()
    out = []
    for q in Q:
        pin.framesForwardKinematics(arm.model, data, q)
        out.append(data.oMf[arm.frame_id].translation[: arm.m].copy())
    return np.array(out)


def inside_model_limits(arm, Q):
    """Every one-dof joint inside the model's own position limits."""
    model = arm.model
    bounded = [j.idx_q for j in model.joints[1:] if j.nq == 1 and j.nv == 1]
    lower, upper = model.lowerPositionLimit[bounded], model.upperPositionLimit[bounded]
    return bool(np.all(Q[:, bounded] >= lower) and np.all(Q[:, bounded] <= upper))


@pytest.mark.parametrize(
    "name, x0, count",
    [
        ("pend3", [2.0, 0.1], 40),
        ("pend5", [3.5, 0.1], 40),
        ("arm22", [1.0, 0.0, 0.5], 40),
        ("kinova", None, 10),
    ],
)
def test_samples_lie_on_the_self_motion_manifold(name, x0, count, request):
    arm = request.getfixturevalue(name)
    if x0 is None:  # a point the arm reaches: its tip at a random configuration
        x0 = pin_positions(arm, [arm.random_configuration(np.random.default_rng(0))])[0]
    entries = sample_entry_configurations(arm, x0, count, np.random.default_rng(3))
    Q = entries.configurations
    assert Q.shape == (count, arm.nq)
    assert np.linalg.norm(pin_positions(arm, Q) - x0, axis=1).max() < 1e-9
    assert inside_model_limits(arm, Q)
    distances = [
        np.linalg.norm(pin.difference(arm.model, a, b)) for i, a in enumerate(Q) for b in Q[i + 1 :]
    ]
    assert min(distances) >= SamplingOptions().min_distance
    assert entries.attempts == count + entries.failed + entries.duplicates


def test_same_seed_same_samples(pend5):
    def draw(seed):
        return sample_entry_configurations(
            pend5, [3.5, 0.1], 25, np.random.default_rng(seed)
        ).configurations

    a, b, c = draw(7), draw(7), draw(8)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    first = sample_entry_configurations(pend5, [3.5, 0.1], 25, np.random.default_rng(7))
    assert first == sample_entry_configurations(pend5, [3.5, 0.1], 25, np.random.default_rng(7))


def test_the_batch_size_does_not_change_the_samples(pend5, monkeypatch):
    """Starts are projected in batches but taken in the order drawn, as one at a time."""
    import rik_pin.solver.sampling as sampling

    def draw():
        return sample_entry_configurations(pend5, [3.5, 0.1], 30, np.random.default_rng(5))

    whole = draw()  # one batch of 30 starts, then smaller ones for what failed
    monkeypatch.setattr(sampling, "BATCH", 1)
    one_by_one = draw()
    assert whole == one_by_one and whole.failed + whole.duplicates > 0


def test_sampling_without_limits_may_leave_them(pend5):
    # a tight min_distance and no limit check still give points on the manifold
    options = SamplingOptions(within_limits=False, min_distance=1e-6)
    Q = sample_entry_configurations(pend5, [3.5, 0.1], 10, np.random.default_rng(1), options)
    assert np.linalg.norm(pin_positions(pend5, Q.configurations) - [3.5, 0.1], axis=1).max() < 1e-9


def test_unreachable_or_bad_requests_are_errors(pend3):
    with pytest.raises(UnreachableTargetError, match=r"x\(0\) = \[3.5, 0.0\]"):
        sample_entry_configurations(pend3, [3.5, 0.0], 5, np.random.default_rng(0))
    with pytest.raises(UnreachableTargetError, match="not a finite target"):
        sample_entry_configurations(pend3, [1.0, 0.0, 0.0], 5, np.random.default_rng(0))
    with pytest.raises(UnreachableTargetError, match="not a finite target"):
        sample_entry_configurations(pend3, [np.nan, 0.0], 5, np.random.default_rng(0))
    with pytest.raises(InvalidOptionError, match=">= 1"):
        sample_entry_configurations(pend3, [2.0, 0.1], 0, np.random.default_rng(0))
    with pytest.raises(UnreachableTargetError, match="reach 3"):
        pendulum_grid(pend3, [3.5, 0.0])


@pytest.mark.parametrize("name", ["pend5", "ur5", "kinova"])
def test_giving_up_on_stalled_starts_keeps_the_uninterrupted_result(name, request):
    """A start the windows keep ends bit for bit where 60 uninterrupted iterations end; the
    ones given up are few and all had stopped making progress."""
    arm = request.getfixturevalue(name)
    rng = np.random.default_rng(4)
    x0 = arm.fk(arm.random_configuration(rng))
    starts = arm.random_configurations(rng, 3000)
    options = SamplingOptions()
    full, full_ok, _ = newton_batch(arm, starts, x0, options.newton)
    q, ok = project(arm, starts, x0, options)
    assert not np.any(ok & ~full_ok)  # never a convergence the full run does not have
    assert np.array_equal(q[ok], full[ok])
    assert np.count_nonzero(full_ok & ~ok) <= 0.02 * np.count_nonzero(full_ok)
    lost = np.flatnonzero(full_ok & ~ok)
    if len(lost):  # each one given up was slower than 20 iterations
        short = newton_batch(arm, starts[lost], x0, replace(options.newton, max_iterations=20))
        assert not np.any(short[1])
    off, off_ok = project(arm, starts, x0, SamplingOptions(stall_window=0))
    assert np.array_equal(off_ok, full_ok) and np.array_equal(off, full)


@pytest.mark.parametrize(
    "field, value", [("stall_window", -1), ("stall_ratio", 0.0), ("stall_ratio", 1.5)]
)
def test_bad_stall_options_are_errors(field, value):
    with pytest.raises(InvalidOptionError, match=field):
        SamplingOptions(**{field: value})


def test_pendulum_grid_counts_618_entries_for_pend5(pend5):
    # the paper's Table 1 has about 600 for R = 3.5 at a 22.5 degree grid
    Q = pendulum_grid(pend5, [3.5, 0.1], 22.5)
    assert len(Q) == 618


def test_pendulum_grid_is_on_the_manifold_with_both_branches(pend5):
    Q = pendulum_grid(pend5, [3.5, 0.1], 45.0)
    assert np.linalg.norm(pin_positions(pend5, Q) - [3.5, 0.1], axis=1).max() < 1e-10
    assert np.all(np.abs(Q) <= np.pi)
    assert np.any(Q[:, -1] > 0) and np.any(Q[:, -1] < 0)
    # the head joints run over the grid: multiples of 45 degrees
    head = np.degrees(Q[:, :3])
    np.testing.assert_allclose(head / 45.0, np.round(head / 45.0), atol=1e-6)
    assert len({tuple(q) for q in np.round(Q, 9)}) == len(Q)  # no duplicates


@pytest.mark.parametrize("step", [0.0, -5.0, float("nan"), 400.0])
def test_pendulum_grid_refuses_bad_steps(pend5, step):
    with pytest.raises(InvalidOptionError, match="grid step"):
        pendulum_grid(pend5, [3.5, 0.1], step)


def test_pendulum_grid_refuses_other_arms(arm22):
    with pytest.raises(RikError, match="planar pendulum"):
        pendulum_grid(arm22, [1.0, 0.0, 0.5])


@pytest.mark.parametrize("sizes", [[1500], [1, 7, 300, 2, 1190], [64] * 24])
def test_the_distinct_set_agrees_with_a_pairwise_scan(sizes):
    # testing a batch at once (tree of the kept ones, pairs within the batch) must keep
    # exactly what comparing each candidate in turn with every kept configuration keeps,
    # whatever the batches; the last batch stops at the count
    from rik_pin.solver.sampling import _Distinct

    arm = load_robot("pend5")
    rng = np.random.default_rng(7)
    points = rng.uniform(-1.0, 1.0, size=(sum(sizes), arm.nv)) * 0.35  # dense: many near pairs
    kept: list[np.ndarray] = []
    brute_near = []
    for q in points:
        brute = any(np.linalg.norm(q - other) < 0.1 for other in kept)
        brute_near.append(brute)
        if not brute:
            kept.append(q)
    assert 300 < len(kept) < 1500  # both outcomes are common
    wanted = len(kept) - 5  # the count is reached inside the last batch
    distinct = _Distinct(arm, min_distance=0.1)
    near: list[bool] = []
    start = 0
    for size in sizes:
        batch = points[start : start + size]
        examined, batch_near = distinct.select(batch, wanted - len(distinct.kept))
        near += batch_near.tolist()
        start += examined
        if len(distinct.kept) == wanted:
            break
    assert len(distinct.kept) == wanted
    np.testing.assert_array_equal(np.array(distinct.kept), np.array(kept[:wanted]))
    assert near == brute_near[: len(near)]
    assert not brute_near[len(near) - 1]  # it stopped at the candidate that made the count
