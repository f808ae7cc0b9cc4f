#include "scores.hpp"

#include <chrono>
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
    score_jacobian(inputs, work.J, work, out);
  }

  void score_jacobian(const ScoreInputs & inputs, const Matrix & J, ScoreWork & work, double * out)
  {
    work.svd.compute(J);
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

  void EntryScoreJob::validate(const Arm & arm) const
  {
    scores.validate(arm.m);
    if (level != ScoreLevel::Q0)
    {
      newton.validate();
      const Index t = arm.target_size;
      if (target_m.size() != t || (level == ScoreLevel::BAND && (target_first.size() != t || target_second.size() != t)))
        throw std::invalid_argument("the band targets must have target_size values");
    }
  }

  EntryScoreWork::EntryScoreWork(const Arm & arm)
  : score(arm)
  , newton(arm)
  , q0(arm.nq)
  , q_m(arm.nq)
  , start(arm.nq)
  {
  }

  namespace
  {
    using Clock = std::chrono::steady_clock;

    void fill_nan(double * out, Index count)
    {
      for (Index c = 0; c < count; ++c)
        out[c] = kNaN;
    }

    /// Newton from work.start towards target with anchors (a, b); the node and its scores
    /// (from the Jacobian of the last iteration, at the node itself), NaN if not converged.
    void band_node(
      const Arm & arm, const EntryScoreJob & job, const Target & target, const Vector & a, const Vector & b,
      EntryScoreWork & work, double * q_out, double * scores_out, bool kin_at_start = false)
    {
      const double * anchors[2] = {a.data(), b.data()};
      const NewtonResult result = newton_solve(
        arm, work.score.kin, work.newton, job.newton, work.start, target, anchors, 2, kin_at_start);
      if (!result.converged)
      {
        fill_nan(q_out, arm.nq);
        fill_nan(scores_out, kScoreCount);
        return;
      }
      Eigen::Map<Vector>(q_out, arm.nq) = work.newton.q;
      score_jacobian(job.scores, work.newton.J, work.score, scores_out);
    }
  } // namespace

  void entry_score_row(
    const Arm & arm, const EntryScoreJob & job, const double * q0, EntryScoreWork & work, const EntryScoreRow & out,
    bool timed)
  {
    Clock::time_point begin, end;
    if (timed)
      begin = Clock::now();
    score_row(arm, job.scores, q0, work.score, out.at_q0);
    if (job.level == ScoreLevel::Q0)
      return;
    if (timed)
    {
      end = Clock::now();
      work.seconds[0] += std::chrono::duration<double>(end - begin).count();
      begin = end;
    }
    work.q0 = Eigen::Map<const Vector>(q0, arm.nq);
    if (job.q_m_given)
    {
      work.q_m = Eigen::Map<const Vector>(out.q_m, arm.nq);
      score_row(arm, job.scores, out.q_m, work.score, out.at_qm);
    }
    else
    {
      work.start = work.q0;
      // the scores at q0 left J(q0)'s pass in the kinematics workspace: Newton starts on it
      band_node(arm, job, job.target_m, work.q0, work.q0, work, out.q_m, out.at_qm, work.q0.allFinite());
      work.q_m = Eigen::Map<const Vector>(out.q_m, arm.nq);
    }
    if (timed)
    {
      end = Clock::now();
      work.seconds[1] += std::chrono::duration<double>(end - begin).count();
      begin = end;
    }
    if (job.level != ScoreLevel::BAND)
      return;
    if (!work.q_m.allFinite())
    {
      fill_nan(out.q_first, arm.nq);
      fill_nan(out.q_second, arm.nq);
      fill_nan(out.at_first, kScoreCount);
      fill_nan(out.at_second, kScoreCount);
    }
    else
    {
      interpolate(arm, work.q0, work.q_m, 0.5, work.start);
      band_node(arm, job, job.target_first, work.q0, work.q_m, work, out.q_first, out.at_first);
      interpolate(arm, work.q_m, work.q0, 0.5, work.start);
      band_node(arm, job, job.target_second, work.q_m, work.q0, work, out.q_second, out.at_second);
    }
    if (timed)
      work.seconds[2] += std::chrono::duration<double>(Clock::now() - begin).count();
  }
} // namespace rik
