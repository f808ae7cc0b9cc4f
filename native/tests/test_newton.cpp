// Newton with null-space optimisation (newton.hpp): convergence to the target and the joint
// limits it keeps.
#include "check.hpp"

#include "newton.hpp"

namespace
{
  rik::Target target_xy(double x, double y)
  {
    rik::Target t(2);
    t << x, y;
    return t;
  }
} // namespace

RIK_TEST(newton_reaches_the_target_within_its_tolerance)
{
  const rik::Arm arm = rik::test::arm_of(rik::test::pendulum(5), rik::TaskKind::XY);
  rik::ArmWork kin(arm);
  rik::NewtonWork work(arm);
  rik::NewtonOptions options;
  const Eigen::VectorXd start = Eigen::VectorXd::Constant(5, 0.4);
  const rik::Target target = target_xy(3.5, 0.1);
  const rik::NewtonResult result = rik::newton_solve(arm, kin, work, options, start, target, nullptr, 0);
  CHECK(result.converged);
  rik::TaskVector e;
  CHECK(rik::tracking_error(arm, kin, work.q, target, e) <= options.tolerance);
  CHECK(result.iterations >= 1 && result.iterations <= options.max_iterations);
}

RIK_TEST(newton_keeps_the_joint_limits)
{
  const rik::Arm arm = rik::test::arm_of(rik::test::pendulum(3), rik::TaskKind::XY);
  rik::ArmWork kin(arm);
  rik::NewtonWork work(arm);
  rik::NewtonOptions options;
  const Eigen::Vector3d start(0.1, 0.2, 0.3);
  // far to the left: the unlimited solution would need |q_1| beyond 3 rad for some starts
  const rik::Target target = target_xy(-2.5, 0.3);
  rik::newton_solve(arm, kin, work, options, start, target, nullptr, 0);
  for (int i = 0; i < 3; ++i)
    CHECK(work.q[i] >= -3.0 - 1e-12 && work.q[i] <= 3.0 + 1e-12);
}

RIK_TEST(newton_fails_on_an_unreachable_target)
{
  const rik::Arm arm = rik::test::arm_of(rik::test::pendulum(3), rik::TaskKind::XY);
  rik::ArmWork kin(arm);
  rik::NewtonWork work(arm);
  const rik::NewtonResult result =
    rik::newton_solve(arm, kin, work, rik::NewtonOptions(), Eigen::Vector3d(0.1, 0.2, 0.3), target_xy(5.0, 0.0), nullptr, 0);
  CHECK(!result.converged);
  CHECK(result.error >= 2.0 - 1e-9); // the reach is 3 m: at least 2 m short
}
