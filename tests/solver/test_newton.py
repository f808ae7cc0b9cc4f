"""Newton's method with the null-space term (eq. 5): the step, the pseudo-inverse, and the
single and batched runs checked against each other and against explicit formulas."""

from dataclasses import FrozenInstanceError, replace

import numpy as np
import pinocchio as pin
import pytest

from rik_pin.errors import InvalidOptionError, RikError
from rik_pin.reference import newton_solve_batch, pseudo_inverse_batch
from rik_pin.solver import (
    NewtonOptions,
    NewtonResult,
    anchor_gradient,
    newton_solve,
    null_space_step,
    pseudo_inverse,
)


def pin_position(arm, q):
    """Tip position coordinates of the task map, straight from Pinocchio."""
    data = arm.model.createData()
    pin.framesForwardKinematics(arm.model, data, q)
    return data.oMf[arm.frame_id].translation[: arm.m].copy()


def explicit_step(J, e, g, eta, xi, max_step):
    """Eq. (5) written out: xi J# e - eta (I - J# J) g with numpy's pinv, then capped."""
    J_pinv = np.linalg.pinv(J)
    dq = xi * J_pinv @ e
    if g is not None:
        dq = dq - eta * (np.eye(J.shape[1]) - J_pinv @ J) @ g
    norm = np.linalg.norm(dq)
    if max_step is not None and norm > max_step:
        dq = dq * max_step / norm
    return dq


# --- options and results as values ---------------------------------------------------------


@pytest.mark.parametrize(
    "bad",
    [
        {"tolerance": 0.0},
        {"tolerance": -1e-9},
        {"tolerance": float("nan")},
        {"tolerance": float("inf")},
        {"max_iterations": 0},
        {"max_iterations": float("nan")},
        {"max_step": 0.0},
        {"max_step": float("nan")},
        {"xi": float("nan")},
        {"xi": 0.0},
        {"eta": float("nan")},
        {"eta": -0.1},
        {"damping": float("nan")},
        {"damping": -1e-3},
        {"eta_decay": 1.5},
        {"eta_decay": float("nan")},
    ],
)
def test_newton_options_reject_bad_values(bad):
    with pytest.raises(InvalidOptionError) as info:
        NewtonOptions(**bad)
    assert isinstance(info.value, RikError)
    assert next(iter(bad)) in str(info.value)


def test_newton_options_are_frozen_hashable_values():
    a, b = NewtonOptions(eta=0.2), NewtonOptions(eta=0.2)
    assert a == b and hash(a) == hash(b)
    assert a != NewtonOptions(eta=0.3)
    assert len({a, b, NewtonOptions()}) == 2
    with pytest.raises(FrozenInstanceError):
        a.eta = 0.5  # type: ignore[misc]
    NewtonOptions(max_step=None, eta=0.0, eta_decay=1.0, damping=0.0)  # edge values are fine


def test_newton_result_compares_and_hashes_by_value():
    a = NewtonResult(np.array([0.1, 0.2]), True, 3, 1e-12)
    b = NewtonResult(np.array([0.1, 0.2]), True, 3, 1e-12)
    assert a == b and hash(a) == hash(b)
    assert a != NewtonResult(np.array([0.1, 0.2 + 1e-15]), True, 3, 1e-12)
    assert a != NewtonResult(np.array([0.1, 0.2]), False, 3, 1e-12)
    nan = NewtonResult(np.array([np.nan]), False, 5, float("nan"))
    assert nan == NewtonResult(np.array([np.nan]), False, 5, float("nan"))


# --- the pseudo-inverse -----------------------------------------------------------------------


@pytest.mark.parametrize("m", [2, 3, 6])
def test_pseudo_inverse_is_numpys_pinv_and_the_damped_formula(m, rng):
    J = rng.normal(size=(m, 7))
    np.testing.assert_allclose(pseudo_inverse(J), np.linalg.pinv(J), atol=1e-12)
    lam = 0.3  # large enough that damping visibly changes J#
    damped = J.T @ np.linalg.inv(J @ J.T + lam**2 * np.eye(m))
    assert np.abs(damped - np.linalg.pinv(J)).max() > 1e-3
    np.testing.assert_allclose(pseudo_inverse(J, lam), damped, atol=1e-12)
    stacked = rng.normal(size=(4, m, 7))
    expected = [s.T @ np.linalg.inv(s @ s.T + lam**2 * np.eye(m)) for s in stacked]
    np.testing.assert_allclose(pseudo_inverse_batch(stacked, lam), expected, atol=1e-12)
    np.testing.assert_allclose(
        pseudo_inverse_batch(stacked), [np.linalg.pinv(s) for s in stacked], atol=1e-10
    )


@pytest.mark.parametrize("m", [2, 3])
def test_pseudo_inverse_of_a_singular_jacobian_is_finite(m, rng):
    J = rng.normal(size=(m, 5))
    J[-1] = J[0]  # rank m - 1: the closed form is skipped
    np.testing.assert_allclose(pseudo_inverse(J), np.linalg.pinv(J, rcond=1e-12), atol=1e-10)
    assert np.all(np.isfinite(pseudo_inverse(J, 1e-9)))
    np.testing.assert_allclose(pseudo_inverse(np.zeros((m, 5)), 1e-9), np.zeros((5, m)))


# --- eq. (5): one step against the formula written out ----------------------------------------


@pytest.mark.parametrize("xi, max_step", [(1.0, None), (0.7, None), (0.7, 0.05)])
def test_one_null_space_step_is_eq5(xi, max_step, rng):
    options = NewtonOptions(xi=xi, max_step=max_step)
    J, e, g, eta = rng.normal(size=(2, 5)), rng.normal(size=2), rng.normal(size=5), 0.3
    dq = null_space_step(J, np.linalg.pinv(J), e, g, eta, options)
    np.testing.assert_allclose(dq, explicit_step(J, e, g, eta, xi, max_step), atol=1e-13)
    if max_step is not None:
        assert np.linalg.norm(dq) == pytest.approx(max_step)
    # without a gradient only the task-space step is left
    np.testing.assert_allclose(
        null_space_step(J, np.linalg.pinv(J), e, None, eta, options),
        explicit_step(J, e, None, eta, xi, max_step),
        atol=1e-13,
    )


def test_null_space_term_does_not_move_the_task(rng):
    J, g = rng.normal(size=(3, 6)), rng.normal(size=6)
    options = NewtonOptions(max_step=None)
    dq = null_space_step(J, np.linalg.pinv(J), np.zeros(3), g, 0.4, options)
    assert np.linalg.norm(dq) > 0.1
    np.testing.assert_allclose(J @ dq, 0.0, atol=1e-12)


def test_stacked_null_space_steps_are_eq5_row_by_row(rng):
    n, m, nv = 6, 3, 6
    J = rng.normal(size=(n, m, nv))
    E = rng.normal(size=(n, m)) * np.geomspace(1e-3, 10.0, n)[:, None]  # some rows get capped
    G = 0.2 * rng.normal(size=(n, nv))
    options = NewtonOptions(xi=0.9, max_step=0.5)
    pinvs = np.array([np.linalg.pinv(j) for j in J])
    dq = null_space_step(J, pinvs, E, G, 0.25, options)
    expected = [explicit_step(J[k], E[k], G[k], 0.25, 0.9, 0.5) for k in range(n)]
    np.testing.assert_allclose(dq, expected, atol=1e-13)
    norms = np.linalg.norm(dq, axis=1)
    assert np.any(norms < 0.5 - 1e-6) and np.any(np.isclose(norms, 0.5))


# --- grad f ------------------------------------------------------------------------------------


def test_anchor_gradient_is_the_sum_of_unit_differences(pend5, rng):
    Q = rng.uniform(-np.pi, np.pi, size=(4, 5))
    A1, A2 = rng.uniform(-np.pi, np.pi, size=(2, 4, 5))
    A2[1] = Q[1]  # q = a: that term is dropped, not NaN
    grad = anchor_gradient(pend5, Q, [A1, A2])
    for k in range(4):
        expected = (Q[k] - A1[k]) / np.linalg.norm(Q[k] - A1[k])
        if k != 1:
            expected += (Q[k] - A2[k]) / np.linalg.norm(Q[k] - A2[k])
        np.testing.assert_allclose(grad[k], expected, atol=1e-14)
    np.testing.assert_array_equal(anchor_gradient(pend5, Q, []), np.zeros((4, 5)))


def test_anchor_gradient_uses_the_tangent_difference(kinova, rng):
    assert kinova.nq != kinova.nv
    Q = np.array([kinova.random_configuration(rng) for _ in range(3)])
    A = np.array([kinova.random_configuration(rng) for _ in range(3)])
    grad = anchor_gradient(kinova, Q, [A])
    assert grad.shape == (3, kinova.nv)
    for q, a, g in zip(Q, A, grad, strict=True):
        v = pin.difference(kinova.model, a, q)
        np.testing.assert_allclose(g, v / np.linalg.norm(v), atol=1e-12)


# --- single runs -------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["pend5", "arm22", "kinova"])
def test_newton_reaches_a_reachable_target(name, request, rng):
    arm = request.getfixturevalue(name)
    target = pin_position(arm, arm.random_configuration(rng))
    result = newton_solve(arm, arm.random_configuration(rng), target)
    assert result.converged and result.error < 1e-10
    assert np.linalg.norm(pin_position(arm, result.q) - target) < 1e-10
    model = arm.model
    bounded = arm.limits.q_index
    assert np.all(result.q[bounded] >= model.lowerPositionLimit[bounded])
    assert np.all(result.q[bounded] <= model.upperPositionLimit[bounded])


def test_newton_gives_up_at_the_iteration_cap(pend5):
    result = newton_solve(pend5, np.full(5, 0.3), np.array([6.0, 0.0]), NewtonOptions())
    assert not result.converged and result.iterations == NewtonOptions().max_iterations
    assert result.error > 0.9  # the target is 1 m beyond the reach of 5 m


def test_anchors_pull_the_solution_towards_them(pend5, rng):
    # f(q) = ||q - q1|| + ||q - q2|| is lower with the null-space term than without
    starts = rng.uniform(-2, 2, size=(6, 5))
    options = NewtonOptions(joint_limits=False, eta=0.3)
    target = np.array([3.0, 0.5])
    for q in starts:
        a1, a2 = q + rng.normal(scale=0.5, size=5), q + rng.normal(scale=0.5, size=5)
        with_f = newton_solve(pend5, q, target, options, anchors=(a1, a2))
        without = newton_solve(pend5, q, target, options)
        assert with_f.converged and without.converged

        def f(x, a1=a1, a2=a2):
            return np.linalg.norm(x - a1) + np.linalg.norm(x - a2)

        assert f(with_f.q) < f(without.q)


# --- batched runs against single runs ----------------------------------------------------------


def _starts_and_anchors(arm, rng, n=5):
    Q = np.array([arm.random_configuration(rng) for _ in range(n)])
    A1 = np.array([arm.random_configuration(rng) for _ in range(n)])
    A2 = np.array([arm.random_configuration(rng) for _ in range(n)])
    targets = np.array([pin_position(arm, arm.random_configuration(rng)) for _ in range(n)])
    return Q, A1, A2, targets


@pytest.mark.parametrize("name", ["pend5", "arm22", "kinova"])
def test_batched_newton_with_anchors_follows_the_single_runs(name, request, rng):
    """With joint_limits=False newton_solve_batch runs batched; it must match N single runs:
    final q, convergence flags and, iteration by iteration, the same iterates."""
    arm = request.getfixturevalue(name)
    Q, A1, A2, targets = _starts_and_anchors(arm, rng)
    targets[-1, 0] = arm.reach + 1.0  # one run cannot converge
    options = NewtonOptions(joint_limits=False, eta=0.3, tolerance=1e-12, max_iterations=40)
    singles = [
        newton_solve(arm, Q[i], targets[i], options, anchors=(A1[i], A2[i])) for i in range(len(Q))
    ]
    assert [s.converged for s in singles] == [True] * (len(Q) - 1) + [False]
    # the null-space term is active: without anchors the runs end elsewhere
    plain = [newton_solve(arm, Q[i], targets[i], options) for i in range(len(Q) - 1)]
    assert max(np.abs(p.q - s.q).max() for p, s in zip(plain, singles, strict=False)) > 1e-3

    Qb, converged, errors = newton_solve_batch(arm, Q, targets, options, anchors=(A1, A2))
    np.testing.assert_allclose(Qb[:-1], [s.q for s in singles[:-1]], atol=1e-8)
    np.testing.assert_array_equal(converged, [s.converged for s in singles])
    assert np.all(errors[:-1] < 1e-12) and errors[-1] == pytest.approx(singles[-1].error, rel=1e-6)

    # iteration behaviour: capped at k iterations, both give the same iterate and flags
    most = max(s.iterations for s in singles[:-1])
    for k in range(1, most + 1):
        capped = replace(options, max_iterations=k)
        Qk, ck, _ = newton_solve_batch(
            arm, Q[:-1], targets[:-1], capped, anchors=(A1[:-1], A2[:-1])
        )
        for i in range(len(Q) - 1):
            single = newton_solve(arm, Q[i], targets[i], capped, anchors=(A1[i], A2[i]))
            assert ck[i] == single.converged == (singles[i].iterations <= k)
            np.testing.assert_allclose(Qk[i], single.q, atol=1e-8, err_msg=f"iteration {k}")


def test_batched_newton_with_one_target_for_all(arm22, rng):
    Q, A1, A2, targets = _starts_and_anchors(arm22, rng, n=4)
    options = NewtonOptions(joint_limits=False)
    Qb, converged, _ = newton_solve_batch(arm22, Q, targets[0], options, anchors=(A1, A2))
    assert converged.sum() >= 2
    for i, q in enumerate(Q):
        single = newton_solve(arm22, q, targets[0], options, anchors=(A1[i], A2[i]))
        assert converged[i] == single.converged
        np.testing.assert_allclose(Qb[i], single.q, atol=1e-8)


def test_batched_newton_with_joint_limits_keeps_them(pend5, rng):
    Q = rng.uniform(-1.5, 1.5, size=(4, 5))
    target = np.array([2.0, 2.5])
    Qb, converged, errors = newton_solve_batch(pend5, Q, target, NewtonOptions(), anchors=(Q, Q))
    assert converged.all() and np.all(errors < 1e-10)
    assert np.all(np.abs(Qb) <= np.pi)
    for q in Qb:
        np.testing.assert_allclose(pin_position(pend5, q), target, atol=1e-10)
