// SVD of a wide task Jacobian J (m x n, m <= 6) without allocation per call.
//
// One-sided (Hestenes) Jacobi on the rows of J: plane rotations from the left make the rows
// of B = G^T J mutually orthogonal, so J = U B with U = prod G orthogonal and B = D V^T:
// d_i = ||b_i||, v_i = b_i / d_i. This has the high relative accuracy of LAPACK's SVD (no
// squaring of J J^T) and gives U, d (the scores) and V (the pseudo-inverse) in one pass.
#pragma once

#include "common.hpp"

namespace rik
{
  class WideSvd
  {
  public:
    using Values = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxTask, 1>;
    using Rows = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

    /// Size the workspaces for m x n matrices, m <= 6 (call once per arm).
    void resize(Index m, Index n);

    /// Factorise J (m x n): singular values decreasing, left singular vectors, and the
    /// scaled right ones (B rows) for pseudo_inverse. k = min(m, n) values are kept.
    void compute(const Matrix & J);

    /// Singular values, decreasing (k,).
    const Values & singular_values() const
    {
      return d_;
    }
    /// Left singular vectors (m x k), column j for d_j.
    const SmallMatrix & U() const
    {
      return U_;
    }

    /// J# = V diag(d_j / (d_j^2 + damping^2) for d_j > rcond d_max, else 0) U^T, n x m
    /// (numpy.linalg.pinv for damping 0).
    void pseudo_inverse(double rcond, double damping, Matrix & out) const;

    /// Sweeps of the last compute (for tests and tuning).
    int sweeps() const
    {
      return sweeps_;
    }

  private:
    Index m_ = 0, n_ = 0;
    Rows B_;                  // m x n, rows made orthogonal: b_i = d_i v_i^T
    SmallMatrix G_;           // accumulated rotations, m x m
    Values norms_;            // ||b_i||
    Eigen::Matrix<Index, Eigen::Dynamic, 1, 0, kMaxTask, 1> order_;
    Values d_;
    SmallMatrix U_;
    int sweeps_ = 0;
  };
} // namespace rik
