// The periodic cubic spline refinement (spline.hpp). Built with -ffp-contract=off: the slope
// solve, the coefficients and the evaluation follow scipy's / numpy's operations one by one,
// so the errors (and the nodes picked on a rounding-level tie) are the Python path's.
#include "spline.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace rik
{
  namespace
  {
    // LAPACK dgtsv (reference algorithm, partial pivoting) for one right-hand side:
    // dl (n-1), d (n), du (n-1) are overwritten, b becomes the solution.
    void gtsv(std::vector<double> & dl, std::vector<double> & d, std::vector<double> & du, double * b, int n, int stride)
    {
      auto B = [&](int i) -> double & { return b[static_cast<std::ptrdiff_t>(i) * stride]; };
      for (int i = 0; i < n - 2; ++i)
      {
        if (std::abs(d[i]) >= std::abs(dl[i]))
        {
          const double fact = dl[i] / d[i];
          d[i + 1] = d[i + 1] - fact * du[i];
          B(i + 1) = B(i + 1) - fact * B(i);
          dl[i] = 0.0;
        }
        else
        {
          const double fact = d[i] / dl[i];
          d[i] = dl[i];
          double temp = d[i + 1];
          d[i + 1] = du[i] - fact * temp;
          dl[i] = du[i + 1];
          du[i + 1] = -fact * dl[i];
          du[i] = temp;
          temp = B(i);
          B(i) = B(i + 1);
          B(i + 1) = temp - fact * B(i + 1);
        }
      }
      if (n > 1)
      {
        const int i = n - 2;
        if (std::abs(d[i]) >= std::abs(dl[i]))
        {
          const double fact = dl[i] / d[i];
          d[i + 1] = d[i + 1] - fact * du[i];
          B(i + 1) = B(i + 1) - fact * B(i);
        }
        else
        {
          const double fact = d[i] / dl[i];
          d[i] = dl[i];
          const double temp = d[i + 1];
          d[i + 1] = du[i] - fact * temp;
          du[i] = temp;
          const double tb = B(i);
          B(i) = B(i + 1);
          B(i + 1) = tb - fact * B(i + 1);
        }
      }
      B(n - 1) = B(n - 1) / d[n - 1];
      if (n > 1)
        B(n - 2) = (B(n - 2) - du[n - 2] * B(n - 1)) / d[n - 2];
      for (int i = n - 3; i >= 0; --i)
        B(i) = (B(i) - du[i] * B(i + 1) - dl[i] * B(i + 2)) / d[i];
    }
  } // namespace

  void periodic_cubic(const std::vector<double> & x, const std::vector<double> & y, int d, std::vector<double> & c)
  {
    const int n = static_cast<int>(x.size());
    const std::size_t D = static_cast<std::size_t>(d);
    std::vector<double> dx(n - 1), slope((n - 1) * D), m(n * D);
    for (int i = 0; i < n - 1; ++i)
    {
      dx[i] = x[i + 1] - x[i];
      for (std::size_t j = 0; j < D; ++j)
        slope[i * D + j] = (y[(i + 1) * D + j] - y[i * D + j]) / dx[i];
    }
    if (n == 2)
    {
      for (std::size_t j = 0; j < D; ++j)
        m[j] = m[D + j] = slope[j];
    }
    else if (n == 3)
    {
      const double inv = 1.0 / dx[0] + 1.0 / dx[1];
      for (std::size_t j = 0; j < D; ++j)
      {
        const double t = (slope[j] / dx[0] + slope[D + j] / dx[1]) / inv;
        m[j] = m[D + j] = m[2 * D + j] = t;
      }
    }
    else
    {
      const int r = n - 2; // the condensed system
      std::vector<double> d0(r), du0(r - 1), dl0(r - 1);
      d0[0] = 2 * (dx[n - 2] + dx[0]);
      for (int i = 1; i < r; ++i)
        d0[i] = 2 * (dx[i - 1] + dx[i]);
      du0[0] = dx[n - 2];
      for (int i = 1; i < r - 1; ++i)
        du0[i] = dx[i - 1];
      for (int i = 0; i < r - 1; ++i)
        dl0[i] = dx[i + 1];
      // b (n-1 rows): b_0 = 3 (dx_0 slope_{n-2} + dx_{n-2} slope_0), b_i = 3 (dx_i slope_{i-1} + dx_{i-1} slope_i)
      std::vector<double> b((n - 1) * D);
      for (std::size_t j = 0; j < D; ++j)
      {
        b[j] = 3 * (dx[0] * slope[(n - 2) * D + j] + dx[n - 2] * slope[j]);
        for (int i = 1; i < n - 1; ++i)
          b[i * D + j] = 3 * (dx[i] * slope[(i - 1) * D + j] + dx[i - 1] * slope[i * D + j]);
      }
      const double a_m1_0 = dx[n - 3], a_m1_m2 = dx[n - 2], a_m1_m1 = 2 * (dx[n - 2] + dx[n - 3]);
      const double a_m2_m1 = dx[n - 4], a_0_m1 = dx[0];
      std::vector<double> s2(r, 0.0);
      s2[0] = -a_0_m1;
      s2[r - 1] = -a_m2_m1;
      {
        std::vector<double> dl = dl0, dd = d0, du = du0;
        gtsv(dl, dd, du, s2.data(), r, 1);
      }
      std::vector<double> s1(b.begin(), b.begin() + static_cast<std::ptrdiff_t>(r * D));
      for (std::size_t j = 0; j < D; ++j)
      {
        std::vector<double> dl = dl0, dd = d0, du = du0;
        gtsv(dl, dd, du, s1.data() + j, r, d);
        const double s_m1 = (b[(n - 2) * D + j] - a_m1_0 * s1[j] - a_m1_m2 * s1[(r - 1) * D + j])
                            / (a_m1_m1 + a_m1_0 * s2[0] + a_m1_m2 * s2[r - 1]);
        for (int i = 0; i < r; ++i)
          m[i * D + j] = s1[i * D + j] + s_m1 * s2[i];
        m[(n - 2) * D + j] = s_m1;
        m[(n - 1) * D + j] = m[j];
      }
    }
    const std::size_t K1 = static_cast<std::size_t>(n - 1), plane = K1 * D;
    c.assign(4 * plane, 0.0);
    for (std::size_t i = 0; i < K1; ++i)
      for (std::size_t j = 0; j < D; ++j)
      {
        const double sl = slope[i * D + j], mi = m[i * D + j], mn = m[(i + 1) * D + j];
        const double t = (mi + mn - 2.0 * sl) / dx[i];
        c[i * D + j] = t / dx[i];
        c[plane + i * D + j] = (sl - mi) / dx[i] - t;
        c[2 * plane + i * D + j] = mi;
        c[3 * plane + i * D + j] = y[i * D + j];
      }
  }

  namespace
  {
    /// p_j(g) of the cubic c of p - ramp ((4, K-1, nv), highest power first, `planes` =
    /// (K-1) nv) on segment seg, h = g - s_seg: c3 + c2 h + c1 h^2 + c0 h^3 in numpy's order
    /// of operations, plus the ramp (g / s_max) w_j.
    double spline_value(
      const std::vector<double> & c, const std::vector<double> & ramp, std::size_t nv, std::size_t planes,
      std::size_t seg, std::size_t j, double h, double g, double s_max)
    {
      const double hh = h * h, hhh = hh * h;
      const std::size_t at = seg * nv + j;
      double value = c[3 * planes + at];
      value = value + c[2 * planes + at] * h;
      value = value + c[planes + at] * hh;
      value = value + c[at] * hhh;
      return value + (g / s_max) * ramp[j];
    }
  } // namespace

  double limit_excess(
    const Arm & arm, const std::vector<double> & s, const std::vector<double> & c,
    const std::vector<double> & winding, int points)
  {
    const auto & limits = arm.limits;
    if (limits.q_index.empty())
      return 0.0;
    const std::size_t nv = static_cast<std::size_t>(arm.nv), K1 = s.size() - 1, plane = K1 * nv;
    const double s_max = s[K1];
    const Vector neutral = pinocchio::neutral(arm.model);
    Vector pv(arm.nv), qc(arm.nq);
    double excess = 0.0;
    for (std::size_t k = 0; k < K1; ++k)
    {
      const double width = s[k + 1] - s[k];
      for (int i = 0; i < points; ++i)
      {
        const double h = (static_cast<double>(i) / points) * width, g = s[k] + h;
        for (std::size_t j = 0; j < nv; ++j)
          pv[static_cast<Index>(j)] = spline_value(c, winding, nv, plane, k, j, h, g, s_max);
        if (arm.is_vector_space)
          qc = pv;
        else
          integrate(arm, neutral, pv, qc);
        for (const Index j : limits.q_index)
          excess = std::max({excess, limits.lower[j] - qc[j], qc[j] - limits.upper[j]});
      }
    }
    return excess;
  }

  SplineResult smooth_loop(
    const Arm & arm,
    ArmWork & kin,
    NewtonWork & newton,
    const Loop & loop,
    const std::vector<double> & s0,
    const std::vector<double> & q0,
    double tolerance,
    const NewtonOptions & options,
    int points,
    int max_inserted)
  {
    const std::size_t nq = static_cast<std::size_t>(arm.nq), nv = static_cast<std::size_t>(arm.nv);
    SplineResult out;
    std::vector<double> s = s0, q = q0, y, c, ts(static_cast<std::size_t>(points - 1));
    const double step = 1.0 / points; // np.linspace(0, 1, points + 1)[1:-1]
    for (int i = 1; i < points; ++i)
      ts[static_cast<std::size_t>(i - 1)] = static_cast<double>(i) * step + 0.0;
    const Vector neutral = pinocchio::neutral(arm.model);
    Vector qa(arm.nq), qb(arm.nq), v(arm.nv), start(arm.nv), cum(arm.nv), pv(arm.nv), qc(arm.nq);
    Target target;
    TaskVector e;
    std::vector<double> errors, s_at, p_at, winding(nv), bound, old_bound, old_c, old_winding(nv);
    std::vector<int> bad, origin;
    std::vector<char> exact;
    std::size_t old_K1 = 0;
    const std::size_t inner = ts.size();
    // a bound this far below the tolerance certifies a segment whatever the rounding
    const double certified = tolerance * (1.0 - 1e-9);
    while (true)
    {
      const std::size_t K = s.size(), K1 = K - 1, plane = K1 * nv;
      ++out.rounds;
      // joint coordinates: p_0 = difference(neutral, q_0), p_k = p_0 + cumsum of the steps
      std::vector<double> & p = out.p;
      p.assign(K * nv, 0.0);
      if (arm.is_vector_space)
        for (std::size_t j = 0; j < nv; ++j)
          start[static_cast<Index>(j)] = q[j] - neutral[static_cast<Index>(j)];
      else
      {
        difference(arm, neutral, Eigen::Map<const Vector>(q.data(), arm.nq), v);
        start = v;
      }
      cum.setZero();
      for (std::size_t j = 0; j < nv; ++j)
        p[j] = start[static_cast<Index>(j)];
      for (std::size_t k = 1; k < K; ++k)
      {
        if (arm.is_vector_space)
          for (std::size_t j = 0; j < nv; ++j)
            v[static_cast<Index>(j)] = q[k * nq + j] - q[(k - 1) * nq + j];
        else
          difference(
            arm, Eigen::Map<const Vector>(q.data() + (k - 1) * nq, arm.nq),
            Eigen::Map<const Vector>(q.data() + k * nq, arm.nq), v);
        for (std::size_t j = 0; j < nv; ++j)
        {
          cum[static_cast<Index>(j)] = (k == 1 ? v[static_cast<Index>(j)] : cum[static_cast<Index>(j)] + v[static_cast<Index>(j)]);
          p[k * nv + j] = start[static_cast<Index>(j)] + cum[static_cast<Index>(j)];
        }
      }
      const double s_max = s[K - 1];
      y.resize(K * nv);
      for (std::size_t j = 0; j < nv; ++j)
        winding[j] = p[(K - 1) * nv + j] - p[j];
      for (std::size_t k = 0; k < K; ++k)
        for (std::size_t j = 0; j < nv; ++j)
          y[k * nv + j] = p[k * nv + j] - (s[k] / s_max) * winding[j];
      periodic_cubic(s, y, arm.nv, c);
      // the check grid: per segment the worst error, its s and p(s); a segment that was not
      // split keeps its grid points, and if every point's bound (its error bound on the
      // previous spline plus sum_j w_j |p_new,j(g) - p_old,j(g)|) is within tolerance it is
      // certified without kinematics: it can neither be split nor change a neighbour's
      // peak test. The final spline's errors are all evaluated (exact_segment).
      errors.assign(K1, -kInf);
      s_at.assign(K1, kNaN);
      p_at.assign(K1 * nv, kNaN);
      bound.assign(K1 * inner, kInf);
      exact.assign(K1, 0);
      const auto exact_segment = [&](std::size_t k) {
        const double width = s[k + 1] - s[k];
        bool first = true;
        for (std::size_t i = 0; i < inner; ++i)
        {
          const double g = s[k] + ts[i] * width, h = g - s[k];
          for (std::size_t j = 0; j < nv; ++j)
            pv[static_cast<Index>(j)] = spline_value(c, winding, nv, plane, k, j, h, g, s_max);
          if (arm.is_vector_space)
            qc = pv;
          else
            integrate(arm, neutral, pv, qc);
          loop.point(g, target);
          const double error = tracking_error(arm, kin, qc, target, e);
          bound[k * inner + i] = error;
          // np.argmax: the first maximum (the first NaN if any)
          if (first || (!std::isnan(errors[k]) && (error > errors[k] || std::isnan(error))))
          {
            errors[k] = error;
            s_at[k] = g;
            for (std::size_t j = 0; j < nv; ++j)
              p_at[k * nv + j] = pv[static_cast<Index>(j)];
          }
          first = false;
        }
        exact[k] = 1;
      };
      const std::size_t old_plane = old_K1 * nv;
      for (std::size_t k = 0; k < K1; ++k)
      {
        const int o = origin.empty() ? -1 : origin[k];
        if (o >= 0)
        {
          const std::size_t ok = static_cast<std::size_t>(o);
          const double width = s[k + 1] - s[k];
          double worst_bound = -kInf;
          for (std::size_t i = 0; i < inner && worst_bound <= certified; ++i)
          {
            const double g = s[k] + ts[i] * width, h = g - s[k];
            double moved = 0.0;
            for (std::size_t j = 0; j < nv; ++j)
              moved += arm.error_weights[static_cast<Index>(j)]
                       * std::abs(
                           spline_value(c, winding, nv, plane, k, j, h, g, s_max)
                           - spline_value(old_c, old_winding, nv, old_plane, ok, j, h, g, s_max));
            const double b = old_bound[ok * inner + i] + moved;
            bound[k * inner + i] = b;
            worst_bound = std::max(worst_bound, std::isnan(b) ? kInf : b);
          }
          if (worst_bound <= certified)
          {
            errors[k] = worst_bound; // an upper bound, below the tolerance
            ++out.certified;
            continue;
          }
        }
        exact_segment(k);
      }
      std::size_t worst = 0;
      for (std::size_t k = 1; k < K1; ++k)
        if (errors[k] > errors[worst])
          worst = k;
      if (errors[worst] <= tolerance)
      {
        // the largest error and its s, as the reference reports them: a certified segment
        // whose bound is below an evaluated error cannot hold the (first) maximum
        for (bool again = true; again;)
        {
          again = false;
          double largest = -kInf;
          for (std::size_t k = 0; k < K1; ++k)
            if (exact[k])
              largest = std::max(largest, errors[k]);
          for (std::size_t k = 0; k < K1; ++k)
            if (!exact[k] && errors[k] >= largest)
            {
              errors[k] = -kInf;
              exact_segment(k);
              again = true;
            }
        }
        worst = 0;
        for (std::size_t k = 1; k < K1; ++k)
          if (errors[k] > errors[worst])
            worst = k;
        out.s = s;
        out.q = q;
        out.coefs = c;
        out.max_error = errors[worst];
        out.s_at_max = s_at[worst];
        out.limit_excess = limit_excess(arm, s, c, winding, points);
        return out;
      }
      if (out.inserted >= max_inserted)
      {
        out.status = SplineStatus::EXHAUSTED;
        out.fail_s = s_at[worst];
        out.fail_value = errors[worst];
        return out;
      }
      bad.clear();
      for (std::size_t k = 0; k < K1; ++k)
      {
        const double before = errors[(k + K1 - 1) % K1], after = errors[(k + 1) % K1];
        if (errors[k] > tolerance && errors[k] >= before && errors[k] >= after)
          bad.push_back(static_cast<int>(k));
      }
      std::vector<double> found(bad.size() * nq);
      for (std::size_t b = 0; b < bad.size(); ++b)
      {
        const std::size_t k = static_cast<std::size_t>(bad[b]);
        for (std::size_t j = 0; j < nv; ++j)
          pv[static_cast<Index>(j)] = p_at[k * nv + j];
        if (arm.is_vector_space)
          qc = pv;
        else
          integrate(arm, neutral, pv, qc);
        loop.point(s_at[k], target);
        const double * anchors[2] = {q.data() + k * nq, q.data() + (k + 1) * nq};
        const NewtonResult result = newton_solve(arm, kin, newton, options, qc, target, anchors, 2);
        if (!result.converged)
        {
          out.status = SplineStatus::NEWTON_FAILED;
          out.fail_s = s_at[k];
          out.fail_value = result.error;
          return out;
        }
        Eigen::Map<Vector>(found.data() + b * nq, arm.nq) = newton.q;
      }
      std::vector<double> s_new, q_new;
      s_new.reserve(K + bad.size());
      q_new.reserve((K + bad.size()) * nq);
      origin.clear(); // per new segment: the old segment it is, or -1 where a node went in
      std::size_t b = 0;
      for (std::size_t k = 0; k < K; ++k)
      {
        s_new.push_back(s[k]);
        q_new.insert(q_new.end(), q.begin() + static_cast<std::ptrdiff_t>(k * nq), q.begin() + static_cast<std::ptrdiff_t>((k + 1) * nq));
        if (b < bad.size() && static_cast<std::size_t>(bad[b]) == k)
        {
          s_new.push_back(s_at[k]);
          q_new.insert(q_new.end(), found.begin() + static_cast<std::ptrdiff_t>(b * nq), found.begin() + static_cast<std::ptrdiff_t>((b + 1) * nq));
          ++b;
          ++out.inserted;
          origin.push_back(-1);
          origin.push_back(-1);
        }
        else if (k + 1 < K)
          origin.push_back(static_cast<int>(k));
      }
      old_c.swap(c);
      old_bound.swap(bound);
      old_winding = winding;
      old_K1 = K1;
      s.swap(s_new);
      q.swap(q_new);
    }
  }
} // namespace rik
