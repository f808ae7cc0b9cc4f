"""Fast scores of entry configurations from the SVD of the task Jacobian (Section 3).

With J = U [D 0] V^T (singular values d_1 >= ... >= d_m, eq. 7), the scores are

* e1 = 1 / d_max, e2 = 1 / d_min, e3 = 1 / (d_1 ... d_m) (eq. 10, 11, 20, 21) [rad/m];
* e4 = ||D^-1 U^T b|| = ||J# b|| for a unit direction b (eq. 15, 22): the joint displacement
  [rad] per unit task displacement [m] along b, the reciprocal of the radius of the
  manipulability ellipsoid {J dq : ||dq|| <= 1} along b;
* for a loop of straight runs, the weighted e4 = sum_i w_i e4(b_i) with the loop's own
  run directions b_i and arc-length fractions w_i (1/3 and 2/3 for the paper's rectangles);
* the predicted length L_hat(q) = integral ||J#(q) x'(s)|| ds [rad] for any loop shape:
  2R e4 for the out-and-back line, s_max times the weighted e4 for any polygon.

Every function here is pure: it takes stacked Jacobians (N, m, n) and uses numpy's batched SVD.
A singular value of 0 gives an infinite score, never a NaN.
"""

from __future__ import annotations

from enum import Enum
from typing import NamedTuple

import numpy as np

from .._enums import parse_choice
from ..errors import InvalidBasisError, SingularJacobianError, UnknownScoreError
from ..loops import XLoop


class Score(str, Enum):
    """The scores of an entry configuration; lower is better. Members are in column order."""

    E1 = "e1"
    E2 = "e2"
    E3 = "e3"
    E4 = "e4"
    LHAT = "lhat"

    @property
    def label(self) -> str:
        """What the score is, in a few words."""
        return {
            "e1": "e1 = 1/d_max",
            "e2": "e2 = 1/d_min",
            "e3": "e3 = 1/(d1...dm)",
            "e4": "e4 (directional)",
            "lhat": "L_hat (predicted length)",
        }[self.value]

    @property
    def column(self) -> int:
        """Column of this score in :func:`score_matrix`."""
        return list(Score).index(self)

    @classmethod
    def parse(cls, value: Score | str) -> Score:
        """The member named by ``value``, or :class:`UnknownScoreError` listing them."""
        return parse_choice(cls, value, error=UnknownScoreError)


class SvdMethod(str, Enum):
    """How :func:`jacobian_svd` factorises J."""

    GRAM = "gram"
    SVD = "svd"


_UNIT_TOLERANCE = 1e-9


class JacobianSVD(NamedTuple):
    """Batched left singular vectors and values of J = U diag(d) V^T.

    U (N, m, m) and d (N, m), decreasing; every score needs only these (J# = V D^-1 U^T, so
    ||J# t|| = ||D^-1 U^T t||).
    """

    U: np.ndarray
    d: np.ndarray


#: Singular values below this fraction of d_max are rounding noise and are set to 0.
RANK_TOLERANCE = 1e-14


def jacobian_svd(J: np.ndarray, method: SvdMethod | str = SvdMethod.SVD) -> JacobianSVD:
    """U and d of one (m, n) or stacked (N, m, n) Jacobians (always returned stacked).

    ``method='svd'`` runs LAPACK's SVD of J. ``method='gram'`` diagonalises the m x m Gram
    matrix J J^T = U D^2 U^T instead (``numpy.linalg.eigh``), several times faster for
    large batches; it resolves singular values only down to about 1e-8 d_max (the square
    root of the rounding error), so use ``svd`` near singularities.
    Singular values below ``RANK_TOLERANCE * d_max`` are set to exactly 0, so a singular
    configuration scores inf rather than a rounding-sized 1e16.
    """
    J = np.asarray(J, dtype=float)
    if J.ndim == 2:
        J = J[None]
    if parse_choice(SvdMethod, method, "SVD method") is SvdMethod.SVD:
        U, d, _ = np.linalg.svd(J, full_matrices=False)
    else:
        eigenvalues, vectors = np.linalg.eigh(J @ np.transpose(J, (0, 2, 1)))
        d = np.sqrt(np.maximum(eigenvalues[:, ::-1], 0.0))
        U = vectors[:, :, ::-1]
        d = np.where(d <= 1e-8 * d[:, :1], 0.0, d)
    d = np.where(d <= RANK_TOLERANCE * d[:, :1], 0.0, d)
    return JacobianSVD(U, d)


def _reciprocal(values: np.ndarray) -> np.ndarray:
    """1 / values with 1 / 0 = inf (no warning, no NaN)."""
    out = np.full(values.shape, np.inf)
    np.divide(1.0, values, out=out, where=values > 0)
    return out


def inverse_max_singular(svd: JacobianSVD) -> np.ndarray:
    """e1 = 1 / d_max [rad/m], shape (N,)."""
    return _reciprocal(svd.d[:, 0])


def inverse_min_singular(svd: JacobianSVD) -> np.ndarray:
    """e2 = 1 / d_min [rad/m], shape (N,); inf at a singular configuration."""
    return _reciprocal(svd.d[:, -1])


def inverse_manipulability(svd: JacobianSVD) -> np.ndarray:
    """e3 = 1 / (d_1 d_2 ... d_m), the reciprocal of the manipulability index (eq. 10)."""
    return _reciprocal(np.prod(svd.d, axis=1))


def _unit(b: np.ndarray, m: int) -> np.ndarray:
    b = np.asarray(b, dtype=float)
    if b.shape != (m,):
        raise InvalidBasisError(f"direction b has shape {b.shape}; the task space needs ({m},)")
    norm = np.linalg.norm(b)
    if abs(norm - 1.0) > _UNIT_TOLERANCE:
        raise InvalidBasisError(
            f"direction b must have unit length (the paper's remark 1), got ||b|| = {norm:.6g}"
        )
    return b


def _inverse_map_norms(svd: JacobianSVD, vectors: np.ndarray) -> np.ndarray:
    """||D^-1 U^T t|| = ||J# t|| for each configuration and each row t of ``vectors``: (N, K)."""
    components = np.einsum("nij,ki->nkj", svd.U, vectors)  # U^T t, shape (N, K, m)
    with np.errstate(invalid="ignore", over="ignore"):
        scaled = components * _reciprocal(svd.d)[:, None, :]
    scaled[components == 0.0] = 0.0  # no motion needed along a lost direction: 0, not NaN
    with np.errstate(over="ignore"):
        return np.sqrt(np.sum(scaled * scaled, axis=2))


def directional_score(svd: JacobianSVD, b: np.ndarray) -> np.ndarray:
    """e4 = ||D^-1 U^T b|| [rad/m] for a unit direction b (eq. 15), shape (N,).

    Raises:
        InvalidBasisError: b does not have unit length or the task dimension.

    """
    b = _unit(b, svd.U.shape[1])
    return _inverse_map_norms(svd, b[None])[:, 0]


def weighted_directional_score(
    svd: JacobianSVD, directions: np.ndarray, weights: np.ndarray
) -> np.ndarray:
    """Weighted e4 = sum_i w_i ||D^-1 U^T b_i|| [rad/m], shape (N,)."""
    directions = np.atleast_2d(np.asarray(directions, dtype=float))
    weights = np.asarray(weights, dtype=float)
    for b in directions:
        _unit(b, svd.U.shape[1])
    if weights.shape != (len(directions),):
        raise InvalidBasisError(f"{len(directions)} directions but {weights.shape} weights")
    return _inverse_map_norms(svd, directions) @ weights


def predicted_length(svd: JacobianSVD, loop: XLoop, samples: int = 256) -> np.ndarray:
    """L_hat = integral over the loop of ||J# x'(s)|| ds [rad], with J fixed, shape (N,)."""
    tangents, weights = loop.quadrature(samples)
    return _inverse_map_norms(svd, tangents) @ weights


def loop_directional_score(svd: JacobianSVD, loop: XLoop) -> np.ndarray:
    """e4 for a loop: its run directions weighted by arc-length fractions.

    For a loop of straight runs this is the paper's (weighted) e4; for a curved loop
    (no straight runs) it is the same idea in the limit, L_hat / s_max.
    """
    if len(loop.directions):
        return weighted_directional_score(svd, loop.directions, loop.weights)
    return predicted_length(svd, loop) / loop.s_max


class SubspaceManipulability(NamedTuple):
    """Semi-axes (j,) of a j-dimensional sub-ellipsoid and their product."""

    semi_axes: np.ndarray
    product: float


def _check_basis(B: np.ndarray, m: int) -> np.ndarray:
    B = np.asarray(B, dtype=float)
    if B.ndim == 1:
        B = B[:, None]
    if B.ndim != 2 or B.shape[0] != m:
        raise InvalidBasisError(f"basis B has shape {B.shape}; it needs {m} rows (m x j)")
    j = B.shape[1]
    if j > m:
        raise InvalidBasisError(f"basis B has j = {j} columns but the task space has m = {m} < j")
    norms = np.linalg.norm(B, axis=0)
    if np.any(np.abs(norms - 1.0) > _UNIT_TOLERANCE):
        raise InvalidBasisError(
            "columns of B must have unit length (the paper's remark 1), "
            f"got norms {np.round(norms, 6)}"
        )
    gram = B.T @ B
    if np.abs(gram - np.eye(j)).max() > _UNIT_TOLERANCE:
        raise InvalidBasisError("columns of B must be orthonormal (the paper's remark 2)")
    return B


def _full_rank_svd(J: np.ndarray) -> JacobianSVD:
    J = np.asarray(J, dtype=float)
    if J.ndim != 2:
        raise InvalidBasisError(f"expected one (m, n) Jacobian, got shape {J.shape}")
    svd = jacobian_svd(J)
    if svd.d[0, -1] <= 1e-12 * max(svd.d[0, 0], 1.0):
        raise SingularJacobianError(
            f"the Jacobian is rank-deficient (singular values {np.round(svd.d[0], 12).tolist()}); "
            "its manipulability ellipsoid is degenerate"
        )
    return svd


def ellipsoid_section(J: np.ndarray, B: np.ndarray) -> SubspaceManipulability:
    """Section of the manipulability ellipsoid {J dq : ||dq|| <= 1} by span(B).

    Semi-axes are 1 / sqrt(eig(B^T (J J^T)^-1 B)) [m/rad]. For j = 1 the one semi-axis is
    1 / e4(b).

    Raises:
        InvalidBasisError: B is not m x j with orthonormal columns, j <= m.
        SingularJacobianError: J is rank-deficient.

    """
    svd = _full_rank_svd(J)
    B = _check_basis(B, svd.U.shape[1])
    W = (svd.U[0].T @ B) / svd.d[0][:, None]  # D^-1 U^T B
    eigenvalues = np.linalg.eigvalsh(W.T @ W)
    semi_axes = np.sort(1.0 / np.sqrt(eigenvalues))[::-1]
    return SubspaceManipulability(semi_axes, float(np.prod(semi_axes)))


def ellipsoid_projection(J: np.ndarray, B: np.ndarray) -> SubspaceManipulability:
    """The paper's sub-ellipsoid (eq. 12, 13): singular values of J_B = B^T U D.

    Geometrically the projection (shadow) of the manipulability ellipsoid on span(B). It
    equals :func:`ellipsoid_section` for B = I, and for j = 1 when b is a principal axis
    (a column of U); in general the projection is the larger.

    Raises:
        InvalidBasisError: B is not m x j with orthonormal columns, j <= m.
        SingularJacobianError: J is rank-deficient.

    """
    svd = _full_rank_svd(J)
    B = _check_basis(B, svd.U.shape[1])
    J_B = B.T @ svd.U[0] * svd.d[0][None, :]
    semi_axes = np.linalg.svd(J_B, compute_uv=False)
    return SubspaceManipulability(semi_axes, float(np.prod(semi_axes)))


def score_matrix(svd: JacobianSVD, loop: XLoop) -> np.ndarray:
    """Every :class:`Score` for each configuration, shape (N, 5), columns in member order."""
    return np.column_stack(
        [
            inverse_max_singular(svd),
            inverse_min_singular(svd),
            inverse_manipulability(svd),
            loop_directional_score(svd, loop),
            predicted_length(svd, loop),
        ]
    )
