import numpy as np
import pytest

from rik_pin import (
    InvalidBasisError,
    SingularJacobianError,
    UnknownChoiceError,
    UnknownScoreError,
    first_band_step,
    line,
    parallelogram,
    rectangle,
    sample_entry_configurations,
)
from rik_pin.metrics import (
    SCORES,
    directional_score,
    ellipsoid_projection,
    ellipsoid_section,
    entry_scores,
    inverse_manipulability,
    inverse_max_singular,
    inverse_min_singular,
    jacobian_svd,
    loop_directional_score,
    predicted_length,
    scores_at,
    weighted_directional_score,
)

J_HAND = np.array([[2.0, 0.0, 0.0], [0.0, 0.5, 0.0]])  # d = (2, 0.5), U = I


def test_scores_on_a_hand_worked_jacobian():
    svd = jacobian_svd(J_HAND)
    assert inverse_max_singular(svd)[0] == pytest.approx(0.5)
    assert inverse_min_singular(svd)[0] == pytest.approx(2.0)
    assert inverse_manipulability(svd)[0] == pytest.approx(1.0)
    assert directional_score(svd, np.array([1.0, 0.0]))[0] == pytest.approx(0.5)
    assert directional_score(svd, np.array([0.0, 1.0]))[0] == pytest.approx(2.0)
    diagonal = np.array([1.0, 1.0]) / np.sqrt(2)
    # D^-1 U^T b = (0.5 / sqrt2, 2 / sqrt2)
    assert directional_score(svd, diagonal)[0] == pytest.approx(np.sqrt(0.125 + 2.0))
    section = ellipsoid_section(J_HAND, diagonal)
    assert section.semi_axes[0] == pytest.approx(1 / np.sqrt(2.125))
    projection = ellipsoid_projection(J_HAND, diagonal)
    # |b^T U D| = |(2 / sqrt2, 0.5 / sqrt2)|
    assert projection.semi_axes[0] == pytest.approx(np.sqrt(2.0 + 0.125))


def test_scores_equal_their_closed_forms_on_random_jacobians(rng):
    J = rng.normal(size=(50, 3, 5))
    svd = jacobian_svd(J)
    M = J @ np.transpose(J, (0, 2, 1))
    eig = np.linalg.eigvalsh(M)
    np.testing.assert_allclose(inverse_max_singular(svd), 1 / np.sqrt(eig[:, -1]))
    np.testing.assert_allclose(inverse_min_singular(svd), 1 / np.sqrt(eig[:, 0]))
    np.testing.assert_allclose(inverse_manipulability(svd), 1 / np.sqrt(np.linalg.det(M)))
    b = rng.normal(size=3)
    b /= np.linalg.norm(b)
    pinv_b = np.linalg.pinv(J) @ b
    np.testing.assert_allclose(directional_score(svd, b), np.linalg.norm(pinv_b, axis=1))
    # e4 is the reciprocal of the section radius along b
    for k in range(5):
        assert ellipsoid_section(J[k], b).semi_axes[0] == pytest.approx(
            1 / directional_score(svd, b)[k]
        )


def test_remark1_b_must_be_unit():
    svd = jacobian_svd(J_HAND)
    with pytest.raises(InvalidBasisError, match="unit length"):
        directional_score(svd, np.array([2.0, 0.0]))
    with pytest.raises(InvalidBasisError, match="unit length"):
        ellipsoid_section(J_HAND, np.array([[2.0], [0.0]]))
    # the paper's reason: a scaled b scales the projected semi-axis by alpha
    scaled = J_HAND[0, 0] * 2.0
    assert ellipsoid_projection(J_HAND, np.array([1.0, 0.0])).semi_axes[0] * 2.0 == pytest.approx(
        scaled
    )


def test_remark2_b_must_be_orthonormal():
    J = np.eye(3, 4) * np.array([3.0, 2.0, 1.0])[:, None]
    B = np.column_stack([[1.0, 0, 0], [1 / np.sqrt(2), 1 / np.sqrt(2), 0]])
    with pytest.raises(InvalidBasisError, match="orthonormal"):
        ellipsoid_projection(J, B)
    E = np.column_stack([[1.0, 0, 0], [0, 1.0, 0]])
    np.testing.assert_allclose(ellipsoid_projection(J, E).semi_axes, [3.0, 2.0])
    np.testing.assert_allclose(ellipsoid_section(J, E).semi_axes, [3.0, 2.0])


def test_remark3_invariance_to_rotations_inside_the_span(rng):
    J = rng.normal(size=(3, 5))
    B = np.linalg.qr(rng.normal(size=(3, 2)))[0]
    angle = 0.7
    R = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    for construction in (ellipsoid_section, ellipsoid_projection):
        np.testing.assert_allclose(construction(J, B).semi_axes, construction(J, B @ R).semi_axes)


def test_basis_size_and_rank_errors(rng):
    J = rng.normal(size=(2, 4))
    with pytest.raises(InvalidBasisError, match="j = 3 columns"):
        ellipsoid_section(J, np.eye(3)[:2])
    with pytest.raises(InvalidBasisError, match="2 rows"):
        ellipsoid_section(J, np.eye(3))
    singular = np.array([[1.0, 2.0, 0.0], [2.0, 4.0, 0.0]])
    with pytest.raises(SingularJacobianError, match="rank-deficient"):
        ellipsoid_projection(singular, np.eye(2))


def test_section_and_projection_agree_only_where_they_should(rng):
    J = rng.normal(size=(3, 5))
    svd = jacobian_svd(J)
    U, d = svd.U[0], svd.d[0]
    np.testing.assert_allclose(ellipsoid_section(J, np.eye(3)).semi_axes, d)
    np.testing.assert_allclose(ellipsoid_projection(J, np.eye(3)).semi_axes, d)
    for i in range(3):
        assert ellipsoid_section(J, U[:, i]).semi_axes[0] == pytest.approx(d[i])
        assert ellipsoid_projection(J, U[:, i]).semi_axes[0] == pytest.approx(d[i])
    b = (U[:, 0] + U[:, 2]) / np.sqrt(2)
    section = ellipsoid_section(J, b).semi_axes[0]
    projection = ellipsoid_projection(J, b).semi_axes[0]
    assert projection > section * (1 + 1e-3)  # the shadow is larger than the slice


def test_weighted_e4_of_rectangle_is_lhat_over_perimeter(pend3, rng):
    R = 0.3
    loop = rectangle([2 - R, 0.1], R, 2 * R)
    Q = sample_entry_configurations(pend3, loop.start, 20, rng).configurations
    svd = jacobian_svd(pend3.jacobian_batch(Q))
    e4x = directional_score(svd, np.array([1.0, 0.0]))
    e4y = directional_score(svd, np.array([0.0, 1.0]))
    weighted = weighted_directional_score(svd, loop.directions, loop.weights)
    np.testing.assert_allclose(weighted, e4x / 3 + 2 * e4y / 3)
    np.testing.assert_allclose(loop_directional_score(svd, loop), weighted)
    np.testing.assert_allclose(predicted_length(svd, loop), 6 * R * weighted)


def test_lhat_of_a_line_is_2r_times_e4(arm22, rng):
    R = 0.4
    loop = line([1.0, 0.0, 0.5], [R, R, R])
    Q = sample_entry_configurations(arm22, loop.start, 10, rng).configurations
    svd = jacobian_svd(arm22.jacobian_batch(Q))
    e4 = directional_score(svd, np.ones(3) / np.sqrt(3))
    np.testing.assert_allclose(predicted_length(svd, loop), 2 * np.sqrt(3) * R * e4)
    par = parallelogram([1.0, 0.0, 0.5], [R, R, R], [0, R, 0])
    np.testing.assert_allclose(
        predicted_length(svd, par) / par.s_max, loop_directional_score(svd, par)
    )


def test_near_singular_e2_grows_without_bound_and_no_nan(pend3):
    loop = line([2.0, 0.1], [0.0, 0.2])
    values = []
    for eps in (1e-1, 1e-2, 1e-3, 1e-4, 1e-6):
        values.append(scores_at(pend3, loop, np.array([[0.3, eps, eps]]))[0])
    e2 = np.array(values)[:, SCORES.index("e2")]
    assert np.all(np.diff(e2) > 0) and e2[-1] > 1e5
    exact = scores_at(pend3, loop, np.array([[0.3, 0.0, 0.0]]))[0]
    assert not np.any(np.isnan(exact))
    assert np.isinf(exact[SCORES.index("e2")]) and np.isinf(exact[SCORES.index("e3")])


def test_batched_scores_equal_single_ones(pend5, rng):
    loop = line([3.5, 0.1], [0.0, 1.0])
    Q = sample_entry_configurations(pend5, loop.start, 8, rng).configurations
    batched = scores_at(pend5, loop, Q)
    single = np.array([scores_at(pend5, loop, q[None])[0] for q in Q])
    np.testing.assert_allclose(batched, single)


def test_entry_scores_0m_is_the_mean_with_q_m(pend3, rng):
    loop = line([2.0, 0.1], [0.0, 0.5])
    Q = sample_entry_configurations(pend3, loop.start, 5, rng).configurations
    scores = entry_scores(pend3, loop, Q)
    for k, q in enumerate(Q):
        q_m = first_band_step(pend3, loop, q)
        np.testing.assert_allclose(scores.q_m[k], q_m)
        expected = 0.5 * (scores_at(pend3, loop, q[None])[0] + scores_at(pend3, loop, q_m[None])[0])
        np.testing.assert_allclose(scores.mean_0m[k], expected)
    np.testing.assert_allclose(scores.column("e4", "0m"), scores.mean_0m[:, 3])
    with pytest.raises(UnknownScoreError, match="e1, e2, e3, e4, lhat"):
        scores.column("e9")


def test_band_variant_is_the_mean_over_the_coarse_band(pend3, rng):
    from rik_pin.elastic_band import coarse_band_steps

    loop = line([2.0, 0.1], [0.0, 0.6])
    Q = sample_entry_configurations(pend3, loop.start, 6, rng).configurations
    coarse = coarse_band_steps(pend3, loop, Q)
    assert coarse.s == pytest.approx((0.3, 0.6, 0.9))
    for nodes, s in ((coarse.q_first, 0.3), (coarse.q_m, 0.6), (coarse.q_second, 0.9)):
        np.testing.assert_allclose(pend3.fk_batch(nodes), loop.point(np.full(len(Q), s)), atol=1e-9)
    scores = entry_scores(pend3, loop, Q)
    expected = 0.25 * sum(
        scores_at(pend3, loop, n) for n in (Q, coarse.q_first, coarse.q_m, coarse.q_second)
    )
    np.testing.assert_allclose(scores.mean_band, expected)
    np.testing.assert_allclose(scores.column("lhat", "band"), expected[:, SCORES.index("lhat")])


def test_gram_method_agrees_with_svd_away_from_singularities(rng):
    J = rng.normal(size=(200, 3, 5))
    exact, gram = jacobian_svd(J), jacobian_svd(J, method="gram")
    np.testing.assert_allclose(gram.d, exact.d, rtol=1e-9)
    b = np.array([1.0, 2.0, 2.0]) / 3.0
    np.testing.assert_allclose(directional_score(gram, b), directional_score(exact, b), rtol=1e-8)
    with pytest.raises(UnknownChoiceError, match="gram, svd"):
        jacobian_svd(J, method="qr")
