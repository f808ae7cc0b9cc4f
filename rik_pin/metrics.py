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

Every batched function takes stacked Jacobians (N, m, n) and uses numpy's batched SVD.
A singular value of 0 gives an infinite score, never a NaN.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .elastic_band import BandOptions, coarse_band_steps, first_band_steps
from .errors import InvalidBasisError, SingularJacobianError, UnknownChoiceError, UnknownScoreError
from .loops import PolygonLoop, XLoop
from .robot import Arm

#: Score names, in column order of :class:`EntryScores`.
SCORES = ("e1", "e2", "e3", "e4", "lhat")
#: Score variants: at q0 alone; "0m", the mean of the values at q0 and q_m (the paper's
#: "0+m"); "band", the mean over q0, q_1, q_m, q_2, the nodes of a coarse three-step band
#: (:func:`~rik_pin.elastic_band.coarse_band_steps`), an extension of the paper's idea.
VARIANTS = ("q0", "0m", "band")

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
#: Methods of :func:`jacobian_svd`.
SVD_METHODS = ("gram", "svd")


def jacobian_svd(J: np.ndarray, method: str = "svd") -> JacobianSVD:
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
    if method == "svd":
        U, d, _ = np.linalg.svd(J, full_matrices=False)
    elif method == "gram":
        eigenvalues, vectors = np.linalg.eigh(J @ np.transpose(J, (0, 2, 1)))
        d = np.sqrt(np.maximum(eigenvalues[:, ::-1], 0.0))
        U = vectors[:, :, ::-1]
        d = np.where(d <= 1e-8 * d[:, :1], 0.0, d)
    else:
        raise UnknownChoiceError("SVD method", method, SVD_METHODS)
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


def loop_quadrature(loop: XLoop, samples: int = 256) -> tuple[np.ndarray, np.ndarray]:
    """Unit tangents t_k and arc-length weights w_k with integral g(x'(s)) ds ~ sum w_k g(t_k).

    Exact for polygons (one node per edge); the midpoint rule on ``samples`` nodes otherwise.
    """
    if isinstance(loop, PolygonLoop):
        edges = np.diff(np.vstack([loop.vertices, loop.vertices[:1]]), axis=0)
        lengths = np.linalg.norm(edges, axis=1)
        return edges / lengths[:, None], lengths
    s = (np.arange(samples) + 0.5) * loop.s_max / samples
    return loop.tangent(s), np.full(samples, loop.s_max / samples)


def predicted_length(svd: JacobianSVD, loop: XLoop, samples: int = 256) -> np.ndarray:
    """L_hat = integral over the loop of ||J# x'(s)|| ds [rad], with J fixed, shape (N,)."""
    tangents, weights = loop_quadrature(loop, samples)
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
    """All of :data:`SCORES` for each configuration, shape (N, 5)."""
    return np.column_stack(
        [
            inverse_max_singular(svd),
            inverse_min_singular(svd),
            inverse_manipulability(svd),
            loop_directional_score(svd, loop),
            predicted_length(svd, loop),
        ]
    )


def variant_scores(
    at_q0: np.ndarray, at_qm: np.ndarray, at_band: np.ndarray | None, variant: str
) -> np.ndarray:
    """Scores of one variant from those at q0, q_m and the band's half-way nodes (2, N, 5).

    ``q0``: at q0; ``0m``: (at q0 + at q_m) / 2; ``band``: the mean over q0, q_1, q_m, q_2
    (NaN when the half-way nodes were not computed).
    """
    if variant not in VARIANTS:
        raise UnknownChoiceError("score variant", variant, VARIANTS)
    if variant == "q0":
        return at_q0
    if variant == "0m":
        return 0.5 * (at_q0 + at_qm)
    if at_band is None:
        return np.full_like(at_q0, np.nan)
    return 0.25 * (at_q0 + at_band[0] + at_qm + at_band[1])


@dataclass(frozen=True)
class EntryScores:
    """Scores of N entry configurations for one loop.

    Attributes:
        q0: entry configurations (N, nq).
        q_m: their first band steps (N, nq); NaN rows where that step failed.
        at_q0: scores at q0, (N, 5), columns :data:`SCORES`.
        at_qm: scores at q_m, (N, 5); NaN where q_m is NaN.
        at_band: scores at the two half-way nodes of the coarse band, (2, N, 5); None when
            they were not computed, NaN where Newton failed.
    """

    q0: np.ndarray
    q_m: np.ndarray
    at_q0: np.ndarray
    at_qm: np.ndarray
    at_band: np.ndarray | None = None

    @property
    def mean_0m(self) -> np.ndarray:
        """The "0+m" scores: mean of the values at q0 and q_m, (N, 5)."""
        return variant_scores(self.at_q0, self.at_qm, self.at_band, "0m")

    @property
    def mean_band(self) -> np.ndarray:
        """The "band" scores: mean of the values at q0, q_1, q_m and q_2, (N, 5)."""
        return variant_scores(self.at_q0, self.at_qm, self.at_band, "band")

    def column(self, score: str, variant: str = "q0") -> np.ndarray:
        """One score of every entry (``score`` in SCORES, ``variant`` in VARIANTS)."""
        if score not in SCORES:
            raise UnknownScoreError(score, SCORES)
        return variant_scores(self.at_q0, self.at_qm, self.at_band, variant)[:, SCORES.index(score)]


def scores_at(arm: Arm, loop: XLoop, configurations: np.ndarray) -> np.ndarray:
    """All of :data:`SCORES` at stacked configurations (N, nq), shape (N, 5).

    Rows of NaN configurations are NaN.
    """
    configurations = np.atleast_2d(np.asarray(configurations, dtype=float))
    out = np.full((len(configurations), len(SCORES)), np.nan)
    finite = np.all(np.isfinite(configurations), axis=1)
    if np.any(finite):
        svd = jacobian_svd(arm.jacobian_batch(configurations[finite]))
        out[finite] = score_matrix(svd, loop)
    return out


def entry_scores(
    arm: Arm,
    loop: XLoop,
    configurations: np.ndarray,
    q_m: np.ndarray | None = None,
    options: BandOptions | None = None,
    band: bool = True,
) -> EntryScores:
    """Scores of entry configurations at q0, at q_m and at the coarse band's nodes.

    Args:
        arm: the arm.
        loop: the X-loop (its directions and tangents enter e4 and L_hat).
        configurations: entry configurations (N, nq).
        q_m: first band steps (N, nq), e.g. from solved loops' ``q_m``; computed by
            :func:`~rik_pin.elastic_band.first_band_steps` when None.
        options: :class:`~rik_pin.elastic_band.BandOptions` for the band steps.
        band: also score the coarse band's half-way nodes (the ``band`` variant).
    """
    configurations = np.atleast_2d(np.asarray(configurations, dtype=float))
    options = options or BandOptions()
    at_band = None
    if band:
        coarse = coarse_band_steps(arm, loop, configurations, options, q_m=q_m)
        q_m = coarse.q_m
        at_band = np.array(
            [scores_at(arm, loop, coarse.q_first), scores_at(arm, loop, coarse.q_second)]
        )
    elif q_m is None:
        q_m = first_band_steps(arm, loop, configurations, options)
    return EntryScores(
        q0=configurations,
        q_m=np.asarray(q_m, dtype=float),
        at_q0=scores_at(arm, loop, configurations),
        at_qm=scores_at(arm, loop, q_m),
        at_band=at_band,
    )
