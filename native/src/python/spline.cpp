// Binding of the periodic spline refinement of Q-loops (spline.hpp).
#include "python/binding.hpp"

#include "loop.hpp"
#include "newton.hpp"
#include "parallel.hpp"
#include "spline.hpp"

#include <nanobind/stl/vector.h>

#include <chrono>
#include <memory>
#include <vector>

namespace rik::python
{
  using namespace nb::literals;

  namespace
  {
    std::vector<SplineResult> smooth_loop_batch(
      const Arm & arm,
      const Loop & loop,
      const std::vector<In1> & s_list,
      const std::vector<In2> & q_list,
      double tolerance,
      const NewtonOptions & newton_options,
      int points,
      int max_inserted,
      int threads)
    {
      const NewtonOptions options = newton_options;
      options.validate();
      require(points >= 2, "points must be at least 2");
      require(s_list.size() == q_list.size(), "one s array per q array");
      require(loop.dim() == arm.target_size, "the loop's points must be the arm's targets");
      const std::size_t n = s_list.size(), nq = static_cast<std::size_t>(arm.nq);
      std::vector<std::vector<double>> S(n), Q(n);
      for (std::size_t i = 0; i < n; ++i)
      {
        check_configurations(arm, q_list[i], "q");
        require(s_list[i].shape(0) == q_list[i].shape(0) && s_list[i].shape(0) >= 2, "s (K,) and q (K, nq), K >= 2");
        S[i].assign(s_list[i].data(), s_list[i].data() + s_list[i].shape(0));
        Q[i].assign(q_list[i].data(), q_list[i].data() + q_list[i].shape(0) * nq);
      }
      std::vector<SplineResult> results(n);
      struct Work
      {
        explicit Work(const Arm & arm) : kin(arm), newton(arm) {}
        ArmWork kin;
        NewtonWork newton;
      };
      nb::gil_scoped_release release;
      parallel_for(
        n, threads, [&] { return std::make_unique<Work>(arm); },
        [&](Work & work, std::size_t i) {
          const auto start = std::chrono::steady_clock::now();
          results[i] =
            smooth_loop(arm, work.kin, work.newton, loop, S[i], Q[i], tolerance, options, points, max_inserted);
          if (results[i].status != SplineStatus::OK)
            results[i].p.clear(), results[i].coefs.clear();
          results[i].seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        });
      return results;
    }

    /// (K, columns) of a row-major buffer with K rows; (0, 0) when empty.
    nb::ndarray<nb::numpy, double> rows_of(const std::vector<double> & values, std::size_t K)
    {
      const std::size_t columns = K == 0 ? 0 : values.size() / K;
      return owned(values.data(), {values.empty() ? 0 : K, columns});
    }
  } // namespace

  void bind_spline(nb::module_ & m)
  {
    nb::enum_<SplineStatus>(m, "SplineStatus", "How a refinement ended: OK, NEWTON_FAILED or EXHAUSTED.")
      .value("OK", SplineStatus::OK)
      .value("NEWTON_FAILED", SplineStatus::NEWTON_FAILED)
      .value("EXHAUSTED", SplineStatus::EXHAUSTED);

    nb::class_<SplineResult>(m, "SplineResult", "The periodic spline refinement of one Q-loop.")
      .def_ro("status", &SplineResult::status)
      .def_prop_ro("s", [](const SplineResult & r) { return owned(r.s.data(), {r.s.size()}); }, "(K,) nodes [m]", nb::rv_policy::move)
      .def_prop_ro("q", [](const SplineResult & r) { return rows_of(r.q, r.s.size()); }, "(K, nq) node configurations", nb::rv_policy::move)
      .def_prop_ro(
        "p", [](const SplineResult & r) { return rows_of(r.p, r.s.size()); }, "(K, nv) joint coordinates (empty unless OK)", nb::rv_policy::move)
      .def_prop_ro(
        "coefs",
        [](const SplineResult & r) {
          const std::size_t K1 = r.s.size() > 1 ? r.s.size() - 1 : 0;
          const std::size_t nv = K1 == 0 || r.coefs.empty() ? 0 : r.coefs.size() / (4 * K1);
          return owned(r.coefs.data(), {4, nv == 0 ? 0 : K1, nv});
        },
        "(4, K - 1, nv) of p - ramp, highest power first (empty unless OK)", nb::rv_policy::move)
      .def_ro("max_error", &SplineResult::max_error, "[m]")
      .def_ro("s_at_max", &SplineResult::s_at_max, "[m]")
      .def_ro("inserted", &SplineResult::inserted)
      .def_ro("fail_s", &SplineResult::fail_s, "where a failed refinement stopped [m]")
      .def_ro("fail_value", &SplineResult::fail_value, "its Newton residual or tracking error [m]")
      .def_ro("rounds", &SplineResult::rounds)
      .def_ro("seconds", &SplineResult::seconds, "wall time of this refinement [s]")
      .def_ro("limit_excess", &SplineResult::limit_excess, "largest excess beyond the position limits [rad or m]")
      .def_ro("certified", &SplineResult::certified, "segment checks settled by the error bound");

    m.def(
      "smooth_loop_batch", &smooth_loop_batch, "arm"_a, "loop"_a, "s"_a, "q"_a, "tolerance"_a, "options"_a,
      "points"_a = 16, "max_inserted"_a = 200, "threads"_a = 1,
      "The periodic spline refinement of each Q-loop (s[i] (K,), q[i] (K, nq)): one SplineResult each.");
  }
} // namespace rik::python
