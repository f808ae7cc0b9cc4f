// The periodic cubic spline refinement of a converged Q-loop, as rik_pin.reference.spline.smooth_loop_reference:
//
//   p_k = joint coordinates of the nodes (unwrapped by Pinocchio's difference), winding
//   w = p_K - p_0, the C2-periodic cubic through (s_k, p_k - w s_k / s_max) per coordinate
//   (scipy's CubicSpline(bc_type="periodic") arithmetic: the condensed cyclic system solved
//   by LAPACK gtsv's elimination, no pivoting on this diagonally dominant matrix), checked on
//   `points` - 1 inner points per segment against the loop, and nodes inserted at the worst
//   s of every peak segment (error above the tolerance, no smaller than either neighbour's)
//   by Newton anchored at the segment's nodes, until the largest error is within tolerance.
#pragma once

#include "arm.hpp"
#include "loop.hpp"
#include "newton.hpp"

#include <string>
#include <vector>

namespace rik
{
  enum class SplineStatus : int
  {
    OK = 0,
    NEWTON_FAILED = 1, // fail_s, fail_value: where and the Newton residual
    EXHAUSTED = 2      // fail_s, fail_value: where and the tracking error
  };

  struct SplineResult
  {
    SplineStatus status = SplineStatus::OK;
    std::vector<double> s;     // (K,)
    std::vector<double> q;     // (K, nq)
    std::vector<double> p;     // (K, nv)
    std::vector<double> coefs; // (4, K-1, nv), highest power first
    double max_error = kNaN, s_at_max = kNaN, fail_s = kNaN, fail_value = kNaN;
    double limit_excess = 0.0; // largest excess [rad or m] of a bounded joint beyond its limits
    int inserted = 0, rounds = 0;
    int certified = 0;       // segment checks settled by the bound, without kinematics
    double seconds = 0.0; // wall time of this refinement
  };

  /// Coefficients (4, K-1, d) of scipy's periodic CubicSpline through x (K,) and y (K, d)
  /// row-major; y's last row is used as given (scipy requires it equal to the first).
  void periodic_cubic(const std::vector<double> & x, const std::vector<double> & y, int d, std::vector<double> & c);

  /// Largest excess [rad or m] of a bounded joint beyond its position limits along the cubic
  /// c of p - ramp (periodic_cubic's layout) at `points` samples per segment (the nodes and
  /// the points between them, as rik_pin.reference.spline.limit_excess); 0 inside the limits.
  double limit_excess(
    const Arm & arm, const std::vector<double> & s, const std::vector<double> & c,
    const std::vector<double> & winding, int points);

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
    int max_inserted);
} // namespace rik
