// Runs every registered unit test of the core; exit status 1 if any fails.
#include "check.hpp"

#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/multibody/joint/joints.hpp>
#include <pinocchio/serialization/model.hpp>

#include <exception>
#include <iostream>

namespace rik::test
{
  std::vector<Case> & registry()
  {
    static std::vector<Case> cases;
    return cases;
  }

  namespace
  {
    template<typename Joint>
    pinocchio::JointIndex add(pinocchio::Model & model, pinocchio::JointIndex parent, const pinocchio::SE3 & at,
                               const std::string & name)
    {
      const pinocchio::JointIndex j = model.addJoint(parent, Joint(), at, name);
      model.lowerPositionLimit[model.idx_qs[j]] = -3.0;
      model.upperPositionLimit[model.idx_qs[j]] = 3.0;
      const pinocchio::Inertia inertia(1.0, Eigen::Vector3d(0.15, 0, 0), pinocchio::Symmetric3(0.01, 0.0, 0.01, 0.0, 0.0, 0.01));
      model.appendBodyToJoint(j, inertia);
      model.addJointFrame(j);
      return j;
    }

    void finish(pinocchio::Model & model, pinocchio::JointIndex last, const Eigen::Vector3d & tip)
    {
      model.addFrame(pinocchio::Frame(
        "tip", last, model.getFrameId(model.names[last]),
        pinocchio::SE3(Eigen::Matrix3d::Identity(), tip), pinocchio::OP_FRAME));
    }
  } // namespace

  pinocchio::Model pendulum(int n)
  {
    pinocchio::Model model;
    pinocchio::JointIndex parent = 0;
    for (int i = 0; i < n; ++i)
      parent = add<pinocchio::JointModelRZ>(
        model, parent, pinocchio::SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(i == 0 ? 0.0 : 1.0, 0, 0)),
        "joint" + std::to_string(i + 1));
    finish(model, parent, Eigen::Vector3d(1.0, 0, 0));
    return model;
  }

  pinocchio::Model spatial_arm()
  {
    pinocchio::Model model;
    pinocchio::JointIndex parent = 0;
    for (int i = 0; i < 7; ++i)
    {
      const pinocchio::SE3 at(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, i == 0 ? 0.0 : 0.3));
      const std::string name = "joint" + std::to_string(i + 1);
      parent = i % 2 == 0 ? add<pinocchio::JointModelRZ>(model, parent, at, name)
                          : add<pinocchio::JointModelRY>(model, parent, at, name);
    }
    finish(model, parent, Eigen::Vector3d(0, 0, 0.2));
    return model;
  }

  Arm arm_of(const pinocchio::Model & model, TaskKind kind)
  {
    return Arm(model.saveToString(), static_cast<int>(model.getFrameId("tip")), kind, 0.1);
  }
} // namespace rik::test

int main()
{
  int failed = 0;
  const auto & cases = rik::test::registry();
  for (const auto & test : cases)
  {
    try
    {
      test.run();
      std::cout << "ok      " << test.name << "\n";
    }
    catch (const std::exception & error)
    {
      ++failed;
      std::cout << "FAILED  " << test.name << ": " << error.what() << "\n";
    }
  }
  std::cout << cases.size() << " C++ tests, " << cases.size() - failed << " passed, " << failed << " failed\n";
  return failed == 0 ? 0 : 1;
}
