// A minimal test harness for the core's unit tests (no framework): RIK_TEST registers a
// function, CHECK and CHECK_NEAR record a failure with its file, line and values, and
// main() runs every test, prints each failure and the counts, and fails if any test did.
#pragma once

#include "arm.hpp"

#include <pinocchio/multibody/model.hpp>

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace rik::test
{
  struct Case
  {
    const char * name;
    void (*run)();
  };

  std::vector<Case> & registry();

  struct Register
  {
    Register(const char * name, void (*run)()) { registry().push_back({name, run}); }
  };

  struct Failure : std::runtime_error
  {
    using std::runtime_error::runtime_error;
  };

  [[noreturn]] inline void fail(const char * file, int line, const std::string & what)
  {
    std::ostringstream out;
    out << file << ":" << line << ": " << what;
    throw Failure(out.str());
  }

  /// An n-link planar pendulum: revolute z joints, unit links along x, the tip frame at the end.
  pinocchio::Model pendulum(int n);
  /// A 7-joint spatial arm (alternating z, y axes, 0.3 m links), the tip frame at the end.
  pinocchio::Model spatial_arm();
  /// The core's arm of a model, tip frame and task map.
  Arm arm_of(const pinocchio::Model & model, TaskKind kind);
} // namespace rik::test

#define RIK_TEST(name)                                                                                   \
  static void name();                                                                                    \
  static const ::rik::test::Register register_##name(#name, &name);                                      \
  static void name()

#define CHECK(condition)                                                                                 \
  do                                                                                                     \
  {                                                                                                      \
    if (!(condition))                                                                                    \
      ::rik::test::fail(__FILE__, __LINE__, "CHECK(" #condition ") failed");                            \
  } while (0)

#define CHECK_NEAR(a, b, tolerance)                                                                      \
  do                                                                                                     \
  {                                                                                                      \
    const double check_a = (a), check_b = (b);                                                           \
    if (!(std::abs(check_a - check_b) <= (tolerance)))                                                   \
    {                                                                                                    \
      std::ostringstream check_out;                                                                      \
      check_out << "CHECK_NEAR(" #a ", " #b ") failed: " << check_a << " vs " << check_b << " (|diff| " \
                << std::abs(check_a - check_b) << " > " << (tolerance) << ")";                           \
      ::rik::test::fail(__FILE__, __LINE__, check_out.str());                                            \
    }                                                                                                    \
  } while (0)
