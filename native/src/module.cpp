// The nanobind boundary of the native backend: a flat API of a few functions.
//
// Arrays come in as C-contiguous float64 numpy arrays (converted if needed) and go out as
// new numpy arrays; the long calls release the GIL and split their N items over `threads`
// std::threads, each with its own pinocchio::Data and workspaces.
#include "arm.hpp"
#include "band.hpp"
#include "loop.hpp"
#include "newton.hpp"
#include "parallel.hpp"
#include "scores.hpp"
#include "spline.hpp"
#include "topp.hpp"

#include <pinocchio/config.hpp>

#include <boost/version.hpp>

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace nb = nanobind;
using namespace nb::literals;

namespace
{
  using rik::Index;
  using rik::Vector;

  using In1 = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
  using In2 = nb::ndarray<const double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
  using InAny = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;

  template<typename T>
  nb::ndarray<nb::numpy, T> to_numpy(std::vector<T> && values, std::initializer_list<std::size_t> shape)
  {
    auto * heap = new std::vector<T>(std::move(values));
    nb::capsule owner(heap, [](void * p) noexcept { delete static_cast<std::vector<T> *>(p); });
    return nb::ndarray<nb::numpy, T>(heap->data(), shape, owner);
  }

  void require(bool condition, const std::string & message)
  {
    if (!condition)
      throw nb::value_error(message.c_str());
  }

  void check_configurations(const rik::Arm & arm, const In2 & Q, const char * name)
  {
    require(
      static_cast<int>(Q.shape(1)) == arm.nq,
      std::string(name) + " must have shape (N, nq) with nq = " + std::to_string(arm.nq) + ", got (N, "
        + std::to_string(Q.shape(1)) + ")");
  }

  Vector row(const In2 & A, std::size_t i)
  {
    return Eigen::Map<const Vector>(A.data() + i * A.shape(1), static_cast<Index>(A.shape(1)));
  }

  rik::Matrix matrix(const In2 & A)
  {
    using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    return Eigen::Map<const RowMajor>(A.data(), static_cast<Index>(A.shape(0)), static_cast<Index>(A.shape(1)));
  }

  Vector vector(const In1 & a)
  {
    return Eigen::Map<const Vector>(a.data(), static_cast<Index>(a.shape(0)));
  }

  // --- fk_batch ---------------------------------------------------------------------------
  nb::tuple fk_batch(const rik::Arm & arm, const In2 & Q, int threads)
  {
    check_configurations(arm, Q, "Q");
    const std::size_t n = Q.shape(0);
    std::vector<double> translations(n * 3), rotations(n * 9);
    {
      nb::gil_scoped_release release;
      rik::parallel_for(
        n, threads, [&] { return std::make_unique<rik::ArmWork>(arm); },
        [&](rik::ArmWork & work, std::size_t i) {
          const rik::SE3 & M = rik::placement(arm, work, row(Q, i));
          for (int r = 0; r < 3; ++r)
          {
            translations[3 * i + r] = M.translation()[r];
            for (int c = 0; c < 3; ++c)
              rotations[9 * i + 3 * r + c] = M.rotation()(r, c);
          }
        });
    }
    return nb::make_tuple(to_numpy(std::move(translations), {n, 3}), to_numpy(std::move(rotations), {n, 3, 3}));
  }

  // --- solve_band -------------------------------------------------------------------------
  struct EntryOutput
  {
    rik::BandResult result;
    std::vector<double> x; // loop points at the nodes, (K, target_size)
    double cpu_seconds = 0.0, wall_seconds = 0.0; // of solving this entry, on its thread
  };

  nb::list solve_band(
    const rik::Arm & arm, const rik::Loop & loop, const In2 & Q0, const rik::BandOptions & band_options, int threads)
  {
    const rik::BandOptions options = band_options; // a copy: Python may edit its object meanwhile
    check_configurations(arm, Q0, "Q0");
    require(
      loop.dim() == arm.target_size, "the loop's points have " + std::to_string(loop.dim())
                                       + " coordinates but the task map takes targets of "
                                       + std::to_string(arm.target_size));
    options.validate();
    const std::size_t n = Q0.shape(0);
    std::vector<EntryOutput> outputs(n);
    {
      nb::gil_scoped_release release;
      rik::parallel_for(
        n, threads, [&] { return std::make_unique<rik::BandWork>(arm, options); },
        [&](rik::BandWork & work, std::size_t i) {
          EntryOutput & out = outputs[i];
          const double cpu = rik::thread_cpu_seconds(), wall = rik::wall_seconds();
          out.result = rik::solve_band(arm, loop, options, row(Q0, i), work);
          out.cpu_seconds = rik::thread_cpu_seconds() - cpu;
          out.wall_seconds = rik::wall_seconds() - wall;
          const std::size_t K = out.result.s.size(), t = static_cast<std::size_t>(arm.target_size);
          out.x.resize(K * t);
          for (std::size_t k = 0; k < K; ++k)
          {
            loop.point(out.result.s[k], work.point);
            for (std::size_t c = 0; c < t; ++c)
              out.x[k * t + c] = work.point[static_cast<Index>(c)];
          }
        });
    }
    nb::list results;
    const std::size_t nq = static_cast<std::size_t>(arm.nq);
    for (EntryOutput & out : outputs)
    {
      rik::BandResult & r = out.result;
      const std::size_t K = r.s.size();
      std::vector<double> q(K * nq);
      for (std::size_t k = 0; k < K; ++k)
        Eigen::Map<Vector>(q.data() + k * nq, arm.nq) = r.q[k];
      std::vector<double> q_m(r.q_m.data(), r.q_m.data() + nq);
      results.append(nb::make_tuple(
        static_cast<int>(r.status), r.message, to_numpy(std::move(r.s), {K}), to_numpy(std::move(q), {K, nq}),
        r.length_rad, r.max_error, r.integral_error, r.newton_iterations, r.band_steps,
        to_numpy(std::move(q_m), {nq}),
        to_numpy(std::move(out.x), {K, static_cast<std::size_t>(arm.target_size)}), r.recovered_steps,
        r.fk_calls, out.cpu_seconds, out.wall_seconds));
    }
    return results;
  }

  // --- newton_batch -----------------------------------------------------------------------
  nb::tuple newton_batch(
    const rik::Arm & arm,
    const In2 & starts,
    const InAny & targets,
    const std::vector<In2> & anchors,
    const rik::NewtonOptions & newton_options,
    int threads)
  {
    const rik::NewtonOptions options = newton_options;
    check_configurations(arm, starts, "starts");
    options.validate();
    const std::size_t n = starts.shape(0), t = static_cast<std::size_t>(arm.target_size);
    const bool one_target = targets.ndim() == 1;
    require(
      (one_target && targets.shape(0) == t) || (targets.ndim() == 2 && targets.shape(0) == n && targets.shape(1) == t),
      "targets must have shape (target_size,) or (N, target_size) with target_size = " + std::to_string(t));
    require(anchors.size() <= static_cast<std::size_t>(rik::kMaxAnchors), "at most 4 anchor arrays");
    for (const In2 & a : anchors)
    {
      check_configurations(arm, a, "anchors");
      require(a.shape(0) == n, "each anchor array must have one row per start");
    }
    const std::size_t nq = static_cast<std::size_t>(arm.nq);
    std::vector<double> Q(n * nq), errors(n);
    std::unique_ptr<bool[]> converged(new bool[n]);
    std::vector<std::int64_t> iterations(n);
    {
      nb::gil_scoped_release release;
      struct Work
      {
        explicit Work(const rik::Arm & arm) : kin(arm), newton(arm) {}
        rik::ArmWork kin;
        rik::NewtonWork newton;
        rik::Target target;
      };
      rik::parallel_for(
        n, threads, [&] { return std::make_unique<Work>(arm); },
        [&](Work & work, std::size_t i) {
          work.target = Eigen::Map<const Vector>(targets.data() + (one_target ? 0 : i * t), static_cast<Index>(t));
          const double * anchor_rows[rik::kMaxAnchors];
          for (std::size_t a = 0; a < anchors.size(); ++a)
            anchor_rows[a] = anchors[a].data() + i * nq;
          const rik::NewtonResult result = rik::newton_solve(
            arm, work.kin, work.newton, options, row(starts, i), work.target, anchor_rows,
            static_cast<int>(anchors.size()));
          Eigen::Map<Vector>(Q.data() + i * nq, arm.nq) = work.newton.q;
          converged[i] = result.converged;
          errors[i] = result.error;
          iterations[i] = result.iterations;
        });
    }
    bool * flags = converged.release();
    nb::capsule owner(flags, [](void * p) noexcept { delete[] static_cast<bool *>(p); });
    return nb::make_tuple(
      to_numpy(std::move(Q), {n, nq}), nb::ndarray<nb::numpy, bool>(flags, {n}, owner),
      to_numpy(std::move(errors), {n}), to_numpy(std::move(iterations), {n}));
  }

  // --- smooth_loop_batch ------------------------------------------------------------------
  nb::list smooth_loop_batch(
    const rik::Arm & arm,
    const rik::Loop & loop,
    const std::vector<In1> & s_list,
    const std::vector<In2> & q_list,
    double tolerance,
    const rik::NewtonOptions & newton_options,
    int points,
    int max_inserted,
    int threads)
  {
    const rik::NewtonOptions options = newton_options;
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
    std::vector<rik::SplineResult> results(n);
    {
      nb::gil_scoped_release release;
      struct Work
      {
        explicit Work(const rik::Arm & arm) : kin(arm), newton(arm) {}
        rik::ArmWork kin;
        rik::NewtonWork newton;
      };
      rik::parallel_for(
        n, threads, [&] { return std::make_unique<Work>(arm); },
        [&](Work & work, std::size_t i) {
          const auto start = std::chrono::steady_clock::now();
          results[i] = rik::smooth_loop(
            arm, work.kin, work.newton, loop, S[i], Q[i], tolerance, options, points, max_inserted);
          results[i].seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        });
    }
    nb::list out;
    const std::size_t nv = static_cast<std::size_t>(arm.nv);
    for (rik::SplineResult & r : results)
    {
      if (r.status != rik::SplineResult::OK)
        r.p.clear(), r.coefs.clear();
      const std::size_t K = r.s.size();
      const std::size_t K1 = K > 0 ? K - 1 : 0;
      out.append(nb::make_tuple(
        r.status, to_numpy(std::move(r.s), {K}), to_numpy(std::move(r.q), {K, nq}),
        to_numpy(std::move(r.p), {K == 0 ? 0 : r.p.size() / nv, nv}), to_numpy(std::move(r.coefs), {4, K1, nv}),
        r.max_error, r.s_at_max, r.inserted, r.fail_s, r.fail_value, r.rounds, r.seconds, r.limit_excess,
        r.certified));
    }
    return out;
  }

  rik::ScoreInputs score_inputs(
    const rik::Arm & arm, const In2 & directions, const In1 & dweights, const In2 & tangents, const In1 & qweights,
    double s_max);

  // --- scores -----------------------------------------------------------------------------
  nb::ndarray<nb::numpy, double> scores(
    const rik::Arm & arm,
    const In2 & Q,
    const In2 & directions,
    const In1 & dweights,
    const In2 & tangents,
    const In1 & qweights,
    double s_max,
    int threads)
  {
    check_configurations(arm, Q, "Q");
    const rik::ScoreInputs inputs = score_inputs(arm, directions, dweights, tangents, qweights, s_max);
    const std::size_t n = Q.shape(0), nq = static_cast<std::size_t>(arm.nq);
    std::vector<double> out(n * rik::kScoreCount);
    {
      nb::gil_scoped_release release;
      rik::parallel_for(
        n, threads, [&] { return std::make_unique<rik::ScoreWork>(arm); },
        [&](rik::ScoreWork & work, std::size_t i) {
          rik::score_row(arm, inputs, Q.data() + i * nq, work, out.data() + i * rik::kScoreCount);
        });
    }
    return to_numpy(std::move(out), {n, static_cast<std::size_t>(rik::kScoreCount)});
  }

  rik::ScoreInputs score_inputs(
    const rik::Arm & arm, const In2 & directions, const In1 & dweights, const In2 & tangents, const In1 & qweights,
    double s_max)
  {
    rik::ScoreInputs inputs;
    inputs.directions = matrix(directions);
    inputs.dweights = vector(dweights);
    inputs.tangents = matrix(tangents);
    inputs.qweights = vector(qweights);
    inputs.s_max = s_max;
    if (inputs.directions.rows() == 0)
      inputs.directions.resize(0, arm.m);
    inputs.validate(arm.m);
    return inputs;
  }

  // --- entry_scores -----------------------------------------------------------------------
  nb::tuple entry_scores(
    const rik::Arm & arm,
    const In2 & Q0,
    const In2 & directions,
    const In1 & dweights,
    const In2 & tangents,
    const In1 & qweights,
    double s_max,
    int level,
    const In2 & targets,
    const rik::NewtonOptions & newton_options,
    std::optional<In2> q_m_given,
    int threads)
  {
    check_configurations(arm, Q0, "Q0");
    require(level >= 0 && level <= 2, "level must be 0 (q0), 1 (0m) or 2 (band)");
    rik::EntryScoreJob job;
    job.scores = score_inputs(arm, directions, dweights, tangents, qweights, s_max);
    job.level = static_cast<rik::ScoreLevel>(level);
    job.newton = newton_options;
    const std::size_t n = Q0.shape(0), nq = static_cast<std::size_t>(arm.nq), t = static_cast<std::size_t>(arm.target_size);
    if (level > 0)
    {
      require(
        targets.shape(0) == static_cast<std::size_t>(level == 2 ? 3 : 1) && targets.shape(1) == t,
        "targets must be x(s_m) (0m), or x(s_m), x(s_1), x(s_2) (band), each of target_size values");
      job.target_m = Eigen::Map<const Vector>(targets.data(), static_cast<Index>(t));
      if (level == 2)
      {
        job.target_first = Eigen::Map<const Vector>(targets.data() + t, static_cast<Index>(t));
        job.target_second = Eigen::Map<const Vector>(targets.data() + 2 * t, static_cast<Index>(t));
      }
    }
    if (q_m_given)
    {
      require(level > 0, "q_m is only used by the 0m and band levels");
      check_configurations(arm, *q_m_given, "q_m");
      require(q_m_given->shape(0) == n, "q_m must have one row per entry");
      job.q_m_given = true;
    }
    job.validate(arm);
    const std::size_t k = rik::kScoreCount;
    std::vector<double> at_q0(n * k), q_m, at_qm, q_first, q_second, at_band;
    if (level > 0)
    {
      if (q_m_given)
        q_m.assign(q_m_given->data(), q_m_given->data() + n * nq);
      else
        q_m.resize(n * nq);
      at_qm.resize(n * k);
    }
    if (level > 1)
    {
      q_first.resize(n * nq);
      q_second.resize(n * nq);
      at_band.resize(2 * n * k);
    }
    double seconds[3] = {0.0, 0.0, 0.0};
    {
      nb::gil_scoped_release release;
      std::mutex mutex;
      struct Work : rik::EntryScoreWork
      {
        Work(const rik::Arm & arm, double * totals, std::mutex & mutex)
        : rik::EntryScoreWork(arm), totals(totals), mutex(mutex)
        {
        }
        ~Work()
        {
          std::lock_guard<std::mutex> lock(mutex);
          for (int p = 0; p < 3; ++p)
            totals[p] += seconds[p];
        }
        double * totals;
        std::mutex & mutex;
      };
      const bool timed = level > 0;
      // entries are handed out in blocks: one scoring at q0 takes about 0.5 us, so one
      // atomic hand-out per entry would cost a noticeable share (results do not change)
      const std::size_t block = level == 0 ? 256 : 16, blocks = (n + block - 1) / block;
      rik::parallel_for(
        blocks, threads, [&] { return std::make_unique<Work>(arm, seconds, mutex); },
        [&](Work & work, std::size_t b) {
          for (std::size_t i = b * block; i < std::min(n, (b + 1) * block); ++i)
          {
            rik::EntryScoreRow row;
            row.at_q0 = at_q0.data() + i * k;
            if (level > 0)
            {
              row.q_m = q_m.data() + i * nq;
              row.at_qm = at_qm.data() + i * k;
            }
            if (level > 1)
            {
              row.q_first = q_first.data() + i * nq;
              row.q_second = q_second.data() + i * nq;
              row.at_first = at_band.data() + i * k;
              row.at_second = at_band.data() + (n + i) * k;
            }
            rik::entry_score_row(arm, job, Q0.data() + i * nq, work, row, timed);
          }
        });
    }
    const auto array = [](std::vector<double> && values, std::initializer_list<std::size_t> shape) -> nb::object {
      return nb::cast(to_numpy(std::move(values), shape));
    };
    const bool some = level > 0, band = level > 1;
    const nb::object none = nb::none();
    return nb::make_tuple(
      to_numpy(std::move(at_q0), {n, k}), some ? array(std::move(q_m), {n, nq}) : none,
      some ? array(std::move(at_qm), {n, k}) : none, band ? array(std::move(q_first), {n, nq}) : none,
      band ? array(std::move(q_second), {n, nq}) : none, band ? array(std::move(at_band), {2, n, k}) : none,
      to_numpy(std::vector<double>(seconds, seconds + 3), {3}));
  }

  // --- topp_batch -------------------------------------------------------------------------
  nb::list topp_batch(
    const rik::Arm * arm, const std::vector<In1> & breaks, const std::vector<InAny> & coefs,
    const std::vector<In1> & grids, const In1 & v_max, const In1 & a_max, std::optional<In1> tau,
    const rik::ToppOptions & options, int threads, std::optional<std::vector<int>> grid_parts)
  {
    const std::size_t n = breaks.size();
    require(coefs.size() == n && (grid_parts ? grid_parts->size() == n : grids.size() == n),
            "breaks, coefs and grids (or grid_parts) must have one entry per path");
    const Index nv = static_cast<Index>(v_max.shape(0));
    require(a_max.shape(0) == v_max.shape(0), "v_max and a_max must have the same length");
    Vector vmax = vector(v_max), amax = vector(a_max), tmax;
    for (Index j = 0; j < nv; ++j)
      require(vmax[j] > 0 && amax[j] > 0 && std::isfinite(vmax[j]) && std::isfinite(amax[j]),
              "v_max and a_max must be positive and finite");
    if (tau)
    {
      require(arm != nullptr, "torque limits need the arm");
      require(static_cast<Index>(tau->shape(0)) == nv && arm->nv == nv, "tau must have one limit per joint (nv)");
      tmax = vector(*tau);
      for (Index j = 0; j < nv; ++j)
        require(tmax[j] > 0 && std::isfinite(tmax[j]), "tau must be positive and finite");
    }
    std::vector<rik::CubicView> views(n);
    std::vector<std::vector<double>> grid(n);
    for (std::size_t k = 0; k < n; ++k)
    {
      const int K = static_cast<int>(breaks[k].shape(0));
      require(K >= 2, "a spline needs two breaks at least");
      require(coefs[k].ndim() == 3 && coefs[k].shape(0) == 4 && static_cast<int>(coefs[k].shape(1)) == K - 1
                && static_cast<Index>(coefs[k].shape(2)) == nv,
              "coefs must have shape (4, K - 1, nv)");
      views[k] = {breaks[k].data(), K, coefs[k].data(), static_cast<int>(nv)};
      if (grid_parts)
      { // timing_grid: every spline segment cut into `parts` equal parts (numpy's linspace)
        const int parts = (*grid_parts)[k];
        require(parts >= 1, "grid_parts must be positive");
        const double step = 1.0 / parts, * b = breaks[k].data();
        grid[k].resize(static_cast<std::size_t>(K - 1) * static_cast<std::size_t>(parts) + 1);
        std::size_t at = 0;
        for (int seg = 0; seg + 1 < K; ++seg)
          for (int j = 0; j < parts; ++j)
            grid[k][at++] = b[seg] + (j * step) * (b[seg + 1] - b[seg]);
        grid[k][at] = b[K - 1];
      }
      else
      {
        require(grids[k].shape(0) >= 2, "a grid needs two points at least");
        grid[k].assign(grids[k].data(), grids[k].data() + grids[k].shape(0));
      }
      for (std::size_t i = 1; i < grid[k].size(); ++i)
        require(grid[k][i] > grid[k][i - 1], "grid points must increase");
    }
    std::vector<rik::ToppResult> results(n);
    {
      nb::gil_scoped_release release;
      struct NoWork
      {
      };
      rik::parallel_for(
        n, threads, [] { return std::make_unique<NoWork>(); },
        [&](NoWork &, std::size_t k) {
          results[k] = rik::topp(views[k], grid[k], vmax, amax, tau ? &tmax : nullptr, arm, options);
        });
    }
    nb::list out;
    for (auto & r : results)
    {
      nb::list active;
      for (const auto & a : r.active)
        active.append(nb::make_tuple(a.kind, a.joint, a.s_first, a.s_last, a.length));
      const std::size_t m = r.grid.size();
      out.append(nb::make_tuple(
        r.status, to_numpy(std::move(r.grid), {m}), to_numpy(std::move(r.sd), {m}), r.duration, r.seam_speed,
        r.splits, r.tightenings, r.backward_passes, r.max_ratio, r.fail_kind, r.fail_joint, r.fail_s, r.fail_value,
        active));
    }
    return out;
  }
} // namespace

NB_MODULE(_native, m)
{
  m.doc() = "Native backend of rik_pin: band solver, Newton and Jacobian scores on Pinocchio's C++ API";

  // Build and run against the same Pinocchio: the model crosses the boundary as its boost
  // archive, and the kinematics must be the library the Python reference calls.
  const std::string built = PINOCCHIO_VERSION;
  const std::string running = nb::cast<std::string>(nb::module_::import_("pinocchio").attr("__version__"));
  if (running != built)
    throw nb::import_error(
      ("rik_pin._native was built against Pinocchio " + built + " but Pinocchio " + running
       + " is installed; rebuild the extension")
        .c_str());

  m.attr("PINOCCHIO_VERSION") = built;
  m.attr("EIGEN_VERSION") = std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) + "."
                            + std::to_string(EIGEN_MINOR_VERSION);
  m.attr("BOOST_VERSION") = BOOST_VERSION;
  nb::list status;
  for (const char * name : rik::kStatusNames)
    status.append(name);
  m.attr("STATUS_NAMES") = nb::tuple(status);
  m.attr("TASK_KINDS") = nb::make_tuple("xy", "xyz", "pose");

  nb::class_<rik::Arm>(m, "Arm", "A Pinocchio model with its tip frame and task map.")
    .def(
      nb::init<const std::string &, int, int, double>(), "serialized_model"_a, "frame_id"_a, "task_kind"_a,
      "orientation_weight"_a = 0.1,
      "Arm(model.saveToString(), frame_id, task_kind (0 xy, 1 xyz, 2 pose), orientation_weight)")
    .def_prop_ro("nq", [](const rik::Arm & a) { return a.nq; })
    .def_prop_ro("nv", [](const rik::Arm & a) { return a.nv; })
    .def_prop_ro("m", [](const rik::Arm & a) { return a.m; })
    .def_prop_ro("target_size", [](const rik::Arm & a) { return a.target_size; })
    .def_prop_ro("frame_id", [](const rik::Arm & a) { return static_cast<int>(a.frame_id); })
    .def_prop_ro("task_kind", [](const rik::Arm & a) { return static_cast<int>(a.kind); })
    .def_prop_ro("orientation_weight", [](const rik::Arm & a) { return a.orientation_weight; })
    .def_prop_ro("is_vector_space", [](const rik::Arm & a) { return a.is_vector_space; })
    .def_prop_ro(
      "error_weights", [](const rik::Arm & a) { return to_numpy(std::vector<double>(a.error_weights.data(), a.error_weights.data() + a.nv), {static_cast<std::size_t>(a.nv)}); },
      nb::rv_policy::move, "(nv,) w with |e(q + dq) - e(q)| <= sum_i w_i |dq_i| for any target (arm.hpp).")
    .def_prop_ro("bounded_joints", [](const rik::Arm & a) { return a.limits.names; })
    .def_prop_ro("has_acceleration_bound", [](const rik::Arm & a) { return a.has_acceleration_bound; })
    .def(
      "acceleration_bound",
      [](const rik::Arm & a, const In1 & q_a, const In1 & q_b) {
        require(a.has_acceleration_bound, "this arm has no acceleration bound (a joint is not revolute or prismatic)");
        require(
          static_cast<int>(q_a.shape(0)) == a.nq && static_cast<int>(q_b.shape(0)) == a.nq,
          "q_a and q_b must have nq = " + std::to_string(a.nq) + " values");
        const Vector qa = vector(q_a), qb = vector(q_b);
        Vector v(a.nv);
        rik::difference(a, qa, qb, v);
        return rik::acceleration_bound(a, v, qa, qb);
      },
      "q_a"_a, "q_b"_a,
      "Upper bound [m] on ||d^2 p / dt^2|| of the tip along interpolate(q_a, q_b, t), t in [0, 1].")
    .def(
      "rotation_bound",
      [](const rik::Arm & a, const In1 & q_a, const In1 & q_b) {
        require(a.has_acceleration_bound, "this arm has no rotation bound (a joint is not revolute or prismatic)");
        require(
          static_cast<int>(q_a.shape(0)) == a.nq && static_cast<int>(q_b.shape(0)) == a.nq,
          "q_a and q_b must have nq = " + std::to_string(a.nq) + " values");
        Vector v(a.nv);
        rik::difference(a, vector(q_a), vector(q_b), v);
        double V, W;
        rik::rotation_bound(a, v, V, W);
        return std::sqrt(2.0) * (V * V + W);
      },
      "q_a"_a, "q_b"_a,
      "Upper bound on ||d^2 R / dt^2||_F of the tip rotation along interpolate(q_a, q_b, t): sqrt(2) (V^2 + W).");

  nb::class_<rik::Loop>(m, "Loop", "An X-loop by arc length: polygon or circle, optionally with orientation.")
    .def_static(
      "polygon", [](const In2 & vertices) { return rik::Loop::polygon(matrix(vertices)); }, "vertices"_a,
      "Closed polygon through vertices (K, d) at unit speed, x(0) = vertices[0].")
    .def_static(
      "circle",
      [](const In1 & center, double radius, const In1 & u, const In1 & v) {
        return rik::Loop::circle(vector(center), radius, vector(u), vector(v));
      },
      "center"_a, "radius"_a, "u"_a, "v"_a, "Circle c + r (cos(s/r) u + sin(s/r) v).")
    .def_static(
      "pose",
      [](const rik::Loop & position, const In1 & keyframe_s, const In2 & keyframe_rotations) {
        return rik::Loop::pose(position, vector(keyframe_s), matrix(keyframe_rotations));
      },
      "position"_a, "keyframe_s"_a, "keyframe_rotations"_a,
      "Pose loop: a 3-D position loop with keyframes s (K,) and rotations (K, 9) row by row.")
    .def_prop_ro("s_max", &rik::Loop::s_max)
    .def_prop_ro("dim", &rik::Loop::dim)
    .def_prop_ro("is_pose", &rik::Loop::is_pose)
    .def_prop_ro("curvature_bound", &rik::Loop::curvature_bound)
    .def_prop_ro("angular_rate_bound", &rik::Loop::angular_rate_bound)
    .def(
      "point",
      [](const rik::Loop & loop, const In1 & s) {
        const std::size_t n = s.shape(0), d = static_cast<std::size_t>(loop.dim());
        std::vector<double> out(n * d);
        rik::Target x;
        for (std::size_t i = 0; i < n; ++i)
        {
          loop.point(s.data()[i], x);
          for (std::size_t c = 0; c < d; ++c)
            out[i * d + c] = x[static_cast<Index>(c)];
        }
        return to_numpy(std::move(out), {n, d});
      },
      "s"_a, "Points x(s), shape (len(s), dim).");

  nb::class_<rik::NewtonOptions>(m, "NewtonOptions", "The fields of rik_pin.solver.NewtonOptions.")
    .def(nb::init<>())
    .def_rw("tolerance", &rik::NewtonOptions::tolerance)
    .def_rw("max_iterations", &rik::NewtonOptions::max_iterations)
    .def_rw("xi", &rik::NewtonOptions::xi)
    .def_rw("eta", &rik::NewtonOptions::eta)
    .def_rw("eta_decay", &rik::NewtonOptions::eta_decay)
    .def_rw("max_step", &rik::NewtonOptions::max_step, nb::arg().none())
    .def_rw("damping", &rik::NewtonOptions::damping)
    .def_rw("joint_limits", &rik::NewtonOptions::joint_limits)
    .def("validate", &rik::NewtonOptions::validate);

  nb::class_<rik::BandOptions>(
    m, "BandOptions",
    "The fields of rik_pin.solver.BandOptions (criterion: 0 max, 1 integral; tracking: 0 bound, 1 grid).")
    .def(nb::init<>())
    .def_rw("tolerance", &rik::BandOptions::tolerance)
    .def_rw("criterion", &rik::BandOptions::criterion)
    .def_rw("newton", &rik::BandOptions::newton)
    .def_rw("max_nodes", &rik::BandOptions::max_nodes)
    .def_rw("points_per_segment", &rik::BandOptions::points_per_segment)
    .def_rw("resolution", &rik::BandOptions::resolution)
    .def_rw("min_segment", &rik::BandOptions::min_segment)
    .def_rw("entry_tolerance", &rik::BandOptions::entry_tolerance)
    .def_rw("continuation", &rik::BandOptions::continuation)
    .def_rw("continuation_max", &rik::BandOptions::continuation_max)
    .def_rw("tracking", &rik::BandOptions::tracking)
    .def_rw("bound_points", &rik::BandOptions::bound_points)
    .def_rw("bound_samples", &rik::BandOptions::bound_samples)
    .def("validate", &rik::BandOptions::validate);

  m.def(
    "fk_batch", &fk_batch, "arm"_a, "Q"_a, "threads"_a = 1,
    "Tip placements at configurations Q (N, nq): translations (N, 3), rotations (N, 3, 3).");
  m.def(
    "solve_band", &solve_band, "arm"_a, "loop"_a, "Q0"_a, "options"_a, "threads"_a = 1,
    "Solve the band from each entry Q0[i]; one tuple per entry: (status code, message, s (K,), "
    "q (K, nq), length_rad, max_error, integral_error, newton_iterations, band_steps, q_m (nq,), "
    "x (K, target_size), recovered_steps, fk_calls (tip placements of the tracking check), "
    "cpu_seconds and wall_seconds of solving it (its thread's CPU time; steady wall time)).");
  m.def(
    "newton_batch", &newton_batch, "arm"_a, "starts"_a, "targets"_a, "anchors"_a, "options"_a, "threads"_a = 1,
    "newton_solve from each start: (Q (N, nq), converged (N,), errors (N,), iterations (N,)).");
  m.def(
    "smooth_loop_batch", &smooth_loop_batch, "arm"_a, "loop"_a, "s"_a, "q"_a, "tolerance"_a, "options"_a,
    "points"_a = 16, "max_inserted"_a = 200, "threads"_a = 1,
    "The periodic spline refinement of each Q-loop (s[i] (K,), q[i] (K, nq)); one tuple per loop: (status "
    "0 ok / 1 Newton failed / 2 max_inserted reached, s (K',), q (K', nq), p (K', nv), coefs (4, K'-1, nv) of "
    "p - ramp, max_error, s_at_max, inserted, fail_s, fail_value, rounds, seconds, limit_excess, certified: "
    "segment checks settled by the error bound without kinematics).");
  m.def(
    "scores", &scores, "arm"_a, "Q"_a, "directions"_a, "dweights"_a, "tangents"_a, "qweights"_a, "s_max"_a,
    "threads"_a = 1, "Scores (N, 5): e1, e2, e3, e4, L_hat at each configuration; NaN rows for non-finite q.");
  m.def(
    "entry_scores", &entry_scores, "arm"_a, "Q0"_a, "directions"_a, "dweights"_a, "tangents"_a, "qweights"_a,
    "s_max"_a, "level"_a, "targets"_a, "options"_a, "q_m"_a.none(), "threads"_a = 1,
    "Every score of each entry Q0[i] up to level 0 (q0), 1 (0m: q_m by Newton to targets[0]) or 2 (band: "
    "q_1, q_2 by Newton to targets[1], targets[2]), in one pass: (at_q0 (N, 5), q_m (N, nq), at_qm (N, 5), "
    "q_first (N, nq), q_second (N, nq), at_band (2, N, 5), seconds (3,) of each phase summed over threads); "
    "None where the level computes nothing, NaN rows where Newton fails or q is not finite. q_m, if given, "
    "replaces the first Newton run.");

  nb::class_<rik::ToppOptions>(m, "ToppOptions", "Options of the native TOPP-RA (topp.hpp).")
    .def(nb::init<>())
    .def_rw("continuous", &rik::ToppOptions::continuous)
    .def_rw("seam_tolerance", &rik::ToppOptions::seam_tolerance)
    .def_rw("check_points", &rik::ToppOptions::check_points)
    .def_rw("margin", &rik::ToppOptions::margin)
    .def_rw("margin_check", &rik::ToppOptions::margin_check)
    .def_rw("max_splits", &rik::ToppOptions::max_splits)
    .def_rw("max_tightenings", &rik::ToppOptions::max_tightenings)
    .def_rw("active_tolerance", &rik::ToppOptions::active_tolerance);
  m.def(
    "topp_batch", &topp_batch, "arm"_a.none(), "breaks"_a, "coefs"_a, "grids"_a, "v_max"_a, "a_max"_a,
    "tau"_a.none(), "options"_a, "threads"_a = 1, "grid_parts"_a.none() = nb::none(),
    "TOPP-RA of each periodic cubic spline (breaks (K,), coefs (4, K-1, nv)) on its grid (or, given "
    "grid_parts, on every spline segment cut into that many equal parts, grids then unused); one tuple per "
    "path: (status, grid, sd, duration, seam_speed, splits, tightenings, backward_passes, max_ratio, "
    "fail_kind, fail_joint, fail_s, fail_value, active [(kind, joint, s_first, s_last, length)]).");
}
