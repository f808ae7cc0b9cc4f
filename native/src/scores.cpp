#include "scores.hpp"

#include <stdexcept>

namespace rik
{
  void ScoreInputs::validate(int m) const
  {
    if ((directions.rows() > 0 && directions.cols() != m) || dweights.size() != directions.rows())
      throw std::invalid_argument("directions must be (K, m) with K weights");
    if (tangents.rows() == 0 || tangents.cols() != m || qweights.size() != tangents.rows())
      throw std::invalid_argument("tangents must be (T, m), T >= 1, with T weights");
    if (directions.rows() == 0 && !(s_max > 0))
      throw std::invalid_argument("s_max must be positive");
  }

  ScoreWork::ScoreWork(const Arm & arm)
  : kin(arm)
  , q(arm.nq)
  , J(arm.m, arm.nv)
  {
    svd.resize(arm.m, arm.nv);
  }

  namespace
  {
    double reciprocal(double value)
    {
      return value > 0 ? 1.0 / value : kInf;
    }

    /// ||D^-1 U^T t|| with 0 for a zero component along a lost direction.
    template<typename Row>
    double inverse_map_norm(const SmallMatrix & U, const WideSvd::Values & recip, const Row & t)
    {
      const Index m = U.rows(), k = U.cols();
      double scaled[kMaxTask];
      for (Index j = 0; j < k; ++j)
      {
        double component = 0.0;
        for (Index i = 0; i < m; ++i)
          component += U(i, j) * t[i];
        scaled[j] = component == 0.0 ? 0.0 : component * recip[j];
      }
      return Eigen::Map<const Eigen::VectorXd>(scaled, k).norm();
    }

    double weighted_norms(const SmallMatrix & U, const WideSvd::Values & recip, const Matrix & rows, const Vector & w)
    {
      double total = 0.0;
      for (Index r = 0; r < rows.rows(); ++r)
        total += inverse_map_norm(U, recip, rows.row(r)) * w[r];
      return total;
    }
  } // namespace

  void score_row(const Arm & arm, const ScoreInputs & inputs, const double * q, ScoreWork & work, double * out)
  {
    work.q = Eigen::Map<const Vector>(q, arm.nq);
    if (!work.q.allFinite())
    {
      for (int c = 0; c < kScoreCount; ++c)
        out[c] = kNaN;
      return;
    }
    task_jacobian(arm, work.kin, work.q, work.J);
    work.svd.compute(work.J);
    WideSvd::Values d = work.svd.singular_values();
    const Index k = d.size();
    const double d_max = d[0];
    double product = 1.0;
    work.reciprocal.resize(k);
    for (Index j = 0; j < k; ++j)
    {
      if (d[j] <= kRankTolerance * d_max)
        d[j] = 0.0;
      product *= d[j];
      work.reciprocal[j] = reciprocal(d[j]);
    }
    const SmallMatrix & U = work.svd.U();
    const double lhat = weighted_norms(U, work.reciprocal, inputs.tangents, inputs.qweights);
    out[0] = reciprocal(d[0]);
    out[1] = reciprocal(d[k - 1]);
    out[2] = reciprocal(product);
    out[3] = inputs.directions.rows() > 0
               ? weighted_norms(U, work.reciprocal, inputs.directions, inputs.dweights)
               : lhat / inputs.s_max;
    out[4] = lhat;
  }
} // namespace rik
