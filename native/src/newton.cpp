#include "newton.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rik
{
  void NewtonOptions::validate() const
  {
    if (!(std::isfinite(tolerance) && tolerance > 0))
      throw std::invalid_argument("Newton tolerance must be positive [m]");
    if (max_iterations < 1)
      throw std::invalid_argument("Newton max_iterations must be at least 1");
    if (max_step && !(*max_step > 0))
      throw std::invalid_argument("Newton max_step must be positive [rad]");
  }

  NewtonWork::NewtonWork(const Arm & arm)
  : q(arm.nq)
  , q_next(arm.nq)
  , dq(arm.nv)
  , grad(arm.nv)
  , g(arm.nv)
  , v(arm.nv)
  , projected(arm.nv)
  , e(arm.m)
  , Jg(arm.m)
  , J(arm.m, arm.nv)
  , Jf(arm.m, arm.nv)
  , Jpinv(arm.nv, arm.m)
  , JJt(arm.m, arm.m)
  , adjugate(arm.m, arm.m)
  , frozen(arm.nv)
  {
    for (auto & a : anchor)
      a.resize(arm.nq);
    svd.resize(arm.m, arm.nv);
    blocked.reserve(arm.nv);
  }

  namespace
  {
    // Small products as plain loops, each sum in Eigen's order for these sizes (from 0,
    // index by index), so the results are Eigen's to the bit, without its dispatch on
    // dynamic sizes (a good share of a Newton step for m x n = 2 x 5).

    /// out = A x for A (r x c), column-major.
    template<typename Out, typename In>
    void times(const Matrix & A, const In & x, Out & out)
    {
      const Index r = A.rows(), c = A.cols();
      const double * a = A.data();
      for (Index i = 0; i < r; ++i)
      {
        double s = 0.0;
        for (Index k = 0; k < c; ++k)
          s += a[i + k * r] * x[k];
        out[i] = s;
      }
    }
  } // namespace

  void pseudo_inverse(const Matrix & J, double damping, NewtonWork & work, Matrix & out)
  {
    const Index m = J.rows();
    if (m == 2 || m == 3)
    {
      SmallMatrix & JJt = work.JJt;
      SmallMatrix & adj = work.adjugate;
      const Index n = J.cols();
      const double * j = J.data();
      JJt.resize(m, m);
      adj.resize(m, m);
      out.resize(n, m);
      for (Index r = 0; r < m; ++r)
        for (Index c = 0; c <= r; ++c)
        {
          double s = j[r] * j[c];
          for (Index k = 1; k < n; ++k)
            s += j[r + k * m] * j[c + k * m];
          JJt(r, c) = JJt(c, r) = s;
        }
      if (damping != 0.0)
        JJt.diagonal().array() += damping * damping;
      double trace = 0.0;
      for (Index i = 0; i < m; ++i)
        trace += JJt(i, i);
      // trace^m as newton.py's float(trace) ** m; for m = 2 the product is that same
      // correctly rounded square, without a call to pow (a few percent of a band step).
      const double scale = m == 2 ? trace * trace : std::pow(trace, static_cast<double>(m));
      double determinant;
      if (m == 2)
      {
        const double a = JJt(0, 0), b = JJt(0, 1), d = JJt(1, 1);
        determinant = a * d - b * b;
        adj << d, -b, -b, a;
      }
      else
      {
        const auto cross = [&](Index i, Index j, Index row) {
          adj(row, 0) = JJt(i, 1) * JJt(j, 2) - JJt(i, 2) * JJt(j, 1);
          adj(row, 1) = JJt(i, 2) * JJt(j, 0) - JJt(i, 0) * JJt(j, 2);
          adj(row, 2) = JJt(i, 0) * JJt(j, 1) - JJt(i, 1) * JJt(j, 0);
        };
        cross(1, 2, 0);
        cross(2, 0, 1);
        cross(0, 1, 2);
        determinant = JJt(0, 0) * adj(0, 0) + JJt(0, 1) * adj(0, 1) + JJt(0, 2) * adj(0, 2);
      }
      if (determinant > 1e-13 * scale)
      {
        adj /= determinant;
        double * o = out.data(); // out = J^T adj, (n x m)
        for (Index c = 0; c < m; ++c)
          for (Index k = 0; k < n; ++k)
          {
            double s = j[k * m] * adj(0, c);
            for (Index i = 1; i < m; ++i)
              s += j[i + k * m] * adj(i, c);
            o[k + c * n] = s;
          }
        return;
      }
    }
    // m > 3, or (near-)singular J J^T: the damped SVD pseudo-inverse, as _svd_pseudo_inverse.
    work.svd.compute(J);
    work.svd.pseudo_inverse(1e-12, damping, out);
  }

  namespace
  {
    /// Eq. (5) for one (possibly column-frozen) Jacobian; g is null without anchors.
    void null_space_step(
      const Matrix & J,
      const Matrix & J_pinv,
      const TaskVector & error,
      const Vector * g,
      double eta,
      const NewtonOptions & options,
      NewtonWork & work)
    {
      Vector & dq = work.dq;
      times(J_pinv, error, dq);
      dq *= options.xi;
      if (g)
      {
        times(J, *g, work.Jg);
        times(J_pinv, work.Jg, work.projected);
        dq -= eta * (*g - work.projected);
      }
      if (options.max_step)
      {
        const double cap = *options.max_step;
        const double norm = dq.norm();
        if (norm > cap)
          dq *= cap / std::max(norm, 1e-300);
      }
    }

    /// One step of eq. (5) with the active set of joints blocked at their limits.
    void limited_step(
      const Arm & arm,
      const Vector & q,
      const Vector * grad,
      double eta,
      const NewtonOptions & options,
      NewtonWork & work)
    {
      std::fill(work.frozen.begin(), work.frozen.end(), 0);
      bool any_frozen = false;
      for (int pass = 0; pass < arm.nv + 1; ++pass)
      {
        const Matrix * Jf = &work.J;
        if (any_frozen)
        {
          work.Jf = work.J;
          for (Index j = 0; j < arm.nv; ++j)
            if (work.frozen[j])
              work.Jf.col(j).setZero();
          Jf = &work.Jf;
        }
        const Vector * g = nullptr;
        if (grad)
        {
          work.g = *grad;
          for (Index j = 0; j < arm.nv; ++j)
            if (work.frozen[j])
              work.g[j] = 0.0;
          g = &work.g;
        }
        pseudo_inverse(*Jf, options.damping, work, work.Jpinv);
        null_space_step(*Jf, work.Jpinv, work.e, g, eta, options, work);
        if (!options.joint_limits)
          return;
        work.blocked.clear();
        arm.limits.blocked(q, work.dq, work.blocked);
        bool newly = false;
        for (const Index j : work.blocked)
          if (!work.frozen[j])
          {
            work.frozen[j] = 1;
            newly = true;
          }
        if (!newly)
          return;
        any_frozen = true;
      }
    }

    /// grad f for f(q) = sum_a ||q - a||; terms with q = a are dropped.
    void anchor_gradient(const Arm & arm, NewtonWork & work, int n_anchors)
    {
      work.grad.setZero();
      for (int a = 0; a < n_anchors; ++a)
      {
        difference(arm, work.anchor[a], work.q, work.v);
        const double norm = work.v.norm();
        if (norm > 1e-12)
          work.grad += work.v / norm;
      }
    }
  } // namespace

  NewtonResult newton_solve(
    const Arm & arm,
    ArmWork & kin,
    NewtonWork & work,
    const NewtonOptions & options,
    const Vector & q_start,
    const Target & target,
    const double * const * anchors,
    int n_anchors,
    bool kin_at_start)
  {
    if (n_anchors > kMaxAnchors)
      throw std::invalid_argument("at most 4 anchor configurations");
    for (int a = 0; a < n_anchors; ++a)
      work.anchor[a] = Eigen::Map<const Vector>(anchors[a], arm.nq);
    work.q = q_start;
    double eta = options.eta;
    double error_norm = kInf;
    for (int iteration = 0; iteration <= options.max_iterations; ++iteration)
    {
      if (iteration == 0 && kin_at_start)
      { // the same values as residual_jacobian at q_start, from the pass already in kin
        residual(arm, kin.data.oMf[arm.frame_id], target, work.e);
        task_jacobian_from_frame(arm, kin, work.J);
      }
      else
        residual_jacobian(arm, kin, work.q, target, work.e, work.J);
      error_norm = work.e.norm();
      if (error_norm < options.tolerance)
        return {true, iteration, error_norm};
      if (iteration == options.max_iterations)
        break;
      const bool use_anchors = n_anchors > 0 && eta > 0.0;
      if (use_anchors)
        anchor_gradient(arm, work, n_anchors);
      limited_step(arm, work.q, use_anchors ? &work.grad : nullptr, eta, options, work);
      if (use_anchors)
        eta *= options.eta_decay;
      if (!work.dq.allFinite())
        break;
      integrate(arm, work.q, work.dq, work.q_next);
      work.q.swap(work.q_next);
      if (options.joint_limits)
        arm.limits.clamp(work.q);
    }
    return {false, options.max_iterations, error_norm};
  }
} // namespace rik
