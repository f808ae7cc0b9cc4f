// Types and sizes shared by the native core.
//
// Sums and norms are Eigen's own (.sum(), .norm()); they need not add in numpy's order, so
// the native results agree with the Python reference (rik_pin/reference/) up to rounding,
// not bit for bit, and the tests compare them within tolerances.
#pragma once

#include <Eigen/Core>

#include <limits>

namespace rik
{
  /// Rows of a task Jacobian (pose: 6) and size of a target vector (pose: 12).
  constexpr int kMaxTask = 6;
  constexpr int kMaxTarget = 12;

  using Index = Eigen::Index;
  using Vector = Eigen::VectorXd;
  using Matrix = Eigen::MatrixXd;
  using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using TaskVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxTask, 1>;
  using Target = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxTarget, 1>;
  using SmallMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxTask, kMaxTask>;

  constexpr double kInf = std::numeric_limits<double>::infinity();
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
} // namespace rik
