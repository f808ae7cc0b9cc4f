// Binding of Newton (newton.hpp) and the elastic band (band.hpp): their options and results
// field by field, the stop reasons as an enum, and the batched calls over threads.
#include "python/binding.hpp"

#include "band.hpp"
#include "loop.hpp"
#include "newton.hpp"
#include "parallel.hpp"

#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <memory>
#include <vector>

namespace rik::python
{
  using namespace nb::literals;

  namespace
  {
    /// N Newton runs: final configurations (N, nq), convergence, residuals [m], iterations.
    struct NewtonBatch
    {
      RowMatrix q;
      Eigen::Array<bool, Eigen::Dynamic, 1> converged;
      Vector errors;
      Eigen::Array<int, Eigen::Dynamic, 1> iterations;
    };

    std::vector<BandResult> solve_band_batch(
      const Arm & arm, const Loop & loop, const In2 & Q0, const BandOptions & band_options, int threads)
    {
      const BandOptions options = band_options; // a copy: Python may edit its object meanwhile
      check_configurations(arm, Q0, "Q0");
      require(
        loop.dim() == arm.target_size, "the loop's points have " + std::to_string(loop.dim())
                                         + " coordinates but the task map takes targets of "
                                         + std::to_string(arm.target_size));
      options.validate();
      std::vector<BandResult> results(Q0.shape(0));
      nb::gil_scoped_release release;
      parallel_for(
        results.size(), threads, [&] { return std::make_unique<BandWork>(arm, options); },
        [&](BandWork & work, std::size_t i) {
          const double cpu = thread_cpu_seconds(), wall = wall_seconds();
          BandResult & out = results[i] = solve_band(arm, loop, options, row(Q0, i), work);
          out.cpu_seconds = thread_cpu_seconds() - cpu;
          out.wall_seconds = wall_seconds() - wall;
        });
      return results;
    }

    NewtonBatch newton_batch(
      const Arm & arm,
      const In2 & starts,
      const In2 & targets,
      const std::vector<In2> & anchors,
      const NewtonOptions & newton_options,
      int threads)
    {
      const NewtonOptions options = newton_options;
      check_configurations(arm, starts, "starts");
      options.validate();
      const std::size_t n = starts.shape(0), t = static_cast<std::size_t>(arm.target_size);
      require(
        targets.shape(0) == n && targets.shape(1) == t,
        "targets must have shape (N, target_size) with target_size = " + std::to_string(t));
      require(anchors.size() <= static_cast<std::size_t>(kMaxAnchors), "at most 4 anchor arrays");
      for (const In2 & a : anchors)
      {
        check_configurations(arm, a, "anchors");
        require(a.shape(0) == n, "each anchor array must have one row per start");
      }
      const Index rows = static_cast<Index>(n), nq = arm.nq;
      NewtonBatch out{RowMatrix(rows, nq), {}, Vector(rows), {}};
      out.converged.resize(rows);
      out.iterations.resize(rows);
      struct Work
      {
        explicit Work(const Arm & arm) : kin(arm), newton(arm) {}
        ArmWork kin;
        NewtonWork newton;
        Target target;
      };
      nb::gil_scoped_release release;
      parallel_for(
        n, threads, [&] { return std::make_unique<Work>(arm); },
        [&](Work & work, std::size_t i) {
          work.target = row(targets, i);
          const double * anchor_rows[kMaxAnchors];
          for (std::size_t a = 0; a < anchors.size(); ++a)
            anchor_rows[a] = anchors[a].data() + i * static_cast<std::size_t>(nq);
          const NewtonResult result = newton_solve(
            arm, work.kin, work.newton, options, row(starts, i), work.target, anchor_rows,
            static_cast<int>(anchors.size()));
          const Index k = static_cast<Index>(i);
          out.q.row(k) = work.newton.q.transpose();
          out.converged[k] = result.converged;
          out.errors[k] = result.error;
          out.iterations[k] = result.iterations;
        });
      return out;
    }

    RowMatrix node_matrix(const BandResult & r)
    {
      const Index nq = r.q.empty() ? 0 : r.q.front().size();
      RowMatrix q(static_cast<Index>(r.q.size()), nq);
      for (std::size_t k = 0; k < r.q.size(); ++k)
        q.row(static_cast<Index>(k)) = r.q[k].transpose();
      return q;
    }
  } // namespace

  void bind_band(nb::module_ & m)
  {
    nb::enum_<Status>(m, "Status", "Why the band stopped: rik_pin.solver.StopReason by member name.")
      .value("CONVERGED", Status::CONVERGED)
      .value("JOINT_LIMITS", Status::JOINT_LIMITS)
      .value("NEWTON_FAILED", Status::NEWTON_FAILED)
      .value("NODE_CAP", Status::NODE_CAP)
      .value("REJECTED", Status::REJECTED)
      .value("STALLED", Status::STALLED);
    nb::enum_<Criterion>(m, "Criterion", "The band's stopping rule: MAX or INTEGRAL tracking error.")
      .value("MAX", Criterion::MAX)
      .value("INTEGRAL", Criterion::INTEGRAL);
    nb::enum_<Tracking>(m, "Tracking", "How a segment's tracking error is checked: BOUND or GRID.")
      .value("BOUND", Tracking::BOUND)
      .value("GRID", Tracking::GRID);

    nb::class_<NewtonOptions>(m, "NewtonOptions", "The fields of rik_pin.solver.NewtonOptions.")
      .def(nb::init<>())
      .def_rw("tolerance", &NewtonOptions::tolerance)
      .def_rw("max_iterations", &NewtonOptions::max_iterations)
      .def_rw("xi", &NewtonOptions::xi)
      .def_rw("eta", &NewtonOptions::eta)
      .def_rw("eta_decay", &NewtonOptions::eta_decay)
      .def_rw("max_step", &NewtonOptions::max_step, nb::arg().none())
      .def_rw("damping", &NewtonOptions::damping)
      .def_rw("joint_limits", &NewtonOptions::joint_limits)
      .def("validate", &NewtonOptions::validate);

    nb::class_<BandOptions>(m, "BandOptions", "The fields of rik_pin.solver.BandOptions, Newton's nested.")
      .def(nb::init<>())
      .def_rw("tolerance", &BandOptions::tolerance)
      .def_rw("criterion", &BandOptions::criterion)
      .def_rw("newton", &BandOptions::newton)
      .def_rw("max_nodes", &BandOptions::max_nodes)
      .def_rw("points_per_segment", &BandOptions::points_per_segment)
      .def_rw("resolution", &BandOptions::resolution)
      .def_rw("min_segment", &BandOptions::min_segment)
      .def_rw("entry_tolerance", &BandOptions::entry_tolerance)
      .def_rw("continuation", &BandOptions::continuation)
      .def_rw("continuation_max", &BandOptions::continuation_max)
      .def_rw("tracking", &BandOptions::tracking)
      .def_rw("bound_points", &BandOptions::bound_points)
      .def_rw("bound_samples", &BandOptions::bound_samples)
      .def("validate", &BandOptions::validate);

    nb::class_<BandResult>(m, "BandResult", "One solved band: the Q-loop's nodes, its length and why it stopped.")
      .def_ro("status", &BandResult::status)
      .def_ro("message", &BandResult::message)
      .def_prop_ro(
        "s", [](const BandResult & r) { return owned(r.s.data(), {r.s.size()}); }, "(K,) node s [m]", nb::rv_policy::move)
      .def_prop_ro("q", &node_matrix, "(K, nq) node configurations", nb::rv_policy::move)
      .def_ro("x", &BandResult::x, "(K, target_size) loop points at the nodes")
      .def_ro("length_rad", &BandResult::length_rad)
      .def_ro("max_error", &BandResult::max_error)
      .def_ro("integral_error", &BandResult::integral_error)
      .def_ro("newton_iterations", &BandResult::newton_iterations)
      .def_ro("band_steps", &BandResult::band_steps)
      .def_ro("recovered_steps", &BandResult::recovered_steps)
      .def_ro("fk_calls", &BandResult::fk_calls, "tip placements evaluated by the tracking check")
      .def_ro("q_m", &BandResult::q_m, "(nq,) the first band node, NaN if no step was taken")
      .def_ro("cpu_seconds", &BandResult::cpu_seconds, "its thread's CPU time of this solve [s]")
      .def_ro("wall_seconds", &BandResult::wall_seconds, "steady wall time of this solve [s]");

    nb::class_<NewtonBatch>(m, "NewtonBatch", "N Newton runs.")
      .def_ro("q", &NewtonBatch::q, "(N, nq) final configurations")
      .def_ro("converged", &NewtonBatch::converged, "(N,)")
      .def_ro("errors", &NewtonBatch::errors, "(N,) final residual norms [m]")
      .def_ro("iterations", &NewtonBatch::iterations, "(N,)");

    m.def(
      "solve_band", &solve_band_batch, "arm"_a, "loop"_a, "Q0"_a, "options"_a, "threads"_a = 1,
      "Solve the band from each entry Q0[i] (N, nq) over `threads` threads (GIL released): one BandResult each.");
    m.def(
      "newton_batch", &newton_batch, "arm"_a, "starts"_a, "targets"_a, "anchors"_a, "options"_a, "threads"_a = 1,
      "newton_solve from each start (N, nq) to its target (N, target_size), anchored at each anchor array (N, nq).");
  }
} // namespace rik::python
