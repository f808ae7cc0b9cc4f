// Binding of the native TOPP-RA (topp.hpp): its options, the limit kinds and statuses as
// enums, and the result of each path field by field.
#include "python/binding.hpp"

#include "parallel.hpp"
#include "topp.hpp"

#include <nanobind/stl/optional.h>
#include <nanobind/stl/vector.h>

#include <cmath>
#include <memory>
#include <optional>
#include <vector>

namespace rik::python
{
  using namespace nb::literals;

  namespace
  {
    Vector positive_limits(const In1 & values, Index n, const char * name)
    {
      require(static_cast<Index>(values.shape(0)) == n, std::string(name) + " must have one limit per joint (nv)");
      Vector out = vector(values);
      for (Index j = 0; j < n; ++j)
        require(out[j] > 0 && std::isfinite(out[j]), std::string(name) + " must be positive and finite");
      return out;
    }

    /// Every spline segment of `breaks` cut into `parts` equal parts (numpy's linspace).
    std::vector<double> cut(const In1 & breaks, int parts)
    {
      require(parts >= 1, "grid_parts must be positive");
      const int K = static_cast<int>(breaks.shape(0));
      const double step = 1.0 / parts, * b = breaks.data();
      std::vector<double> grid(static_cast<std::size_t>(K - 1) * static_cast<std::size_t>(parts) + 1);
      std::size_t at = 0;
      for (int seg = 0; seg + 1 < K; ++seg)
        for (int j = 0; j < parts; ++j)
          grid[at++] = b[seg] + (j * step) * (b[seg + 1] - b[seg]);
      grid[at] = b[K - 1];
      return grid;
    }

    std::vector<ToppResult> topp_batch(
      const Arm * arm, const std::vector<In1> & breaks, const std::vector<InAny> & coefs,
      const std::vector<In1> & grids, const In1 & v_max, const In1 & a_max, std::optional<In1> tau,
      const ToppOptions & options, int threads, std::optional<std::vector<int>> grid_parts)
    {
      const std::size_t n = breaks.size();
      require(
        coefs.size() == n && (grid_parts ? grid_parts->size() == n : grids.size() == n),
        "breaks, coefs and grids (or grid_parts) must have one entry per path");
      const Index nv = static_cast<Index>(v_max.shape(0));
      const Vector vmax = positive_limits(v_max, nv, "v_max"), amax = positive_limits(a_max, nv, "a_max");
      Vector tmax;
      if (tau)
      {
        require(arm != nullptr, "torque limits need the arm");
        require(arm->nv == nv, "tau must have one limit per joint (nv)");
        tmax = positive_limits(*tau, nv, "tau");
      }
      std::vector<CubicView> views(n);
      std::vector<std::vector<double>> grid(n);
      for (std::size_t k = 0; k < n; ++k)
      {
        const int K = static_cast<int>(breaks[k].shape(0));
        require(K >= 2, "a spline needs two breaks at least");
        require(
          coefs[k].ndim() == 3 && coefs[k].shape(0) == 4 && static_cast<int>(coefs[k].shape(1)) == K - 1
            && static_cast<Index>(coefs[k].shape(2)) == nv,
          "coefs must have shape (4, K - 1, nv)");
        views[k] = {breaks[k].data(), K, coefs[k].data(), static_cast<int>(nv)};
        if (grid_parts)
          grid[k] = cut(breaks[k], (*grid_parts)[k]);
        else
        {
          require(grids[k].shape(0) >= 2, "a grid needs two points at least");
          grid[k].assign(grids[k].data(), grids[k].data() + grids[k].shape(0));
        }
        for (std::size_t i = 1; i < grid[k].size(); ++i)
          require(grid[k][i] > grid[k][i - 1], "grid points must increase");
      }
      std::vector<ToppResult> results(n);
      struct NoWork
      {
      };
      nb::gil_scoped_release release;
      parallel_for(
        n, threads, [] { return std::make_unique<NoWork>(); },
        [&](NoWork &, std::size_t k) {
          results[k] = topp(views[k], grid[k], vmax, amax, tau ? &tmax : nullptr, arm, options);
        });
      return results;
    }
  } // namespace

  void bind_topp(nb::module_ & m)
  {
    nb::enum_<LimitKind>(m, "LimitKind", "A kind of limit on the timed profile.")
      .value("VELOCITY", LimitKind::VELOCITY)
      .value("ACCELERATION", LimitKind::ACCELERATION)
      .value("TORQUE", LimitKind::TORQUE);
    nb::enum_<ToppStatus>(m, "ToppStatus", "How a TOPP-RA run ended.")
      .value("OK", ToppStatus::OK)
      .value("GRAVITY", ToppStatus::GRAVITY)
      .value("INFEASIBLE", ToppStatus::INFEASIBLE)
      .value("CHECK_CAP", ToppStatus::CHECK_CAP);

    nb::class_<ToppOptions>(m, "ToppOptions", "Options of the native TOPP-RA (topp.hpp).")
      .def(nb::init<>())
      .def_rw("continuous", &ToppOptions::continuous)
      .def_rw("seam_tolerance", &ToppOptions::seam_tolerance)
      .def_rw("check_points", &ToppOptions::check_points)
      .def_rw("margin", &ToppOptions::margin)
      .def_rw("margin_check", &ToppOptions::margin_check)
      .def_rw("max_tightenings", &ToppOptions::max_tightenings)
      .def_rw("active_tolerance", &ToppOptions::active_tolerance);

    nb::class_<ToppActive>(m, "ToppActive", "A limit active on the profile, within active_tolerance of its bound.")
      .def_ro("kind", &ToppActive::kind)
      .def_ro("joint", &ToppActive::joint)
      .def_ro("s_first", &ToppActive::s_first, "first active gridpoint s [m]")
      .def_ro("s_last", &ToppActive::s_last, "last active gridpoint s [m]")
      .def_ro("length", &ToppActive::length, "the s measure where it is active [m]");

    nb::class_<ToppResult>(m, "ToppResult", "The time-optimal profile of one path, or why there is none.")
      .def_ro("status", &ToppResult::status)
      .def_prop_ro("grid", [](const ToppResult & r) { return owned(r.grid.data(), {r.grid.size()}); }, "(M,) s [m]", nb::rv_policy::move)
      .def_prop_ro("sd", [](const ToppResult & r) { return owned(r.sd.data(), {r.sd.size()}); }, "(M,) ds/dt [m/s]", nb::rv_policy::move)
      .def_ro("duration", &ToppResult::duration, "[s]")
      .def_ro("seam_speed", &ToppResult::seam_speed, "ds/dt at s = 0 [m/s]")
      .def_ro("tightenings", &ToppResult::tightenings)
      .def_ro("backward_passes", &ToppResult::backward_passes)
      .def_ro("max_ratio", &ToppResult::max_ratio, "largest value / limit on the check points")
      .def_ro("fail_kind", &ToppResult::fail_kind)
      .def_ro("fail_joint", &ToppResult::fail_joint)
      .def_ro("fail_s", &ToppResult::fail_s, "[m]")
      .def_ro("fail_value", &ToppResult::fail_value, "GRAVITY: |g_j| [N m]")
      .def_ro("active", &ToppResult::active, "active limits, the longest first");

    m.def(
      "topp_batch", &topp_batch, "arm"_a.none(), "breaks"_a, "coefs"_a, "grids"_a, "v_max"_a, "a_max"_a,
      "tau"_a.none(), "options"_a, "threads"_a = 1, "grid_parts"_a.none() = nb::none(),
      "TOPP-RA of each periodic cubic spline (breaks (K,), coefs (4, K-1, nv)) on its grid (or, given "
      "grid_parts, on every spline segment cut into that many equal parts): one ToppResult each.");
  }
} // namespace rik::python
