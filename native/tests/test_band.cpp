// The elastic band (band.hpp): closure of the Q-loop, the pointwise tracking bound of a
// converged loop, and the stop rules (stalled, node cap, rejected entry).
#include "check.hpp"

#include "band.hpp"
#include "loop.hpp"
#include "newton.hpp"

namespace
{
  struct Problem
  {
    rik::Arm arm;
    rik::Loop loop;
    Eigen::VectorXd q0;
  };

  /// The main job's loop: pend5 out and back from (3.5, 0.1) to (3.5, 1.1), q0 on x(0).
  Problem pendulum_line()
  {
    rik::Arm arm = rik::test::arm_of(rik::test::pendulum(5), rik::TaskKind::XY);
    rik::Matrix vertices(2, 2);
    vertices << 3.5, 0.1, 3.5, 1.1;
    rik::Loop loop = rik::Loop::polygon(vertices);
    rik::ArmWork kin(arm);
    rik::NewtonWork newton(arm);
    rik::Target x0;
    loop.point(0.0, x0);
    const rik::NewtonResult found =
      rik::newton_solve(arm, kin, newton, rik::NewtonOptions(), Eigen::VectorXd::Constant(5, 0.3), x0, nullptr, 0);
    if (!found.converged)
      throw std::runtime_error("no entry configuration on x(0)");
    return {std::move(arm), std::move(loop), newton.q};
  }

  /// Largest ||x(s) - k(q(s))|| over `points` steps of every segment, q(s) interpolated.
  double dense_error(const Problem & p, const rik::BandResult & r, int points)
  {
    rik::ArmWork kin(p.arm);
    Eigen::VectorXd q(p.arm.nq);
    rik::Target x;
    rik::TaskVector e;
    double worst = 0.0;
    for (std::size_t k = 0; k + 1 < r.s.size(); ++k)
      for (int i = 0; i <= points; ++i)
      {
        const double t = static_cast<double>(i) / points;
        rik::interpolate(p.arm, r.q[k], r.q[k + 1], t, q);
        p.loop.point(r.s[k] + t * (r.s[k + 1] - r.s[k]), x);
        worst = std::max(worst, rik::tracking_error(p.arm, kin, q, x, e));
      }
    return worst;
  }
} // namespace

RIK_TEST(band_converges_closed_and_within_its_tolerance_everywhere)
{
  const Problem p = pendulum_line();
  const rik::BandOptions options;
  rik::BandWork work(p.arm, options);
  CHECK(rik::uses_bound(p.arm, p.loop, options)); // the certified rule
  const rik::BandResult r = rik::solve_band(p.arm, p.loop, options, p.q0, work);
  CHECK(r.status == rik::Status::CONVERGED);
  // closure: the Q-loop starts and ends at the same (polished) entry, at s = 0 and s_max
  CHECK(r.s.front() == 0.0 && r.s.back() == p.loop.s_max());
  CHECK((r.q.front() - r.q.back()).norm() == 0.0);
  CHECK(r.max_error <= options.tolerance);
  // the bound certifies the loop pointwise: a grid 64 times finer stays within tolerance
  CHECK(dense_error(p, r, 64) <= options.tolerance);
  // L is the sum of the node-to-node distances
  double length = 0.0;
  for (std::size_t k = 0; k + 1 < r.q.size(); ++k)
    length += (r.q[k + 1] - r.q[k]).norm();
  CHECK_NEAR(r.length_rad, length, 1e-12 * length);
  CHECK(r.x.rows() == static_cast<Eigen::Index>(r.s.size()) && r.x.cols() == 2);
}

RIK_TEST(band_stalls_on_a_segment_shorter_than_min_segment)
{
  const Problem p = pendulum_line();
  rik::BandOptions options;
  options.tolerance = 1e-6;
  options.min_segment = 0.3; // segments of the 2 m loop may not be split below 0.3 m
  rik::BandWork work(p.arm, options);
  const rik::BandResult r = rik::solve_band(p.arm, p.loop, options, p.q0, work);
  CHECK(r.status == rik::Status::STALLED);
  // the rule: the worst segment is not split where a piece would be shorter than min_segment
  for (std::size_t k = 0; k + 1 < r.s.size(); ++k)
    CHECK(r.s[k + 1] - r.s[k] >= options.min_segment);
  CHECK(r.max_error > options.tolerance);
  CHECK(r.message.find("cannot be split further") != std::string::npos);
}

RIK_TEST(band_stops_at_the_node_cap)
{
  const Problem p = pendulum_line();
  rik::BandOptions options;
  options.tolerance = 1e-7;
  options.max_nodes = 6;
  rik::BandWork work(p.arm, options);
  const rik::BandResult r = rik::solve_band(p.arm, p.loop, options, p.q0, work);
  CHECK(r.status == rik::Status::NODE_CAP);
  CHECK(static_cast<int>(r.s.size()) == options.max_nodes);
}

RIK_TEST(band_rejects_an_entry_off_the_loop)
{
  const Problem p = pendulum_line();
  const rik::BandOptions options;
  rik::BandWork work(p.arm, options);
  const rik::BandResult r =
    rik::solve_band(p.arm, p.loop, options, Eigen::VectorXd::Constant(5, 1.0), work);
  CHECK(r.status == rik::Status::REJECTED);
  CHECK(!r.message.empty());
}

RIK_TEST(band_options_refuse_bad_values)
{
  rik::BandOptions options;
  options.continuation_max = 1; // below continuation = 4
  bool refused = false;
  try
  {
    options.validate();
  }
  catch (const std::invalid_argument &)
  {
    refused = true;
  }
  CHECK(refused);
}
