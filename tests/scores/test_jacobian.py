"""Scores from the SVD of the task Jacobian (Section 3): hand-worked values, closed forms,
the paper's remarks on B, and batched scores against a loop of numpy SVDs and pinvs on
Jacobians taken from Pinocchio directly."""

import numpy as np
import pinocchio as pin
import pytest

from rik_pin.errors import (
    InvalidBasisError,
    SingularJacobianError,
    UnknownChoiceError,
    UnknownScoreError,
)
from rik_pin.loops import circle, line, parallelogram, rectangle
from rik_pin.scores import (
    RANK_TOLERANCE,
    Score,
    directional_score,
    ellipsoid_projection,
    ellipsoid_section,
    inverse_manipulability,
    inverse_max_singular,
    inverse_min_singular,
    jacobian_svd,
    loop_directional_score,
    predicted_length,
    score_matrix,
    weighted_directional_score,
)

J_HAND = np.array([[2.0, 0.0, 0.0], [0.0, 0.5, 0.0]])  # d = (2, 0.5), U = I


def pin_jacobians(arm, Q):
    """Task Jacobians (N, m, nv): LOCAL_WORLD_ALIGNED frame Jacobian rows from Pinocchio."""
    data = arm.model.createData()
    return np.array(
        [
            pin.computeFrameJacobian(
                arm.model, data, q, arm.frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            )[: arm.m]
            for q in Q
        ]
    )


def random_configurations(arm, rng, n):
    return np.array([arm.random_configuration(rng) for _ in range(n)])


# --- the Score enum ------------------------------------------------------------------------


def test_score_members_are_in_column_order():
    assert [s.value for s in Score] == ["e1", "e2", "e3", "e4", "lhat"]
    assert [s.column for s in Score] == [0, 1, 2, 3, 4]
    assert Score.parse("lhat") is Score.LHAT and Score.parse(Score.E2) is Score.E2
    assert "1/d_min" in Score.E2.label
    with pytest.raises(UnknownScoreError, match="e1, e2, e3, e4, lhat"):
        Score.parse("manipulability")


# --- hand-worked and closed forms ------------------------------------------------------------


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
    with pytest.raises(InvalidBasisError, match="shape"):
        directional_score(svd, np.array([1.0, 0.0, 0.0]))
    # the paper's reason: a scaled b scales the projected semi-axis by alpha
    unit = ellipsoid_projection(J_HAND, np.array([1.0, 0.0])).semi_axes[0]
    assert 2.0 * unit == pytest.approx(np.linalg.norm(2.0 * np.array([1.0, 0.0]) @ J_HAND))


def test_remark2_b_must_be_orthonormal():
    J = np.eye(3, 4) * np.array([3.0, 2.0, 1.0])[:, None]
    B = np.column_stack([[1.0, 0, 0], [1 / np.sqrt(2), 1 / np.sqrt(2), 0]])
    with pytest.raises(InvalidBasisError, match="orthonormal"):
        ellipsoid_projection(J, B)
    E = np.column_stack([[1.0, 0, 0], [0, 1.0, 0]])
    np.testing.assert_allclose(ellipsoid_projection(J, E).semi_axes, [3.0, 2.0])
    np.testing.assert_allclose(ellipsoid_section(J, E).semi_axes, [3.0, 2.0])
    assert ellipsoid_section(J, E).product == pytest.approx(6.0)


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
    with pytest.raises(InvalidBasisError, match="one"):
        ellipsoid_section(rng.normal(size=(2, 2, 4)), np.eye(2))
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


# --- loops: e4 weighted by runs and L_hat --------------------------------------------------------


def test_weighted_e4_of_rectangle_is_lhat_over_perimeter(pend3, rng):
    R = 0.3
    loop = rectangle([2 - R, 0.1], R, 2 * R)
    svd = jacobian_svd(pin_jacobians(pend3, random_configurations(pend3, rng, 20)))
    e4x = directional_score(svd, np.array([1.0, 0.0]))
    e4y = directional_score(svd, np.array([0.0, 1.0]))
    weighted = weighted_directional_score(svd, loop.directions, loop.weights)
    np.testing.assert_allclose(weighted, e4x / 3 + 2 * e4y / 3)
    np.testing.assert_allclose(loop_directional_score(svd, loop), weighted)
    np.testing.assert_allclose(predicted_length(svd, loop), 6 * R * weighted)
    with pytest.raises(InvalidBasisError, match="weights"):
        weighted_directional_score(svd, loop.directions, np.ones(3))


def test_lhat_of_a_line_is_2r_times_e4(arm22, rng):
    R = 0.4
    loop = line([1.0, 0.0, 0.5], [R, R, R])
    svd = jacobian_svd(pin_jacobians(arm22, random_configurations(arm22, rng, 10)))
    e4 = directional_score(svd, np.ones(3) / np.sqrt(3))
    np.testing.assert_allclose(predicted_length(svd, loop), 2 * np.sqrt(3) * R * e4)
    par = parallelogram([1.0, 0.0, 0.5], [R, R, R], [0, R, 0])
    np.testing.assert_allclose(
        predicted_length(svd, par) / par.s_max, loop_directional_score(svd, par)
    )


def test_lhat_of_a_circle_is_the_integral_of_the_tangent_map(pend3, rng):
    loop = circle([2.0, 0.1], 0.3)
    J = pin_jacobians(pend3, random_configurations(pend3, rng, 5))
    svd = jacobian_svd(J)
    # ||J# t(theta)|| integrated over the circle by a fine midpoint rule, numpy only
    theta = (np.arange(4000) + 0.5) * 2 * np.pi / 4000
    tangents = np.column_stack([-np.sin(theta), np.cos(theta)])
    expected = [
        np.sum(np.linalg.norm(tangents @ np.linalg.pinv(j).T, axis=1)) * loop.s_max / 4000
        for j in J
    ]
    np.testing.assert_allclose(predicted_length(svd, loop, samples=256), expected, rtol=1e-4)
    np.testing.assert_allclose(loop_directional_score(svd, loop) * loop.s_max, expected, rtol=1e-4)


# --- batched scores against a per-configuration loop ----------------------------------------------


@pytest.mark.parametrize(
    "name, loop",
    [
        ("pend5", rectangle([3.0, 0.1], 0.3, 0.6)),
        ("arm22", parallelogram([1.0, 0.0, 0.5], [0.3, 0.3, 0.3], [0, 0.3, 0])),
        ("kinova", line([0.2, 0.3, 0.5], [0.1, 0.0, 0.1])),
    ],
)
def test_batched_scores_equal_a_loop_of_numpy_svds(name, loop, request, rng):
    arm = request.getfixturevalue(name)
    J = pin_jacobians(arm, random_configurations(arm, rng, 12))
    batched = score_matrix(jacobian_svd(J), loop)
    vertices = np.array(loop.vertices)
    edges = np.roll(vertices, -1, axis=0) - vertices
    for k, j in enumerate(J):
        d = np.linalg.svd(j, compute_uv=False)
        pinv = np.linalg.pinv(j)
        e4 = sum(
            w * np.linalg.norm(pinv @ b) for b, w in zip(loop.directions, loop.weights, strict=True)
        )
        lhat = sum(np.linalg.norm(pinv @ edge) for edge in edges)  # ||J# t|| * edge length
        expected = [1 / d[0], 1 / d[-1], 1 / np.prod(d), e4, lhat]
        np.testing.assert_allclose(batched[k], expected, rtol=1e-10, err_msg=f"row {k}")


def test_gram_method_agrees_with_svd_away_from_singularities(rng, arm22):
    J = rng.normal(size=(200, 3, 5))
    exact, gram = jacobian_svd(J), jacobian_svd(J, method="gram")
    np.testing.assert_allclose(gram.d, exact.d, rtol=1e-9)
    b = np.array([1.0, 2.0, 2.0]) / 3.0
    np.testing.assert_allclose(directional_score(gram, b), directional_score(exact, b), rtol=1e-8)
    loop = parallelogram([1.0, 0.0, 0.5], [0.3, 0.3, 0.3], [0, 0.3, 0])
    np.testing.assert_allclose(score_matrix(gram, loop), score_matrix(exact, loop), rtol=1e-8)
    # and on the arm's own Jacobians, from Pinocchio
    Ja = pin_jacobians(arm22, random_configurations(arm22, rng, 20))
    np.testing.assert_allclose(
        score_matrix(jacobian_svd(Ja, "gram"), loop),
        score_matrix(jacobian_svd(Ja, "svd"), loop),
        rtol=1e-7,
    )
    with pytest.raises(UnknownChoiceError, match="gram, svd"):
        jacobian_svd(J, method="qr")


def test_near_singular_e2_grows_without_bound_and_no_nan():
    def jacobian(eps):  # two links nearly aligned: the second singular value is about eps
        return np.array([[1.0, 1.0, 1.0], [0.0, eps, 2 * eps]])

    e2 = [inverse_min_singular(jacobian_svd(jacobian(eps)))[0] for eps in (1e-1, 1e-3, 1e-6)]
    assert np.all(np.diff(e2) > 0) and e2[-1] > 1e5
    singular = jacobian_svd(jacobian(0.0))
    assert singular.d[0, -1] == 0.0  # below RANK_TOLERANCE: exactly 0
    loop = line([2.0, 0.1], [0.0, 0.2])
    row = score_matrix(singular, loop)[0]
    assert not np.any(np.isnan(row))
    assert np.isinf(row[Score.E2.column]) and np.isinf(row[Score.E3.column])
    assert np.isfinite(row[Score.E1.column])
    along = score_matrix(singular, line([2.0, 0.1], [0.2, 0.0]))[0]  # motion along the range
    assert np.isfinite(along[Score.E4.column]) and np.isfinite(along[Score.LHAT.column])
    assert RANK_TOLERANCE < 1e-12
