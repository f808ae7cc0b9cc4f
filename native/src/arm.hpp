// The arm: a Pinocchio model (loaded from its serialized text), the tip frame, the task map
// k(q) and the joint limits; and the per-thread kinematics workspace.
//
// Mirrors rik_pin.kinematics.{arm,task_maps,limits}: the tip placement comes from
// forwardKinematics + updateFramePlacement, the task Jacobian from the LOCAL_WORLD_ALIGNED
// frame Jacobian (pose: angular rows times w), and configurations are only combined through
// Pinocchio's integrate / difference / interpolate.
#pragma once

#include "common.hpp"

#include <pinocchio/multibody.hpp>

#include <string>
#include <vector>

namespace rik
{
  enum class TaskKind : int
  {
    XY = 0,
    XYZ = 1,
    POSE = 2
  };

  /// Position limits of the one-dof joints with nq = nv = 1 (JointLimits in limits.py).
  struct JointLimits
  {
    static constexpr double kAtLimit = 1e-12;

    Vector lower, upper;          // (nq,), inf where unbounded
    std::vector<Index> v_index;   // tangent index of each bounded joint
    std::vector<Index> q_index;   // configuration index of each bounded joint
    std::vector<std::string> names;

    void clamp(Vector & q) const;
    /// Names of the joints at (or beyond) a limit.
    std::vector<std::string> at_limit(const Vector & q) const;
    /// Tangent indices of joints at a limit that dq pushes further out (appended to out).
    void blocked(const Vector & q, const Vector & dq, std::vector<Index> & out) const;
  };

  /// One joint of the chain that carries the tip frame, root first (Arm::chain).
  struct ChainJoint
  {
    Index v;        // tangent index
    Index q;        // configuration index (prismatic travel)
    bool revolute;  // else prismatic
    double offset;  // |jointPlacement.translation| [m]: joint origin from the parent's frame
  };

  class Arm
  {
  public:
    /// serialized_model: pin.Model.saveToString(); task_kind: TaskKind; w [m/rad] (pose).
    Arm(const std::string & serialized_model, int frame_id, TaskKind task_kind, double orientation_weight);

    pinocchio::Model model;
    pinocchio::FrameIndex frame_id;
    TaskKind kind;
    double orientation_weight;
    int nq, nv, m, target_size;
    bool is_vector_space;
    JointLimits limits;
    /// The joints supporting the tip frame, root first; empty when one of them is not a
    /// one-dof revolute (continuous included) or prismatic joint (then no bound exists).
    std::vector<ChainJoint> chain;
    double frame_offset = 0.; // |frame placement translation| [m] from its parent joint
    /// Whether acceleration_bound() and rotation_bound() apply: a chain as above.
    bool has_acceleration_bound = false;
    /// Per tangent coordinate i, a bound w_i on how far the tracking error moves per unit of
    /// that coordinate: |e(q + dq) - e(q)| <= sum_i w_i |dq_i| for any target, with w_i the
    /// tip's reach beyond a revolute joint i (link offsets and prismatic travel from joint i
    /// to the tip frame [m/rad]), 1 for a prismatic joint [m/m], 1 + reach on each coordinate
    /// of other joints, 0 off the tip's chain; plus orientation_weight on rotational
    /// coordinates for the pose map (|angle change| <= sum of joint rotations).
    Vector error_weights;
  };

  /// Per-thread kinematics workspace: its own pinocchio::Data and frame-Jacobian buffer.
  struct ArmWork
  {
    explicit ArmWork(const Arm & arm);
    pinocchio::Data data;
    pinocchio::Data::Matrix6x J6; // columns outside the frame's support stay zero
  };

  using SE3 = pinocchio::SE3;

  /// Tip placement (forwardKinematics + updateFramePlacement), as arm.placement(q).
  const SE3 & placement(const Arm & arm, ArmWork & work, const Vector & q);

  /// Target vector of a placement: p[:m] or (p, R row by row).
  void target_of(const Arm & arm, const SE3 & placement, Target & out);

  /// e = target - k: p* - p[:m], or (p* - p, w log3(R* R^T)) for the pose map.
  void residual(const Arm & arm, const SE3 & placement, const Target & target, TaskVector & e);

  /// Task Jacobian (m x nv) from the LOCAL_WORLD_ALIGNED frame Jacobian in work.J6.
  void task_jacobian_from_frame(const Arm & arm, const ArmWork & work, Matrix & J);

  /// Residual and task Jacobian from one computeFrameJacobian pass (arm.residual_jacobian).
  void residual_jacobian(
    const Arm & arm, ArmWork & work, const Vector & q, const Target & target, TaskVector & e, Matrix & J);

  /// Task Jacobian at q (arm.jacobian).
  void task_jacobian(const Arm & arm, ArmWork & work, const Vector & q, Matrix & J);

  /// ||target - k(q)|| in the summation order of arm.tracking_errors.
  double tracking_error(const Arm & arm, ArmWork & work, const Vector & q, const Target & target, TaskVector & e);

  /// Upper bound C_k [m] on ||d^2 p / dt^2|| of the tip position along the segment
  /// q(t) = interpolate(q_a, q_b, t), t in [0, 1], with v = difference(q_a, q_b) [rad, m]:
  ///
  ///   C_k = sum_{i revolute} |v_i| (|v_i| w_i + 2 sum_{j after i} |v_j| w_j),
  ///
  /// w_j = 1 for a prismatic joint and, for a revolute one, the reach beyond it,
  /// w_j = sum_{k after j} (|offset_k| + travel_k) + |frame offset| >= |p - o_j|, travel_k =
  /// max(|q_a[k]|, |q_b[k]|) for a prismatic joint k (its displacement along the segment), 0
  /// otherwise. Derivation: every joint coordinate moves linearly in t (pin.interpolate on
  /// revolute, continuous and prismatic joints), so p'' = sum_i sum_j v_i v_j H_ij with the
  /// Hessian H_ij = d^2 p / dtheta_i dtheta_j; for i <= j along the chain, H_ij = a_i x (a_j x
  /// (p - o_j)) when both are revolute, a_i x a_j when i is revolute and j prismatic, and 0
  /// when i is prismatic (a translation moves a_j and p - o_j rigidly); so |H_ij| <= w_j for
  /// i revolute and 0 otherwise (a_i unit axes, o_j joint origins), and the double sum gives
  /// C_k. Requires has_acceleration_bound.
  double acceleration_bound(const Arm & arm, const Vector & v, const Vector & q_a, const Vector & q_b);

  /// Upper bound [rad] on ||d^2 R / dt^2||_F / sqrt(2) - |omega|^2 of the tip rotation along
  /// the same segment, returned as (V, W): V = sum_{i rev} |v_i| >= |omega| (the tip's angular
  /// velocity omega = sum_{i rev} a_i v_i) and W = sum_{i rev} |v_i| sum_{j rev before i}
  /// |v_j| >= |omega'| (a_i turns with the joints before it: a_i' = omega_{<i} x a_i).
  void rotation_bound(const Arm & arm, const Vector & v, double & V, double & W);

  // Configuration space, always through Pinocchio (continuous joints have nq != nv).
  void integrate(const Arm & arm, const Vector & q, const Vector & v, Vector & out);
  void difference(const Arm & arm, const Vector & q1, const Vector & q2, Vector & out);
  void interpolate(const Arm & arm, const Vector & q1, const Vector & q2, double t, Vector & out);
  /// ||difference(q1, q2)|| (arm.distance), v is scratch of size nv.
  double distance(const Arm & arm, const Vector & q1, const Vector & q2, Vector & v);
} // namespace rik
