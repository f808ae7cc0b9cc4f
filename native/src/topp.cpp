// TOPP-RA on the periodic spline: see topp.hpp.
#include "topp.hpp"

#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include <algorithm>
#include <cmath>
#include <memory>

namespace rik
{
  void CubicView::eval(double s, int & segment, double * p, double * dp, double * ddp) const
  {
    int k = std::clamp(segment, 0, K - 2);
    if (!(s >= breaks[k] && s <= breaks[k + 1]))
    {
      k = static_cast<int>(std::upper_bound(breaks, breaks + K, s) - breaks) - 1;
      k = std::clamp(k, 0, K - 2);
    }
    segment = k;
    const double h = s - breaks[k];
    const std::size_t stride = static_cast<std::size_t>(K - 1) * static_cast<std::size_t>(nv);
    const double * c0 = coef + static_cast<std::size_t>(k) * static_cast<std::size_t>(nv);
    for (int j = 0; j < nv; ++j)
    {
      const double a = c0[j], b = c0[stride + j], c = c0[2 * stride + j], d = c0[3 * stride + j];
      if (p)
        p[j] = ((a * h + b) * h + c) * h + d;
      if (dp)
        dp[j] = (3.0 * a * h + 2.0 * b) * h + c;
      if (ddp)
        ddp[j] = 6.0 * a * h + 2.0 * b;
    }
  }

  /// low(x) <= up(x) as a bound on x.
  void stage_bound(const StageLine & low, const StageLine & up, double & lo, double & hi, bool & empty)
  {
    const double c = low.slope - up.slope, r = up.offset - low.offset;
    if (c > 0)
      hi = std::min(hi, r / c);
    else if (c < 0)
      lo = std::max(lo, r / c);
    else if (r < -1e-12 * (std::abs(up.offset) + std::abs(low.offset)))
      empty = true;
  }

  /// The x range [lo, hi] (narrowed) where max_a L_a(x) <= min_b U_b(x). That gap is
  /// concave in x, so Newton's steps on it from the right (from hi) and from the left
  /// (from lo) reach its roots monotonically, each step the crossing of the lines active
  /// at the point (the pair that binds in the pairwise projection); O(lines) per step
  /// instead of O(lines^2). Pairwise where hi is unbounded.
  void stage_range(const StageLine * L, int nl, const StageLine * U, int nu, double & lo, double & hi, bool & empty)
  {
    if (nl == 0 || nu == 0)
      return;
    if (!(hi < kInf))
    {
      for (int a = 0; a < nl; ++a)
        for (int b = 0; b < nu; ++b)
          stage_bound(L[a], U[b], lo, hi, empty);
      return;
    }
    // the lines active at x (largest lower, smallest upper) and their gap
    auto active = [&](double x, int & a, int & b, double & gap) {
      a = 0;
      b = 0;
      double la = L[0].slope * x + L[0].offset, ub = U[0].slope * x + U[0].offset;
      for (int k = 1; k < nl; ++k)
      {
        const double v = L[k].slope * x + L[k].offset;
        if (v > la)
        {
          la = v;
          a = k;
        }
      }
      for (int k = 1; k < nu; ++k)
      {
        const double v = U[k].slope * x + U[k].offset;
        if (v < ub)
        {
          ub = v;
          b = k;
        }
      }
      gap = ub - la;
      return gap >= -1e-12 * (std::abs(ub) + std::abs(la));
    };
    for (int side = 0; side < 2; ++side)
    {
      double x = side == 0 ? hi : lo;
      for (int step = 0; step < 64; ++step)
      {
        int a, b;
        double gap;
        if (active(x, a, b, gap))
          break;
        const double c = L[a].slope - U[b].slope, r = U[b].offset - L[a].offset;
        if (side == 0 ? !(c > 0) : !(c < 0))
        { // the gap only falls towards the other side: no x at all
          empty = true;
          return;
        }
        const double next = r / c;
        if (side == 0 ? !(next < x) : !(next > x))
          break; // rounding: no progress
        x = next;
        if (side == 0 ? x < lo : x > hi)
          break; // crossed the other bound: the stage is empty, project() says so
      }
      (side == 0 ? hi : lo) = x;
      if (lo > hi)
        return;
    }
  }

  namespace
  {
    using Line = StageLine;

    class Topp
    {
    public:
      Topp(
        const CubicView & spline, const Vector & v_max, const Vector & a_max, const Vector * tau, const Arm * arm,
        const ToppOptions & options)
      : sp(spline)
      , vmax(v_max)
      , amax(a_max)
      , tau(tau)
      , arm(arm)
      , opt(options)
      , nv(spline.nv)
      , torque(tau != nullptr)
      , rows(2 * nv * (torque ? 2 : 1) + 1)
      {
        p.resize(nv);
        ivmax = vmax.cwiseInverse();
        iamax = amax.cwiseInverse();
        if (torque)
          itau = tau->cwiseInverse();
        dpv.resize(nv);
        for (std::vector<double> * f : {&ft, &fv, &fa})
          f->resize(static_cast<std::size_t>(std::max(opt.check_points, 1) + 1));
        ddpv.resize(nv);
        if (torque)
        {
          data = std::make_unique<pinocchio::Data>(arm->model);
          neutral = pinocchio::neutral(arm->model);
          q.resize(arm->nq);
          g.resize(nv);
          zero = Vector::Zero(nv);
          vt.resize(nv);
          at.resize(nv);
        }
      }

      ToppResult run(const std::vector<double> & grid0)
      {
        ToppResult out;
        s = grid0;
        gamma.assign(s.size() - 1, 1.0 - opt.margin);
        active_len.assign(static_cast<std::size_t>(3 * nv), 0.0);
        active_first.assign(static_cast<std::size_t>(3 * nv), kNaN);
        active_last.assign(static_cast<std::size_t>(3 * nv), kNaN);
        points();
        if (gravity_check(out))
          return out;
        for (bool all = true;; all = false)
        {
          stages(all);
          if (!solve(out))
            return out;
          const bool ok = check(out);
          if (ok)
            break;
          if (out.tightenings < opt.max_tightenings)
          {
            for (std::size_t i = 0; i < ratio.size(); ++i)
              if (ratio[i] > 1.0 - opt.margin_check)
              {
                gamma[i] /= ratio[i] / (1.0 - opt.margin_check) * (1.0 + opt.margin_check);
                dirty[i] = 1;
              }
            ++out.tightenings;
          }
          else
          {
            out.status = ToppStatus::CHECK_CAP;
            break;
          }
        }
        finish(out);
        return out;
      }

    private:
      const CubicView & sp;
      const Vector &vmax, &amax;
      const Vector * tau;
      const Arm * arm;
      const ToppOptions & opt;
      const int nv;
      const bool torque;
      const int rows;

      std::unique_ptr<pinocchio::Data> data;
      Vector neutral, q, g, zero, p, dpv, ddpv, vt, at;
      Vector ivmax, iamax, itau; // reciprocal limits (the check multiplies)
      std::vector<double> ft, fv, fa; // fast_check: t, velocity and acceleration ratio per point

      std::vector<double> s, gamma;
      Matrix dp, ddp, A, B, C;  // nv x (N + 1)
      std::vector<double> xmax; // velocity bound of each gridpoint (gamma 1)
      std::vector<Line> lower, upper;
      std::vector<int> n_lower, n_upper;
      std::vector<double> xl, xh; // x range of each stage without the reach constraint
      std::vector<double> klo, khi, x;
      std::vector<double> ratio;
      // The check's cache: the ratio of a segment depends only on its x ends, so a segment
      // whose ends are unchanged since the last check keeps its ratio (bitwise the same).
      std::vector<double> checked_x;
      bool check_valid = false;
      // The backward pass's cache: K_i depends on K_N and the stages i..N-1 only, so a pass
      // to the same end after stages <= changed_top changed restarts at changed_top.
      long changed_top = -1;
      double k_end = kNaN;
      bool k_valid = false;
      double last_seam = 0.0; // continuous: the last seam_search result (0: none)
      std::vector<char> dirty;
      std::vector<double> active_len, active_first, active_last;

      std::size_t n() const { return s.size(); }

      void configuration(const double * pv)
      {
        pinocchio::integrate(arm->model, neutral, Eigen::Map<const Vector>(pv, nv), q);
      }

      /// q', q'', the velocity bound (and A, B, C) at every gridpoint.
      void points()
      {
        const Index N1 = static_cast<Index>(n());
        dp.resize(nv, N1);
        ddp.resize(nv, N1);
        xmax.resize(n());
        if (torque)
        {
          A.resize(nv, N1);
          B.resize(nv, N1);
          C.resize(nv, N1);
        }
        check_valid = false;
        k_valid = false;
        last_seam = 0.0;
        int seg = 0;
        for (Index i = 0; i < N1; ++i)
        {
          sp.eval(s[static_cast<std::size_t>(i)], seg, p.data(), dp.col(i).data(), ddp.col(i).data());
          double top = kInf;
          for (int j = 0; j < nv; ++j)
          {
            const double d = std::abs(dp(j, i));
            if (d > 0)
              top = std::min(top, (vmax[j] / d) * (vmax[j] / d));
          }
          xmax[static_cast<std::size_t>(i)] = top;
          if (torque)
          {
            configuration(p.data());
            g = pinocchio::rnea(arm->model, *data, q, zero, zero);
            C.col(i) = g;
            vt = dp.col(i);
            at = ddp.col(i);
            A.col(i) = pinocchio::rnea(arm->model, *data, q, zero, vt) - g;
            B.col(i) = pinocchio::rnea(arm->model, *data, q, vt, at) - g;
          }
        }
      }

      bool gravity_check(ToppResult & out)
      {
        if (!torque)
          return false;
        double worst = 1.0;
        for (Index i = 0; i < static_cast<Index>(n()); ++i)
          for (int j = 0; j < nv; ++j)
          {
            const double r = std::abs(C(j, i)) / (*tau)[j];
            if (r > worst)
            {
              worst = r;
              out.status = ToppStatus::GRAVITY;
              out.fail_kind = LimitKind::TORQUE;
              out.fail_joint = j;
              out.fail_s = s[static_cast<std::size_t>(i)];
              out.fail_value = std::abs(C(j, i));
            }
          }
        return out.status == ToppStatus::GRAVITY;
      }

      void add_row(std::size_t i, double a, double b, double lo, double hi, bool & empty)
      {
        const double scale = std::abs(a) + std::abs(b);
        Line * L = lower.data() + i * static_cast<std::size_t>(rows);
        Line * U = upper.data() + i * static_cast<std::size_t>(rows);
        int & nl = n_lower[i];
        int & nu = n_upper[i];
        if (std::abs(a) <= 1e-13 * scale || a == 0.0)
        { // b x in [lo, hi]
          if (b > 0)
          {
            xh[i] = std::min(xh[i], hi / b);
            xl[i] = std::max(xl[i], lo / b);
          }
          else if (b < 0)
          {
            xh[i] = std::min(xh[i], lo / b);
            xl[i] = std::max(xl[i], hi / b);
          }
          else if (lo > 0 || hi < 0)
            empty = true;
          return;
        }
        const double slope = -b / a;
        if (a > 0)
        {
          if (lo > -kInf)
            L[nl++] = {slope, lo / a};
          if (hi < kInf)
            U[nu++] = {slope, hi / a};
        }
        else
        {
          if (hi < kInf)
            L[nl++] = {slope, hi / a};
          if (lo > -kInf)
            U[nu++] = {slope, lo / a};
        }
      }

      /// The rows of every stage (all, or those whose limits were tightened) as lines in x,
      /// and the x range their pairs leave.
      void stages(bool all)
      {
        const std::size_t N = n() - 1;
        if (all)
        {
          lower.resize(N * static_cast<std::size_t>(rows));
          upper.resize(N * static_cast<std::size_t>(rows));
          n_lower.resize(N);
          n_upper.resize(N);
          xl.resize(N);
          xh.resize(N);
          dirty.assign(N, 1);
        }
        for (std::size_t i = 0; i < N; ++i)
        {
          if (!dirty[i])
            continue;
          dirty[i] = 0;
          changed_top = std::max(changed_top, static_cast<long>(i));
          n_lower[i] = n_upper[i] = 0;
          xl[i] = 0.0;
          xh[i] = kInf;
          const Index a0 = static_cast<Index>(i), a1 = a0 + 1;
          const double d2 = 2.0 * (s[i + 1] - s[i]);
          const double gm = gamma[i];
          bool empty = false;
          xh[i] = gm * gm * xmax[i];
          if (xmax[i + 1] < kInf)
            add_row(i, d2, 1.0, -kInf, gm * gm * xmax[i + 1], empty);
          for (int j = 0; j < nv; ++j)
          {
            const double am = gm * amax[j];
            add_row(i, dp(j, a0), ddp(j, a0), -am, am, empty);
            add_row(i, dp(j, a1) + d2 * ddp(j, a1), ddp(j, a1), -am, am, empty);
            if (torque)
            {
              const double tm = gm * (*tau)[j];
              add_row(i, A(j, a0), B(j, a0), -tm - C(j, a0), tm - C(j, a0), empty);
              add_row(i, A(j, a1) + d2 * B(j, a1), B(j, a1), -tm - C(j, a1), tm - C(j, a1), empty);
            }
          }
          const Line * L = lower.data() + i * static_cast<std::size_t>(rows);
          const Line * U = upper.data() + i * static_cast<std::size_t>(rows);
          double lo = xl[i], hi = xh[i];
          if (!empty)
            stage_range(L, n_lower[i], U, n_upper[i], lo, hi, empty);
          if (empty)
            lo = kInf; // the stage is infeasible whatever the reach
          xl[i] = lo;
          xh[i] = hi;
        }
        klo.resize(n());
        khi.resize(n());
        x.resize(n());
      }

      /// K_i from K_i+1 (false: empty).
      bool project(std::size_t i)
      {
        const double d2 = 2.0 * (s[i + 1] - s[i]);
        const Line reach_low{-1.0 / d2, klo[i + 1] / d2}, reach_up{-1.0 / d2, khi[i + 1] / d2};
        double lo = xl[i], hi = xh[i];
        bool empty = false;
        const Line * L = lower.data() + i * static_cast<std::size_t>(rows);
        const Line * U = upper.data() + i * static_cast<std::size_t>(rows);
        for (int a = 0; a < n_lower[i]; ++a)
          stage_bound(L[a], reach_up, lo, hi, empty);
        for (int b = 0; b < n_upper[i]; ++b)
          stage_bound(reach_low, U[b], lo, hi, empty);
        stage_bound(reach_low, reach_up, lo, hi, empty);
        lo = std::max(lo, 0.0);
        if (empty || !(lo <= hi + 1e-12 * std::max(1.0, std::abs(hi))))
          return false;
        klo[i] = std::min(lo, hi);
        khi[i] = hi;
        return true;
      }

      /// Backward pass to x_N in [end, end]: -1, or the stage whose set is empty.
      long backward(double end, ToppResult & out)
      {
        ++out.backward_passes;
        const std::size_t N = n() - 1;
        std::size_t start = N; // project stages start - 1 down to 0
        if (k_valid && end == k_end)
          start = static_cast<std::size_t>(changed_top + 1);
        klo[N] = khi[N] = end;
        for (std::size_t i = start; i-- > 0;)
          if (!project(i))
          {
            k_valid = false;
            return static_cast<long>(i);
          }
        k_valid = true;
        k_end = end;
        changed_top = -1;
        return -1;
      }

      bool contains0(double value) const
      {
        const double tol = 1e-9 * std::max(value, 1e-12);
        return klo[0] <= value + tol && value <= khi[0] + tol;
      }

      void forward(double start)
      {
        const std::size_t N = n() - 1;
        x[0] = std::clamp(start, klo[0], khi[0]);
        for (std::size_t i = 0; i < N; ++i)
        {
          const double d2 = 2.0 * (s[i + 1] - s[i]);
          double u = (khi[i + 1] - x[i]) / d2;
          const Line * U = upper.data() + i * static_cast<std::size_t>(rows);
          for (int b = 0; b < n_upper[i]; ++b)
            u = std::min(u, U[b].slope * x[i] + U[b].offset);
          x[i + 1] = std::max(std::clamp(x[i] + d2 * u, klo[i + 1], khi[i + 1]), 0.0);
        }
      }

      bool solve(ToppResult & out)
      {
        const std::size_t N = n() - 1;
        double seam = 0.0;
        long failed = backward(0.0, out);
        const bool stop_ok = failed < 0 && contains0(0.0);
        if (opt.continuous)
        {
          const double top = std::min(xh[0], gamma[N - 1] * gamma[N - 1] * xmax[N]);
          if (top > 0 && top < kInf && backward(top, out) < 0 && contains0(top))
            seam = std::sqrt(top);
          else if (stop_ok && top > 0 && top < kInf)
            seam = seam_search(std::sqrt(top), out);
          if (seam > 0)
            failed = backward(seam * seam, out);
          else
            failed = backward(0.0, out);
        }
        if (failed >= 0 || !contains0(seam * seam))
        {
          out.status = ToppStatus::INFEASIBLE;
          out.fail_s = failed >= 0 ? s[static_cast<std::size_t>(failed)] : s[0];
          return false;
        }
        forward(seam * seam);
        x[N] = seam * seam;
        if (opt.continuous)
          x[0] = seam * seam;
        return true;
      }

      /// The largest seam speed v (x_0 = x_N = v^2, v in K_0 computed with K_N = [v^2, v^2])
      /// within seam_tolerance (relative), below `top` (infeasible), above 0 (feasible).
      /// A bracket [lo, hi] (lo feasible, hi not) shrunk at the secant (or fixed-point) step on
      /// g (from the last passes, when they have one), kept a quarter tolerance inside the
      /// bracket so that it closes, else (no step, or a step outside) at its middle. Between reruns the limits
      /// only tighten, so the seam only falls: the last seam is tried first, then galloping down from it.
      double seam_search(double top, ToppResult & out)
      {
        const double tol = opt.seam_tolerance;
        double lo = 0.0, hi = top;
        // g(v) = sqrt(max K_0(v^2)) - v (NaN where the pass fails or min K_0 > v^2): the seam
        // is its root; the step is the secant of the last two g (else the fixed point v + g).
        double v0 = kNaN, g0 = kNaN, v1 = kNaN, g1 = kNaN;
        auto feasible = [&](double v) {
          const bool passed = backward(v * v, out) < 0;
          const bool below = passed && klo[0] <= v * v * (1.0 + 1e-9) + 1e-12;
          v0 = v1;
          g0 = g1;
          v1 = v;
          g1 = below ? std::sqrt(std::max(khi[0], 0.0)) - v : kNaN;
          return passed && contains0(v * v);
        };
        if (last_seam > 0 && last_seam < hi)
        {
          if (feasible(last_seam))
            return last_seam; // the last bracket's top is still infeasible
          hi = last_seam;
          // the seam fell a little, as a rule: gallop down from the last one
          for (double drop = 2.0 * tol; drop < 0.5; drop *= 4.0)
          {
            const double c = last_seam * (1.0 - drop);
            if (feasible(c))
            {
              lo = c;
              break;
            }
            hi = c;
          }
        }
        for (int iteration = 0; iteration < 200 && hi - lo > tol * hi; ++iteration)
        {
          const double pad = 0.25 * tol * hi;
          double c = 0.5 * (lo + hi);
          if (std::isfinite(g1) && lo + pad < hi - pad)
          {
            double step = v1 + g1;
            if (std::isfinite(g0) && g0 != g1)
              step = v1 - g1 * (v1 - v0) / (g1 - g0);
            // a step outside the bracket says K_0 does not bind (the end does): bisect
            if (step > lo && step < hi)
              c = std::clamp(step, lo + pad, hi - pad);
          }
          if (feasible(c))
            lo = c;
          else
            hi = c;
        }
        last_seam = lo;
        return lo;
      }

      /// Limit ratios on the check points of every segment (against the untightened limits).
      bool check(ToppResult & out)
      {
        const std::size_t N = n() - 1;
        if (!check_valid)
        {
          ratio.assign(N, 0.0);
          checked_x.assign(N + 1, kNaN);
        }
        const int parts = std::max(opt.check_points, 1);
        bool ok = true;
        int seg = 0;
        out.max_ratio = 0.0;
        for (std::size_t i = 0; i < N; ++i)
        {
          if (check_valid && x[i] == checked_x[i] && x[i + 1] == checked_x[i + 1])
          {
            out.max_ratio = std::max(out.max_ratio, ratio[i]);
            if (ratio[i] > 1.0 - opt.margin_check)
              ok = false;
            continue;
          }
          ratio[i] = 0.0;
          const double h = s[i + 1] - s[i];
          const double u = (x[i + 1] - x[i]) / (2.0 * h);
          const bool fast = !torque && fast_check(i, h, u, parts, seg);
          for (int k = 0; !fast && k <= parts; ++k)
          {
            const double t = h * k / parts;
            const double xx = std::max(x[i] + 2.0 * u * t, 0.0), sd = std::sqrt(xx);
            const double ss = s[i] + t;
            sp.eval(ss, seg, torque ? p.data() : nullptr, dpv.data(), ddpv.data());
            double rv = 0.0, r = 0.0;
            for (int j = 0; j < nv; ++j)
            {
              rv = std::max(rv, std::abs(dpv[j]) * ivmax[j]);
              r = std::max(r, std::abs(ddpv[j] * xx + dpv[j] * u) * iamax[j]);
            }
            r = std::max(r, rv * sd);
            if (torque)
            {
              configuration(p.data());
              vt.noalias() = dpv * sd;
              at.noalias() = ddpv * xx + dpv * u;
              const Vector & t_j = pinocchio::rnea(arm->model, *data, q, vt, at);
              for (int j = 0; j < nv; ++j)
                r = std::max(r, std::abs(t_j[j]) * itau[j]);
            }
            if (r > ratio[i])
            {
              ratio[i] = r;
            }
          }
          out.max_ratio = std::max(out.max_ratio, ratio[i]);
          if (ratio[i] > 1.0 - opt.margin_check)
            ok = false;
        }
        checked_x.assign(x.begin(), x.end());
        check_valid = true;
        return ok;
      }

      /// check() of segment i without torque: inside one spline segment, with t = s - s_i,
      /// q'_j = P + D t + 3 a t^2, q''_j = D + 6 a t and x = x_i + 2 u t, the acceleration
      /// q''_j x + q'_j u = (D x_i + P u) + (6 a x_i + 3 D u) t + 15 a u t^2 is a quadratic
      /// in t: the same check points, a few multiply-adds each. False: the segment crosses a
      /// spline break (the general loop then).
      bool fast_check(std::size_t i, double h, double u, int parts, int & seg)
      {
        const double mid = s[i] + 0.5 * h;
        int k = std::clamp(seg, 0, sp.K - 2);
        if (!(mid >= sp.breaks[k] && mid <= sp.breaks[k + 1]))
          k = std::clamp(static_cast<int>(std::upper_bound(sp.breaks, sp.breaks + sp.K, mid) - sp.breaks) - 1, 0, sp.K - 2);
        seg = k;
        const double b0 = sp.breaks[k], b1 = sp.breaks[k + 1], slack = 1e-12 * (std::abs(b0) + std::abs(b1) + 1.0);
        if (s[i] < b0 - slack || s[i + 1] > b1 + slack)
          return false;
        const double H = s[i] - b0, xi = x[i];
        const std::size_t stride = static_cast<std::size_t>(sp.K - 1) * static_cast<std::size_t>(nv);
        const double * c0 = sp.coef + static_cast<std::size_t>(k) * static_cast<std::size_t>(nv);
        const int M = parts + 1;
        double * tm = ft.data();
        double * rv = fv.data();
        double * ra = fa.data();
        for (int m = 0; m < M; ++m)
        {
          tm[m] = h * m / parts;
          rv[m] = ra[m] = 0.0;
        }
        // joints outside, the points inside: independent lanes, no max chain across joints
        for (int j = 0; j < nv; ++j)
        {
          const double a = c0[j], b = c0[stride + j], c = c0[2 * stride + j];
          const double P = (3.0 * a * H + 2.0 * b) * H + c, D = 6.0 * a * H + 2.0 * b;
          const double va = ivmax[j], aa = iamax[j];
          const double v0 = P * va, v1 = D * va, v2 = 3.0 * a * va;
          const double a0 = (D * xi + P * u) * aa, a1 = (6.0 * a * xi + 3.0 * D * u) * aa, a2 = 15.0 * a * u * aa;
          for (int m = 0; m < M; ++m)
          {
            const double t = tm[m];
            rv[m] = std::max(rv[m], std::abs((v2 * t + v1) * t + v0));
            ra[m] = std::max(ra[m], std::abs((a2 * t + a1) * t + a0));
          }
        }
        double best = 0.0;
        for (int m = 0; m < M; ++m)
          best = std::max(best, std::max(ra[m], rv[m] * std::sqrt(std::max(xi + 2.0 * u * tm[m], 0.0))));
        ratio[i] = best;
        return true;
      }

      /// Duration, path speeds and the active constraints of the final profile.
      void finish(ToppResult & out)
      {
        const std::size_t N = n() - 1;
        out.grid = s;
        out.sd.resize(n());
        double T = 0.0;
        for (std::size_t i = 0; i <= N; ++i)
          out.sd[i] = std::sqrt(std::max(x[i], 0.0));
        for (std::size_t i = 0; i < N; ++i)
          T += 2.0 * (s[i + 1] - s[i]) / (out.sd[i] + out.sd[i + 1]);
        out.duration = T;
        out.seam_speed = out.sd[0];
        const double near = 1.0 - opt.active_tolerance;
        for (std::size_t i = 0; i <= N; ++i)
        {
          const double weight = 0.5 * ((i > 0 ? s[i] - s[i - 1] : 0.0) + (i < N ? s[i + 1] - s[i] : 0.0));
          const Index c = static_cast<Index>(i);
          for (int side = 0; side < 2; ++side)
          {
            const std::size_t stage = side == 0 ? (i > 0 ? i - 1 : 0) : std::min(i, N - 1);
            const double gm = gamma[stage];
            const double u = (x[stage + 1] - x[stage]) / (2.0 * (s[stage + 1] - s[stage]));
            for (int j = 0; j < nv; ++j)
            {
              double r[3] = {
                std::abs(dp(j, c)) * out.sd[i] / (gm * vmax[j]), std::abs(dp(j, c) * u + ddp(j, c) * x[i]) / (gm * amax[j]),
                torque ? std::abs(A(j, c) * u + B(j, c) * x[i] + C(j, c)) / (gm * (*tau)[j]) : 0.0};
              for (int kind = 0; kind < 3; ++kind)
              {
                const std::size_t k = static_cast<std::size_t>(kind * nv + j);
                if (r[kind] < near || (side == 1 && active_last[k] == s[i]))
                  continue;
                if (std::isnan(active_first[k]))
                  active_first[k] = s[i];
                active_last[k] = s[i];
                active_len[k] += weight;
              }
            }
          }
        }
        for (int kind = 0; kind < 3; ++kind)
          for (int j = 0; j < nv; ++j)
          {
            const std::size_t k = static_cast<std::size_t>(kind * nv + j);
            if (active_len[k] > 0 || !std::isnan(active_first[k]))
              out.active.push_back({static_cast<LimitKind>(kind), j, active_first[k], active_last[k], active_len[k]});
          }
        std::stable_sort(out.active.begin(), out.active.end(), [](const ToppActive & a, const ToppActive & b) {
          return a.length > b.length;
        });
      }
    };
  } // namespace

  ToppResult topp(
    const CubicView & spline, const std::vector<double> & grid, const Vector & v_max, const Vector & a_max,
    const Vector * tau, const Arm * arm, const ToppOptions & options)
  {
    Topp solver(spline, v_max, a_max, tau, arm, options);
    return solver.run(grid);
  }
} // namespace rik
