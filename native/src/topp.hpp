// Time-optimal path parametrisation by reachability analysis (TOPP-RA, Pham and Pham 2018)
// of a periodic cubic spline p(s) in joint coordinates, with x = sd^2 and u = sdd.
//
// Each stage i of the grid s_0 < ... < s_N is a two-variable LP over (u, x) in closed form:
// every constraint row lo <= a u + b x <= hi is a bound on u linear in x, and the projection
// of their intersection on x (max of the lower lines <= min of the upper lines, a concave gap)
// is found by Newton steps from either end, each the crossing of the two active lines. The
// constraints are taken in toppra's interpolation form: those of s_i at (u_i, x_i) and those
// of s_i+1 at (u_i, x_i + 2 D_i u_i), with
//   velocity      |p'_j| sd <= v_j               (x <= (v_j / |p'_j|)^2),
//   acceleration  |p'_j u + p''_j x| <= a_j,
//   torque        |A_j u + B_j x + C_j| <= tau_j (A = M p', B = M p'' + C(q, p') p', C = g,
//                 from Pinocchio's RNEA at q(s) = integrate(neutral, p(s))).
// Backward pass: controllable sets K_i = [lo, hi]; forward pass: the greedy largest u that
// keeps x_i+1 in K_i+1. The profile (x linear in s per segment, exact for constant u) is
// then checked at `check_points` points per segment against every limit, and the limits of
// the stages still offending are tightened by their excess (up to `max_tightenings` passes;
// status CHECK_CAP if that is not enough). A rerun redoes only what changed: the backward pass restarts at the highest
// tightened stage (K_i depends on stages i..N-1 only) and the check skips the segments whose
// x ends are unchanged; without torque the check evaluates, per segment, q' and the path
// acceleration as quadratics in s. Continuous mode: the seam speed v (K_N = [v^2, v^2], v^2 in
// K_0) by a bracket shrunk at the fixed-point step v <- sqrt(max K_0), the last seam tried
// first on reruns (then galloping down from it).
#pragma once

#include "arm.hpp"
#include "common.hpp"

#include <optional>
#include <vector>

namespace rik
{
  enum class LimitKind : int
  {
    VELOCITY = 0,
    ACCELERATION = 1,
    TORQUE = 2
  };

  enum class ToppStatus : int
  {
    OK = 0,
    GRAVITY = 1,    // |g_j(q(s))| > tau_j at a gridpoint: infeasible even at rest
    INFEASIBLE = 2, // the backward pass found an empty controllable set
    CHECK_CAP = 3,  // the check between gridpoints still fails after the tightenings
  };

  struct ToppOptions
  {
    bool continuous = false;
    double seam_tolerance = 1e-3; // relative, on the seam speed (bisection)
    int check_points = 16;        // sub-intervals per segment of the check
    // Every limit is used at (1 - margin) of itself in the stages, and the check between
    // gridpoints requires the ratio value / limit <= 1 - margin_check, so that the points
    // between the check points (a 16 times finer sampling) stay within the limit too.
    double margin = 1e-4;
    double margin_check = 5e-5;
    int max_tightenings = 24;
    double active_tolerance = 1e-6;
  };

  /// The periodic cubic spline as scipy's PPoly: breaks (K,), coefficients (4, K-1, nv)
  /// C-ordered, highest power first, the winding ramp already folded in.
  struct CubicView
  {
    const double * breaks;
    int K;
    const double * coef;
    int nv;
    /// p, p', p'' at s (each nv, may be null); `segment` is a search hint, updated.
    void eval(double s, int & segment, double * p, double * dp, double * ddp) const;
  };

  struct ToppActive
  {
    LimitKind kind = LimitKind::VELOCITY;
    int joint = 0;
    double s_first = kNaN, s_last = kNaN, length = 0.0; // first and last active s, the active s measure
  };

  struct ToppResult
  {
    ToppStatus status = ToppStatus::OK;
    std::vector<double> grid, sd;
    double duration = kNaN, seam_speed = 0.0;
    int tightenings = 0, backward_passes = 0;
    double max_ratio = 0.0;                   // largest limit ratio on the check points
    std::optional<LimitKind> fail_kind;       // status GRAVITY: the torque limit
    int fail_joint = -1;                      // status != OK: where
    double fail_s = kNaN, fail_value = kNaN;  // (GRAVITY: |g_j| [N m])
    std::vector<ToppActive> active;           // by active length, longest first
  };

  /// A constraint of a stage LP over (u, x): u >= slope x + offset (a lower line) or
  /// u <= slope x + offset (an upper line).
  struct StageLine
  {
    double slope, offset;
  };

  /// low(x) <= up(x) as a bound on x: narrows [lo, hi], or sets `empty` (parallel, apart).
  void stage_bound(const StageLine & low, const StageLine & up, double & lo, double & hi, bool & empty);

  /// The stage LP's projection on x: [lo, hi] narrowed to where max_a L_a(x) <= min_b U_b(x)
  /// (some u satisfies every line); `empty` (or lo > hi) when no x in [lo, hi] does.
  void stage_range(
    const StageLine * L, int nl, const StageLine * U, int nu, double & lo, double & hi, bool & empty);

  /// Limits: v_max, a_max (nv); tau (nv) and arm only for torque (tau null: none).
  ToppResult topp(
    const CubicView & spline, const std::vector<double> & grid, const Vector & v_max, const Vector & a_max,
    const Vector * tau, const Arm * arm, const ToppOptions & options);
} // namespace rik
