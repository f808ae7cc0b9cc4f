// The periodic cubic (spline.hpp): interpolation, C2 continuity and periodicity of the
// coefficients, and exactness on a cubic-free periodic signal.
#include "check.hpp"

#include "spline.hpp"

#include <cmath>
#include <random>
#include <vector>

namespace
{
  /// p, p', p'' of column j of the cubic c (4, K-1, d) at offset h in segment k.
  void value(const std::vector<double> & c, int K, int d, int k, int j, double h, double out[3])
  {
    const std::size_t stride = static_cast<std::size_t>(K - 1) * d, at = static_cast<std::size_t>(k) * d + j;
    const double a = c[at], b = c[stride + at], cc = c[2 * stride + at], e = c[3 * stride + at];
    out[0] = ((a * h + b) * h + cc) * h + e;
    out[1] = (3 * a * h + 2 * b) * h + cc;
    out[2] = 6 * a * h + 2 * b;
  }
} // namespace

RIK_TEST(periodic_cubic_interpolates_and_is_c2_and_periodic)
{
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> step(0.2, 1.0), y(-1.0, 1.0);
  const int K = 9, d = 3;
  std::vector<double> x(K), Y(K * d), c;
  x[0] = 0.0;
  for (int k = 1; k < K; ++k)
    x[k] = x[k - 1] + step(rng);
  for (int k = 0; k + 1 < K; ++k)
    for (int j = 0; j < d; ++j)
      Y[k * d + j] = y(rng);
  for (int j = 0; j < d; ++j)
    Y[(K - 1) * d + j] = Y[j]; // periodic data
  rik::periodic_cubic(x, Y, d, c);
  CHECK(static_cast<int>(c.size()) == 4 * (K - 1) * d);
  for (int j = 0; j < d; ++j)
    for (int k = 0; k + 1 < K; ++k)
    {
      double left[3], right[3];
      value(c, K, d, k, j, 0.0, left);
      CHECK_NEAR(left[0], Y[k * d + j], 1e-14);
      value(c, K, d, k, j, x[k + 1] - x[k], left);
      const int next = (k + 2 < K) ? k + 1 : 0; // the seam wraps to the first segment
      value(c, K, d, next, j, 0.0, right);
      for (int order = 0; order < 3; ++order)
        CHECK_NEAR(left[order], right[order], 1e-10);
    }
}

RIK_TEST(periodic_cubic_of_a_constant_is_constant)
{
  const std::vector<double> x = {0.0, 0.5, 1.25, 2.0}, Y = {0.7, 0.7, 0.7, 0.7};
  std::vector<double> c;
  rik::periodic_cubic(x, Y, 1, c);
  for (int k = 0; k < 3; ++k)
  {
    CHECK(std::abs(c[k]) <= 1e-15 && std::abs(c[3 + k]) <= 1e-15 && std::abs(c[6 + k]) <= 1e-15);
    CHECK_NEAR(c[9 + k], 0.7, 1e-15);
  }
}

RIK_TEST(periodic_cubic_converges_on_a_sine_at_fourth_order)
{ // the error of the periodic spline interpolant of sin on N uniform nodes falls as h^4
  double errors[2];
  for (int pass = 0; pass < 2; ++pass)
  {
    const int K = pass == 0 ? 17 : 33;
    std::vector<double> x(K), Y(K), c;
    for (int k = 0; k < K; ++k)
    {
      x[k] = 2 * M_PI * k / (K - 1);
      Y[k] = std::sin(x[k]);
    }
    Y[K - 1] = Y[0];
    rik::periodic_cubic(x, Y, 1, c);
    double worst = 0.0;
    for (int k = 0; k + 1 < K; ++k)
    {
      double v[3];
      const double h = 0.5 * (x[k + 1] - x[k]);
      value(c, K, 1, k, 0, h, v);
      worst = std::max(worst, std::abs(v[0] - std::sin(x[k] + h)));
    }
    errors[pass] = worst;
  }
  CHECK(errors[1] < errors[0] / 12.0); // 2^4 = 16 in theory
}
