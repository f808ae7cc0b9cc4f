// Scores of configurations from the SVD of the task Jacobian J = U D V^T, as
// rik_pin.scores.jacobian.score_matrix: e1 = 1/d_max, e2 = 1/d_min, e3 = 1/prod d,
// e4 = sum_i w_i ||D^-1 U^T b_i|| over the loop's run directions (L_hat / s_max for a loop
// without straight runs), L_hat = sum_k w_k ||D^-1 U^T t_k|| over quadrature tangents.
// Singular values <= 1e-14 d_max count as 0 (score inf); a zero component along a lost
// direction contributes 0, not NaN.
#pragma once

#include "arm.hpp"
#include "linalg.hpp"

namespace rik
{
  constexpr double kRankTolerance = 1e-14;
  constexpr int kScoreCount = 5;

  struct ScoreInputs
  {
    Matrix directions;   // (K, m) unit run directions b_i
    Vector dweights;     // (K,)
    Matrix tangents;     // (T, m) quadrature tangents t_k
    Vector qweights;     // (T,) [m]
    double s_max = 1.0;  // for e4 of a loop without straight runs

    void validate(int m) const;
  };

  struct ScoreWork
  {
    explicit ScoreWork(const Arm & arm);
    ArmWork kin;
    Vector q;
    Matrix J;
    WideSvd svd;
    WideSvd::Values reciprocal;
  };

  /// The 5 scores at q (nq values) into out[0..4]; NaN if q is not finite.
  void score_row(const Arm & arm, const ScoreInputs & inputs, const double * q, ScoreWork & work, double * out);
} // namespace rik
