"""Choosing entries by score: the ranking against scores computed with numpy and Pinocchio
alone, and optimising the entry over the self-motion manifold (choosing and solving together
is the job's: tests/job/test_choice.py)."""

import numpy as np
import pinocchio as pin
import pytest

import rik_pin.scores.selection as selection_module
from rik_pin.errors import InvalidOptionError, UnknownScoreError
from rik_pin.loops import line, rectangle, tool_loop
from rik_pin.scores import (
    EntryScores,
    Score,
    Variant,
    optimize_entry,
    rank_candidates,
)
from rik_pin.solver import (
    BandOptions,
    newton_solve,
    pendulum_grid,
    sample_entry_configurations,
)

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def pinv_jacobian(arm, q):
    data = arm.model.createData()
    J = pin.computeFrameJacobian(arm.model, data, q, arm.frame_id, LWA)[: arm.m]
    return np.linalg.pinv(J)


def lhat(arm, loop, q):
    """L_hat = sum over the polygon's edges of ||J# t|| * edge length, numpy only."""
    vertices = np.array(loop.vertices)
    edges = np.roll(vertices, -1, axis=0) - vertices
    pinv = pinv_jacobian(arm, q)
    return sum(np.linalg.norm(pinv @ edge) for edge in edges)


def e4(arm, loop, q):
    """Weighted e4 = sum_i w_i ||J# b_i|| over the loop's runs, numpy only."""
    pinv = pinv_jacobian(arm, q)
    return sum(
        w * np.linalg.norm(pinv @ b) for b, w in zip(loop.directions, loop.weights, strict=True)
    )


def tip(arm, q):
    data = arm.model.createData()
    pin.framesForwardKinematics(arm.model, data, q)
    return data.oMf[arm.frame_id].translation[: arm.m].copy()


@pytest.fixture(scope="module")
def task(pend5):
    loop = line([3.5, 0.1], [0.0, 0.6])  # s_max = 1.2: L_hat = 1.2 e4, not equal to it
    return pend5, loop, pendulum_grid(pend5, loop.start, 45.0)


@pytest.mark.parametrize("score, oracle", [("lhat", lhat), ("e4", e4)])
def test_ranking_matches_scores_computed_independently(task, score, oracle):
    arm, loop, Q = task
    ranking = rank_candidates(arm, loop, Q, score, "q0")
    expected = np.array([oracle(arm, loop, q) for q in Q])
    np.testing.assert_allclose(ranking.values, expected, rtol=1e-10)
    np.testing.assert_array_equal(ranking.order, np.argsort(expected, kind="stable"))
    assert ranking.score is Score(score) and ranking.variant is Variant.Q0
    assert ranking.scores.q_m is None  # q0: no band steps


def test_ranking_of_a_rectangle_on_arm22(arm22, rng):
    loop = rectangle([1.0, 0.0, 0.5], 0.3, 0.25)
    Q = sample_entry_configurations(arm22, loop.start, 15, rng).configurations
    ranking = rank_candidates(arm22, loop, Q, Score.LHAT)
    expected = np.array([lhat(arm22, loop, q) for q in Q])
    np.testing.assert_allclose(ranking.values, expected, rtol=1e-10)
    np.testing.assert_array_equal(ranking.order, np.argsort(expected, kind="stable"))


def test_0m_ranking_is_the_mean_with_the_first_band_step(task):
    arm, loop, Q = task
    Q = Q[::6]
    options = BandOptions()
    ranking = rank_candidates(arm, loop, Q, "lhat", "0m", options)
    far = loop.point(np.array([loop.farthest_s]))[0]
    expected = []
    for q in Q:
        q_m = newton_solve(arm, q, far, options.newton, anchors=(q, q)).q
        expected.append(0.5 * (lhat(arm, loop, q) + lhat(arm, loop, q_m)))
    np.testing.assert_allclose(ranking.values, expected, rtol=1e-9)
    np.testing.assert_array_equal(ranking.order, np.argsort(expected, kind="stable"))


def test_nan_scores_go_last(task, monkeypatch):
    arm, loop, Q = task
    table = np.tile(np.array([[3.0, 3.0, 3.0, 3.0, 3.0]]), (4, 1))
    table[:, Score.LHAT.column] = [2.0, np.nan, 1.0, 3.0]
    monkeypatch.setattr(
        selection_module, "entry_scores", lambda *args, **kwargs: EntryScores(Q[:4], table)
    )
    ranking = rank_candidates(arm, loop, Q[:4], "lhat")
    np.testing.assert_array_equal(ranking.order, [2, 0, 3, 1])


def test_unknown_score_lists_choices(task):
    arm, loop, Q = task
    with pytest.raises(UnknownScoreError, match="e1, e2, e3, e4, lhat"):
        rank_candidates(arm, loop, Q, "manipulability")


def test_optimizer_stays_on_the_manifold_and_lowers_the_score(task):
    arm, loop, Q = task
    ranking = rank_candidates(arm, loop, Q, "lhat", "q0")
    starts = Q[ranking.order[:2]]
    result = optimize_entry(arm, loop, starts, "lhat", "q0")
    assert result.success
    assert np.linalg.norm(tip(arm, result.q0) - loop.start) < 1e-9  # Newton-polished
    assert arm.limits.contains(result.q0)
    assert np.all(np.abs(result.q0) <= np.pi)
    np.testing.assert_allclose(result.start_scores, ranking.values[ranking.order[:2]])
    assert result.score <= result.start_scores.min() + 1e-12
    assert result.score == pytest.approx(lhat(arm, loop, result.q0), rel=1e-10)
    assert "lowered" in result.message


def test_optimizer_on_an_arm_with_continuous_joints(kinova):
    # nq = 9 != nv = 6: the optimiser works in tangent coordinates, every iterate valid
    loop = tool_loop(kinova, "line", delta=(0.1, 0.1, 0.0))
    starts = sample_entry_configurations(
        kinova, loop.start, 2, np.random.default_rng(5)
    ).configurations
    result = optimize_entry(kinova, loop, starts, "lhat", "q0", max_iterations=20)
    assert result.success and result.q0.shape == (kinova.nq,)
    assert np.linalg.norm(tip(kinova, result.q0) - loop.start) < 1e-9
    assert kinova.limits.contains(result.q0)
    continuous = [j.idx_q for j in kinova.model.joints[1:] if j.nq == 2]
    for i in continuous:  # (cos, sin) of the angle: on the unit circle
        assert np.hypot(result.q0[i], result.q0[i + 1]) == pytest.approx(1.0, abs=1e-12)
    assert result.score <= result.start_scores.min() + 1e-12


def test_optimizer_needs_a_start(task):
    arm, loop, _ = task
    with pytest.raises(InvalidOptionError, match="at least one start"):
        optimize_entry(arm, loop, np.zeros((0, 5)))


@pytest.mark.parametrize("where", ["inside", "at the upper bound", "at the lower bound"])
def test_batched_gradient_is_scipys_finite_difference(task, where, rng):
    """The optimiser's gradient (every shifted point scored in one native call) equals
    scipy's own 2-point rule that SLSQP would use, including its steps flipped at a bound."""
    from scipy.optimize._numdiff import approx_derivative

    arm, loop, Q = task
    objective = selection_module._Objective(arm, loop, Score.LHAT, Variant.BAND, BandOptions())
    lower, upper = np.full(arm.nq, -np.pi), np.full(arm.nq, np.pi)
    for q in Q[rng.choice(len(Q), 4, replace=False)]:
        x = q.copy()
        if where == "at the upper bound":
            x[rng.integers(arm.nq)] = np.pi - 0.3 * selection_module.FD_STEP
        elif where == "at the lower bound":
            x[rng.integers(arm.nq)] = -np.pi
        with np.errstate(invalid="ignore"):  # inf - inf where x itself scores inf
            scipy_gradient = approx_derivative(
                lambda y: objective.value(y), x, method="2-point",
                abs_step=selection_module.FD_STEP, bounds=(lower, upper),
            )  # fmt: skip
        gradient = objective.gradient(x, lambda y: y, lower, upper)
        np.testing.assert_array_equal(gradient, scipy_gradient)
        assert objective.at_chart(x, lambda y: y) == objective.value(x)  # remembered at x


def test_optimizer_seconds_by_the_clock_asked_for(task, monkeypatch):
    """``clock="cpu"`` leaves a pause out of the optimiser's seconds; wall time counts it."""
    import time

    arm, loop, Q = task
    real = selection_module.entry_scores

    def paused(*args, **kwargs):
        time.sleep(0.002)
        return real(*args, **kwargs)

    monkeypatch.setattr(selection_module, "entry_scores", paused)
    wall = optimize_entry(arm, loop, Q[:1], "lhat", "q0", max_iterations=2)
    cpu = optimize_entry(arm, loop, Q[:1], "lhat", "q0", max_iterations=2, clock="cpu")
    np.testing.assert_array_equal(wall.q0, cpu.q0)  # the same run
    assert wall.seconds >= 0.004 and cpu.seconds < 0.5 * wall.seconds
