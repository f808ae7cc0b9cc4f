// Newton's method for k(q) = x with optimisation in the null space of J (eq. 5), exactly as
// rik_pin.solver.newton.newton_solve:
//
//   dq = xi J# e - eta_i (g - J# J g),  |dq| capped at max_step,  q <- integrate(q, dq)
//
// J# from pseudo_inverse() (closed-form 2x2 / 3x3 inverse of J J^T + lambda^2 I, SVD pinv of
// J when m > 3 or J J^T is near-singular), g the gradient of f(q) = sum_a ||q - a|| over the
// anchors, eta_i = eta eta_decay^i (decayed only on iterations that use the null-space term),
// an active set of joints blocked at their limits and a clamp after each step when
// joint_limits; a non-finite step ends the run unconverged.
#pragma once

#include "arm.hpp"
#include "linalg.hpp"

#include <optional>
#include <vector>

namespace rik
{
  struct NewtonOptions
  {
    double tolerance = 1e-10;
    int max_iterations = 100;
    double xi = 1.0;
    double eta = 0.1;
    double eta_decay = 0.5;
    std::optional<double> max_step = 0.25;
    double damping = 1e-9;
    bool joint_limits = true;

    void validate() const;
  };

  struct NewtonResult
  {
    bool converged = false;
    int iterations = 0;
    double error = kInf;
  };

  constexpr int kMaxAnchors = 4;

  /// Per-thread Newton workspace, sized for one arm.
  struct NewtonWork
  {
    explicit NewtonWork(const Arm & arm);

    Vector q;                        // the iterate; the result after newton_solve
    Vector q_next, dq, grad, g, v, projected;
    Vector anchor[kMaxAnchors];
    TaskVector e, Jg;
    Matrix J, Jf, Jpinv;             // m x nv, m x nv, nv x m
    SmallMatrix JJt, adjugate;
    WideSvd svd;
    std::vector<char> frozen;
    std::vector<Index> blocked;
  };

  /// J# of J (m x nv) into out (nv x m), as pseudo_inverse() in newton.py.
  void pseudo_inverse(const Matrix & J, double damping, NewtonWork & work, Matrix & out);

  /// Run eq. (5) from q_start towards target; anchors are n_anchors pointers to nq values.
  /// The final configuration is left in work.q, and its task Jacobian in work.J when the
  /// run converged. kin_at_start: kin holds the frame-Jacobian pass at q_start already
  /// (task_jacobian(q_start) was the last call on it), so the first iteration reuses it.
  NewtonResult newton_solve(
    const Arm & arm,
    ArmWork & kin,
    NewtonWork & work,
    const NewtonOptions & options,
    const Vector & q_start,
    const Target & target,
    const double * const * anchors,
    int n_anchors,
    bool kin_at_start = false);
} // namespace rik
