#include "arm.hpp"

#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/serialization.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rik
{
  void JointLimits::clamp(Vector & q) const
  {
    for (const Index i : q_index)
      q[i] = std::min(std::max(q[i], lower[i]), upper[i]);
  }

  std::vector<std::string> JointLimits::at_limit(const Vector & q) const
  {
    std::vector<std::string> out;
    for (std::size_t k = 0; k < q_index.size(); ++k)
    {
      const Index i = q_index[k];
      if (q[i] <= lower[i] + kAtLimit || q[i] >= upper[i] - kAtLimit)
        out.push_back(names[k]);
    }
    return out;
  }

  void JointLimits::blocked(const Vector & q, const Vector & dq, std::vector<Index> & out) const
  {
    for (std::size_t k = 0; k < q_index.size(); ++k)
    {
      const Index i = q_index[k];
      const double step = dq[v_index[k]];
      const bool low = q[i] <= lower[i] + kAtLimit;
      const bool high = q[i] >= upper[i] - kAtLimit;
      if ((low && step < 0) || (high && step > 0))
        out.push_back(v_index[k]);
    }
  }

  namespace
  {
    pinocchio::Model load_model(const std::string & serialized)
    {
      pinocchio::Model model;
      model.loadFromString(serialized);
      return model;
    }
  } // namespace

  Arm::Arm(const std::string & serialized_model, int frame, TaskKind task_kind, double w)
  : model(load_model(serialized_model))
  , frame_id(static_cast<pinocchio::FrameIndex>(frame))
  , kind(task_kind)
  , orientation_weight(w)
  , nq(model.nq)
  , nv(model.nv)
  {
    if (frame < 0 || frame >= static_cast<int>(model.nframes))
      throw std::invalid_argument(
        "frame id " + std::to_string(frame) + " is not a frame of the model ("
        + std::to_string(model.nframes) + " frames)");
    switch (kind)
    {
    case TaskKind::XY:
      m = target_size = 2;
      break;
    case TaskKind::XYZ:
      m = target_size = 3;
      break;
    case TaskKind::POSE:
      if (!(std::isfinite(w) && w > 0))
        throw std::invalid_argument("orientation_weight must be a positive number of metres per radian");
      m = 6;
      target_size = 12;
      break;
    default:
      throw std::invalid_argument("task_kind must be TaskKind.XY, TaskKind.XYZ or TaskKind.POSE");
    }
    is_vector_space = true;
    limits.lower = model.lowerPositionLimit;
    limits.upper = model.upperPositionLimit;
    for (pinocchio::JointIndex j = 0; j < static_cast<pinocchio::JointIndex>(model.njoints); ++j)
    {
      const auto & joint = model.joints[j];
      if (joint.nq() != joint.nv())
        is_vector_space = false;
      if (j > 0 && joint.nq() == 1 && joint.nv() == 1)
      {
        limits.v_index.push_back(joint.idx_v());
        limits.q_index.push_back(joint.idx_q());
        limits.names.push_back(model.names[j]);
      }
    }
    const pinocchio::JointIndex parent = model.frames[frame_id].parentJoint;
    frame_offset = model.frames[frame_id].placement.translation().norm();
    bool simple = true;
    for (const pinocchio::JointIndex j : model.supports[parent])
    {
      if (j == 0)
        continue;
      const auto & joint = model.joints[j];
      const std::string name = joint.shortname();
      const bool revolute = joint.nv() == 1 && name.rfind("JointModelR", 0) == 0;
      const bool prismatic = joint.nv() == 1 && name.rfind("JointModelP", 0) == 0;
      if (!revolute && !prismatic)
        simple = false;
      chain.push_back({static_cast<Index>(joint.idx_v()), static_cast<Index>(joint.idx_q()), revolute,
                       model.jointPlacements[j].translation().norm()});
    }
    if (!simple)
      chain.clear();
    has_acceleration_bound = simple;
    // error_weights: walk from the tip frame's joint to the root, accumulating the reach
    error_weights = Vector::Zero(nv);
    double reach = frame_offset;
    for (pinocchio::JointIndex j = parent; j > 0; j = model.parents[j])
    {
      const auto & joint = model.joints[j];
      const std::string name = joint.shortname();
      const bool revolute = joint.nv() == 1 && name.rfind("JointModelR", 0) == 0;
      const bool prismatic = joint.nv() == 1 && name.rfind("JointModelP", 0) == 0;
      const double rotation = kind == TaskKind::POSE && !prismatic ? orientation_weight : 0.0;
      const double w = revolute ? reach : prismatic ? 1.0 : 1.0 + reach;
      error_weights.segment(joint.idx_v(), joint.nv()).setConstant(w + rotation);
      // the joints above see this joint's offset and, if prismatic, its largest travel
      reach += model.jointPlacements[j].translation().norm();
      if (prismatic)
        reach += std::max(
          std::abs(model.lowerPositionLimit[joint.idx_q()]), std::abs(model.upperPositionLimit[joint.idx_q()]));
    }
  }

  void rotation_bound(const Arm & arm, const Vector & v, double & V, double & W)
  {
    V = W = 0.0;
    for (const ChainJoint & joint : arm.chain) // root first: V is the sum before this joint
      if (joint.revolute)
      {
        const double speed = std::abs(v[joint.v]);
        W += speed * V;
        V += speed;
      }
  }

  double acceleration_bound(const Arm & arm, const Vector & v, const Vector & q_a, const Vector & q_b)
  {
    const auto & chain = arm.chain;
    const std::size_t n = chain.size();
    // walk tip to root: reach = w_j of the current joint, after = sum_{k after j} |v_k| w_k
    double reach = arm.frame_offset, after = 0.0, bound = 0.0;
    for (std::size_t back = 0; back < n; ++back)
    {
      const ChainJoint & joint = chain[n - 1 - back];
      const double speed = std::abs(v[joint.v]);
      if (joint.revolute)
      {
        bound += speed * (speed * reach + 2.0 * after);
        after += speed * reach;
        reach += joint.offset;
      }
      else
      {
        after += speed; // w = 1
        reach += joint.offset + std::max(std::abs(q_a[joint.q]), std::abs(q_b[joint.q]));
      }
    }
    return bound;
  }

  ArmWork::ArmWork(const Arm & arm)
  : data(arm.model)
  , J6(pinocchio::Data::Matrix6x::Zero(6, arm.nv))
  {
  }

  const SE3 & placement(const Arm & arm, ArmWork & work, const Vector & q)
  {
    pinocchio::forwardKinematics(arm.model, work.data, q);
    return pinocchio::updateFramePlacement(arm.model, work.data, arm.frame_id);
  }

  void target_of(const Arm & arm, const SE3 & placement, Target & out)
  {
    out.resize(arm.target_size);
    if (arm.kind != TaskKind::POSE)
    {
      out = placement.translation().head(arm.m);
      return;
    }
    out.head<3>() = placement.translation();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        out[3 + 3 * r + c] = placement.rotation()(r, c);
  }

  void residual(const Arm & arm, const SE3 & placement, const Target & target, TaskVector & e)
  {
    e.resize(arm.m);
    if (arm.kind != TaskKind::POSE)
    {
      e = target.head(arm.m) - placement.translation().head(arm.m);
      return;
    }
    Eigen::Matrix3d wanted;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        wanted(r, c) = target[3 + 3 * r + c];
    const Eigen::Matrix3d relative = wanted * placement.rotation().transpose();
    const Eigen::Vector3d log = pinocchio::log3(relative);
    e.head<3>() = target.head<3>() - placement.translation();
    e.tail<3>() = arm.orientation_weight * log;
  }

  void task_jacobian_from_frame(const Arm & arm, const ArmWork & work, Matrix & J)
  {
    J = work.J6.topRows(arm.m);
    if (arm.kind == TaskKind::POSE)
      J.bottomRows<3>() *= arm.orientation_weight;
  }

  void residual_jacobian(
    const Arm & arm, ArmWork & work, const Vector & q, const Target & target, TaskVector & e, Matrix & J)
  {
    pinocchio::computeFrameJacobian(
      arm.model, work.data, q, arm.frame_id, pinocchio::LOCAL_WORLD_ALIGNED, work.J6);
    residual(arm, work.data.oMf[arm.frame_id], target, e);
    task_jacobian_from_frame(arm, work, J);
  }

  void task_jacobian(const Arm & arm, ArmWork & work, const Vector & q, Matrix & J)
  {
    pinocchio::computeFrameJacobian(
      arm.model, work.data, q, arm.frame_id, pinocchio::LOCAL_WORLD_ALIGNED, work.J6);
    task_jacobian_from_frame(arm, work, J);
  }

  double tracking_error(const Arm & arm, ArmWork & work, const Vector & q, const Target & target, TaskVector & e)
  {
    residual(arm, placement(arm, work, q), target, e);
    return e.norm();
  }

  void integrate(const Arm & arm, const Vector & q, const Vector & v, Vector & out)
  {
    if (arm.is_vector_space) // every joint's nq == nv: Pinocchio's integrate is q + v
      out = q + v;
    else
      pinocchio::integrate(arm.model, q, v, out);
  }

  void difference(const Arm & arm, const Vector & q1, const Vector & q2, Vector & out)
  {
    if (arm.is_vector_space) // every joint's nq == nv: Pinocchio's difference is q2 - q1
      out = q2 - q1;
    else
      pinocchio::difference(arm.model, q1, q2, out);
  }

  void interpolate(const Arm & arm, const Vector & q1, const Vector & q2, double t, Vector & out)
  {
    pinocchio::interpolate(arm.model, q1, q2, t, out);
  }

  double distance(const Arm & arm, const Vector & q1, const Vector & q2, Vector & v)
  {
    difference(arm, q1, q2, v);
    return v.norm();
  }
} // namespace rik
