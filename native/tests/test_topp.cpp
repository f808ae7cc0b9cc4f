// TOPP-RA (topp.hpp): the stage LP's projection against brute force, and whole profiles
// against the closed-form time-optimal motion of a straight path.
#include "check.hpp"

#include "topp.hpp"

#include <algorithm>
#include <random>
#include <vector>

namespace
{
  using rik::StageLine;

  /// The feasible x of lines L (u >= .) and U (u <= .) on a grid of [lo, hi]: first, last.
  bool brute_force(const std::vector<StageLine> & L, const std::vector<StageLine> & U, double lo, double hi, int n,
                   double & first, double & last)
  {
    bool any = false;
    for (int i = 0; i <= n; ++i)
    {
      const double x = lo + (hi - lo) * i / n;
      double low = -rik::kInf, up = rik::kInf;
      for (const StageLine & l : L)
        low = std::max(low, l.slope * x + l.offset);
      for (const StageLine & u : U)
        up = std::min(up, u.slope * x + u.offset);
      if (low <= up)
      {
        if (!any)
          first = x;
        last = x;
        any = true;
      }
    }
    return any;
  }

  rik::ToppResult straight_path(double length, double v, double a, int points, bool continuous)
  { // p(s) = s on [0, length], one joint: p' = 1, p'' = 0
    static std::vector<double> breaks, coef;
    breaks = {0.0, length};
    coef = {0.0, 0.0, 1.0, 0.0}; // (4, 1, 1): a s^3 + b s^2 + c s + d
    const rik::CubicView spline{breaks.data(), 2, coef.data(), 1};
    std::vector<double> grid(points + 1);
    for (int i = 0; i <= points; ++i)
      grid[i] = length * i / points;
    rik::ToppOptions options;
    options.continuous = continuous;
    const Eigen::VectorXd vmax = Eigen::VectorXd::Constant(1, v), amax = Eigen::VectorXd::Constant(1, a);
    return rik::topp(spline, grid, vmax, amax, nullptr, nullptr, options);
  }
} // namespace

RIK_TEST(stage_lp_projection_is_the_brute_force_one)
{
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> slope(-2.0, 2.0), offset(-1.0, 1.0);
  std::uniform_int_distribution<int> count(1, 6);
  int feasible = 0, infeasible = 0;
  const int n = 20000;
  for (int trial = 0; trial < 400; ++trial)
  {
    std::vector<StageLine> L(count(rng)), U(count(rng));
    for (StageLine & l : L)
      l = {slope(rng), offset(rng) - 0.5};
    for (StageLine & u : U)
      u = {slope(rng), offset(rng) + 0.5};
    double lo = 0.0, hi = 2.0, first = 0, last = 0;
    bool empty = false;
    rik::stage_range(L.data(), static_cast<int>(L.size()), U.data(), static_cast<int>(U.size()), lo, hi, empty);
    const bool any = brute_force(L, U, 0.0, 2.0, n, first, last);
    const bool found = !empty && lo <= hi;
    if (any && found)
    { // the brute-force grid sees the interval to within one step
      ++feasible;
      CHECK(lo <= first + 1e-12 && first - lo <= 2.0 / n + 1e-12);
      CHECK(hi >= last - 1e-12 && hi - last <= 2.0 / n + 1e-12);
    }
    else if (!any)
    { // nothing on the grid: at most a sliver between two grid points
      ++infeasible;
      CHECK(!found || hi - lo <= 2.0 / n);
    }
    else
      CHECK(found);
  }
  CHECK(feasible > 50 && infeasible > 50); // both cases were exercised
}

RIK_TEST(stop_mode_profile_is_the_bang_coast_bang_motion)
{ // rest to rest over D with |v| <= V, |a| <= A: T = D / V + V / A when D >= V^2 / A
  const double D = 2.0, V = 1.0, A = 1.0;
  const rik::ToppResult r = straight_path(D, V, A, 200, false);
  CHECK(r.status == rik::ToppStatus::OK);
  CHECK_NEAR(r.duration, D / V + V / A, 3e-3);
  CHECK(r.duration >= D / V + V / A); // limits are kept (with their margin), never exceeded
  CHECK(r.sd.front() == 0.0 && r.sd.back() == 0.0);
  for (double sd : r.sd)
    CHECK(sd <= V * (1 + 1e-9));
  CHECK(!r.active.empty());
}

RIK_TEST(stop_mode_profile_without_a_coast_is_bang_bang)
{ // D < V^2 / A: the velocity limit is never reached, T = 2 sqrt(D / A)
  const double D = 0.5, V = 10.0, A = 2.0;
  const rik::ToppResult r = straight_path(D, V, A, 400, false);
  CHECK(r.status == rik::ToppStatus::OK);
  CHECK_NEAR(r.duration, 2.0 * std::sqrt(D / A), 3e-3);
  CHECK(r.active.front().kind == rik::LimitKind::ACCELERATION);
}

RIK_TEST(continuous_mode_crosses_the_seam_at_the_speed_limit)
{ // a path with p' = 1 and p'' = 0 everywhere: the optimum runs at V throughout, T = D / V
  const double D = 2.0, V = 1.5, A = 1.0;
  const rik::ToppResult r = straight_path(D, V, A, 100, true);
  CHECK(r.status == rik::ToppStatus::OK);
  CHECK_NEAR(r.duration, D / V, 2e-3);
  CHECK_NEAR(r.seam_speed, V, 2e-3);
  CHECK(r.active.front().kind == rik::LimitKind::VELOCITY);
}
