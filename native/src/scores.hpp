// Scores of configurations from the SVD of the task Jacobian J = U D V^T, as
// rik_pin.scores.jacobian.score_matrix: e1 = 1/d_max, e2 = 1/d_min, e3 = 1/prod d,
// e4 = sum_i w_i ||D^-1 U^T b_i|| over the loop's run directions (L_hat / s_max for a loop
// without straight runs), L_hat = sum_k w_k ||D^-1 U^T t_k|| over quadrature tangents.
// Singular values <= 1e-14 d_max count as 0 (score inf); a zero component along a lost
// direction contributes 0, not NaN.
#pragma once

#include "arm.hpp"
#include "linalg.hpp"
#include "newton.hpp"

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

  /// The 5 scores from the task Jacobian J (m x nv) already computed at a finite q.
  void score_jacobian(const ScoreInputs & inputs, const Matrix & J, ScoreWork & work, double * out);

  // --- every score of one entry, every variant up to `level` (entry_scores in variants.py) ---
  //
  // level 0 (q0):   the scores at q0.
  // level 1 (0m):   and q_m = Newton from q0 to x(s_m) with anchors (q0, q0), its scores
  //                 from the Jacobian of Newton's last iteration (J(q_m), no new FK).
  // level 2 (band): and q_1 = Newton from interpolate(q0, q_m, 1/2) to x(s_m / 2) with
  //                 anchors (q0, q_m), q_2 = Newton from interpolate(q_m, q0, 1/2) to
  //                 x((s_m + s_max) / 2) with anchors (q_m, q0), and their scores.
  // A Newton run that does not converge leaves a NaN node (and NaN scores), and the band
  // nodes need a finite q_m; a non-finite q0 has NaN scores (and NaN nodes: Newton fails).
  enum class ScoreLevel : int
  {
    Q0 = 0,
    ZERO_M = 1,
    BAND = 2
  };

  struct EntryScoreJob
  {
    ScoreInputs scores;
    ScoreLevel level = ScoreLevel::Q0;
    Target target_m, target_first, target_second; // x(s_m), x(s_1), x(s_2)
    NewtonOptions newton;
    bool q_m_given = false; // q_m comes in (e.g. from solved loops); its scores need J(q_m)

    void validate(const Arm & arm) const;
  };

  /// Per-thread workspace of entry_score_row; phase seconds summed over its entries.
  struct EntryScoreWork
  {
    explicit EntryScoreWork(const Arm & arm);
    ScoreWork score;
    NewtonWork newton;
    Vector q0, q_m, start;
    double seconds[3] = {0.0, 0.0, 0.0}; // q0 scores; q_m and its scores; band nodes and theirs
  };

  /// Where one entry's results go (rows of the caller's arrays; null when not computed).
  struct EntryScoreRow
  {
    double * at_q0 = nullptr;     // 5
    double * q_m = nullptr;       // nq: in, if the job's q_m_given; out otherwise
    double * at_qm = nullptr;     // 5
    double * q_first = nullptr;   // nq
    double * q_second = nullptr;  // nq
    double * at_first = nullptr;  // 5
    double * at_second = nullptr; // 5
  };

  /// Every score of one entry q0 (nq values) for the job's level; `timed` adds the wall
  /// time of each phase to work.seconds.
  void entry_score_row(
    const Arm & arm, const EntryScoreJob & job, const double * q0, EntryScoreWork & work, const EntryScoreRow & out,
    bool timed);
} // namespace rik
