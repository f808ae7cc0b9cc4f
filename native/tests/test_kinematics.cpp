// FK and task Jacobians of the core (arm.hpp) against Pinocchio's own algorithms, and the
// Jacobian against central finite differences of the task map.
#include "check.hpp"

#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>

#include <random>

namespace
{
  using rik::Arm;
  using rik::ArmWork;

  Eigen::VectorXd random_q(const Arm & arm, std::mt19937 & rng)
  {
    std::uniform_real_distribution<double> angle(-3.0, 3.0);
    Eigen::VectorXd q(arm.nq);
    for (int i = 0; i < arm.nq; ++i)
      q[i] = angle(rng);
    return q;
  }

  void check_fk(const pinocchio::Model & model, rik::TaskKind kind)
  {
    const Arm arm = rik::test::arm_of(model, kind);
    ArmWork work(arm);
    pinocchio::Data data(model);
    std::mt19937 rng(1);
    for (int trial = 0; trial < 50; ++trial)
    {
      const Eigen::VectorXd q = random_q(arm, rng);
      const rik::SE3 & M = rik::placement(arm, work, q);
      pinocchio::framesForwardKinematics(model, data, q);
      const pinocchio::SE3 & ref = data.oMf[arm.frame_id];
      CHECK((M.translation() - ref.translation()).norm() <= 1e-14);
      CHECK((M.rotation() - ref.rotation()).norm() <= 1e-14);
    }
  }

  void check_jacobian(const pinocchio::Model & model, rik::TaskKind kind)
  {
    const Arm arm = rik::test::arm_of(model, kind);
    ArmWork work(arm);
    pinocchio::Data data(model);
    std::mt19937 rng(2);
    rik::Matrix J(arm.m, arm.nv);
    pinocchio::Data::Matrix6x J6 = pinocchio::Data::Matrix6x::Zero(6, model.nv);
    for (int trial = 0; trial < 20; ++trial)
    {
      const Eigen::VectorXd q = random_q(arm, rng);
      rik::task_jacobian(arm, work, q, J);
      J6.setZero();
      pinocchio::computeFrameJacobian(model, data, q, arm.frame_id, pinocchio::LOCAL_WORLD_ALIGNED, J6);
      // translation rows are Pinocchio's; the pose map's angular rows are w times its
      const int rows = kind == rik::TaskKind::XY ? 2 : 3;
      CHECK((J.topRows(rows) - J6.topRows(rows)).norm() <= 1e-13);
      if (kind == rik::TaskKind::POSE)
        CHECK((J.bottomRows(3) - arm.orientation_weight * J6.bottomRows(3)).norm() <= 1e-13);
      // translation rows against central differences of the tip position
      const double h = 1e-6;
      for (int j = 0; j < arm.nv; ++j)
      {
        Eigen::VectorXd dq = Eigen::VectorXd::Zero(arm.nv), plus(arm.nq), minus(arm.nq);
        dq[j] = h;
        pinocchio::integrate(model, q, dq, plus);
        pinocchio::integrate(model, q, -dq, minus);
        const Eigen::Vector3d p_plus = rik::placement(arm, work, plus).translation();
        const Eigen::Vector3d p_minus = rik::placement(arm, work, minus).translation();
        const Eigen::Vector3d column = (p_plus - p_minus) / (2 * h);
        CHECK((J.col(j).head(rows) - column.head(rows)).norm() <= 1e-7);
      }
    }
  }
} // namespace

RIK_TEST(fk_of_a_planar_pendulum_is_pinocchio_s)
{
  check_fk(rik::test::pendulum(5), rik::TaskKind::XY);
}

RIK_TEST(fk_of_a_spatial_arm_is_pinocchio_s)
{
  check_fk(rik::test::spatial_arm(), rik::TaskKind::POSE);
}

RIK_TEST(fk_of_the_pendulum_is_the_closed_form)
{ // tip = sum_k (cos, sin)(q_1 + ... + q_k), unit links
  const Arm arm = rik::test::arm_of(rik::test::pendulum(4), rik::TaskKind::XY);
  ArmWork work(arm);
  const Eigen::Vector4d q(0.3, -1.1, 0.7, 2.0);
  double angle = 0, x = 0, y = 0;
  for (int k = 0; k < 4; ++k)
  {
    angle += q[k];
    x += std::cos(angle);
    y += std::sin(angle);
  }
  const rik::SE3 & M = rik::placement(arm, work, q);
  CHECK_NEAR(M.translation()[0], x, 1e-14);
  CHECK_NEAR(M.translation()[1], y, 1e-14);
}

RIK_TEST(xy_jacobian_is_pinocchio_s_and_the_finite_differences)
{
  check_jacobian(rik::test::pendulum(5), rik::TaskKind::XY);
}

RIK_TEST(xyz_jacobian_is_pinocchio_s_and_the_finite_differences)
{
  check_jacobian(rik::test::spatial_arm(), rik::TaskKind::XYZ);
}

RIK_TEST(pose_jacobian_is_pinocchio_s_and_the_finite_differences)
{
  check_jacobian(rik::test::spatial_arm(), rik::TaskKind::POSE);
}
