// Types shared by the native backend, and numpy's summation orders.
//
// The Python reference sums with numpy; where the order of a sum decides which of two
// nearly equal tracking errors is the larger (the band's argmax), the native code sums in
// numpy's order so that both backends pick the same grid point:
//  * np.sum / np.add.reduce over a contiguous 1-D array: pairwise, 8 accumulators;
//  * np.einsum("ni,ni->n") of rows of <= 8 entries: one SIMD register whose lanes are
//    added as ((l0 + l2) + (l4 + l6)) + ((l1 + l3) + (l5 + l7)) (numpy's AVX-512 dispatch,
//    the one this machine uses; other dispatches differ in the last bit only).
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <limits>

namespace rik
{
  /// Rows of a task Jacobian (pose: 6) and size of a target vector (pose: 12).
  constexpr int kMaxTask = 6;
  constexpr int kMaxTarget = 12;

  using Index = Eigen::Index;
  using Vector = Eigen::VectorXd;
  using Matrix = Eigen::MatrixXd;
  using TaskVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxTask, 1>;
  using Target = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxTarget, 1>;
  using SmallMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxTask, kMaxTask>;

  constexpr double kInf = std::numeric_limits<double>::infinity();
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

  namespace detail
  {
    template<typename Term>
    double pairwise(Index n, const Term & term, Index offset)
    {
      if (n < 8)
      {
        double res = 0.;
        for (Index i = 0; i < n; ++i)
          res += term(offset + i);
        return res;
      }
      if (n <= 128)
      {
        double r[8];
        for (int j = 0; j < 8; ++j)
          r[j] = term(offset + j);
        Index i = 8;
        for (; i < n - (n % 8); i += 8)
          for (int j = 0; j < 8; ++j)
            r[j] += term(offset + i + j);
        double res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for (; i < n; ++i)
          res += term(offset + i);
        return res;
      }
      Index n2 = n / 2;
      n2 -= n2 % 8;
      return pairwise(n2, term, offset) + pairwise(n - n2, term, offset + n2);
    }
  } // namespace detail

  /// sum_i term(i), i < n, in the order of np.sum over a contiguous array (pairwise).
  template<typename Term>
  double np_sum(Index n, const Term & term)
  {
    return detail::pairwise(n, term, 0);
  }

  /// sum_i x_i^2 in the order of np.einsum("ni,ni->n", X, X) for one row X = x.
  template<typename Derived>
  double lane_sumsq(const Eigen::MatrixBase<Derived> & x)
  {
    const Index n = x.size();
    if (n > 8)
      return np_sum(n, [&](Index i) { return x[i] * x[i]; });
    double l[8] = {0., 0., 0., 0., 0., 0., 0., 0.};
    for (Index i = 0; i < n; ++i)
      l[i] = x[i] * x[i];
    return ((l[0] + l[2]) + (l[4] + l[6])) + ((l[1] + l[3]) + (l[5] + l[7]));
  }

  /// Plain left-to-right sum of squares (numpy's small reductions over an axis).
  template<typename Derived>
  double seq_sumsq(const Eigen::MatrixBase<Derived> & x)
  {
    double res = 0.;
    for (Index i = 0; i < x.size(); ++i)
      res += x[i] * x[i];
    return res;
  }

  template<typename Derived>
  bool all_finite(const Eigen::MatrixBase<Derived> & x)
  {
    for (Index i = 0; i < x.size(); ++i)
      if (!std::isfinite(x[i]))
        return false;
    return true;
  }
} // namespace rik
