// Binding of the Jacobian scores (scores.hpp): at stacked configurations, and every score of
// each entry up to a level (q0, 0m, band) in one pass.
#include "python/binding.hpp"

#include "parallel.hpp"
#include "scores.hpp"

#include <nanobind/stl/optional.h>

#include <algorithm>
#include <memory>
#include <mutex>
#include <optional>

namespace rik::python
{
  using namespace nb::literals;

  namespace
  {
    using ScoreRows = Eigen::Matrix<double, Eigen::Dynamic, kScoreCount, Eigen::RowMajor>;

    /// Every score of N entries up to a level; the members a level does not compute are None.
    struct EntryScores
    {
      ScoreRows at_q0;                              // (N, 5) e1, e2, e3, e4, L_hat at q0
      std::optional<RowMatrix> q_m;                 // (N, nq) by Newton to x(s_m), or given
      std::optional<ScoreRows> at_qm;               // (N, 5)
      std::optional<RowMatrix> q_first, q_second;   // (N, nq) the coarse band's two nodes
      std::optional<ScoreRows> at_band;             // (2 N, 5): at q_first, then at q_second
      Eigen::Vector3d phase_seconds = Eigen::Vector3d::Zero(); // per phase, summed over threads [s]
    };

    ScoreInputs score_inputs(
      const Arm & arm, const In2 & directions, const In1 & dweights, const In2 & tangents, const In1 & qweights,
      double s_max)
    {
      ScoreInputs inputs;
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

    ScoreRows scores(
      const Arm & arm, const In2 & Q, const In2 & directions, const In1 & dweights, const In2 & tangents,
      const In1 & qweights, double s_max, int threads)
    {
      check_configurations(arm, Q, "Q");
      const ScoreInputs inputs = score_inputs(arm, directions, dweights, tangents, qweights, s_max);
      const std::size_t n = Q.shape(0), nq = static_cast<std::size_t>(arm.nq);
      ScoreRows out(static_cast<Index>(n), kScoreCount);
      nb::gil_scoped_release release;
      parallel_for(
        n, threads, [&] { return std::make_unique<ScoreWork>(arm); },
        [&](ScoreWork & work, std::size_t i) {
          score_row(arm, inputs, Q.data() + i * nq, work, out.data() + i * kScoreCount);
        });
      return out;
    }

    EntryScoreJob entry_job(
      const Arm & arm, const In2 & Q0, ScoreInputs inputs, ScoreLevel level, const In2 & targets,
      const NewtonOptions & newton, const std::optional<In2> & q_m_given)
    {
      EntryScoreJob job;
      job.scores = std::move(inputs);
      job.level = level;
      job.newton = newton;
      const std::size_t t = static_cast<std::size_t>(arm.target_size);
      if (level != ScoreLevel::Q0)
      {
        const std::size_t wanted = level == ScoreLevel::BAND ? 3 : 1;
        require(
          targets.shape(0) == wanted && targets.shape(1) == t,
          "targets must be x(s_m) (ZERO_M), or x(s_m), x(s_1), x(s_2) (BAND), each of target_size values");
        job.target_m = row(targets, 0);
        if (level == ScoreLevel::BAND)
        {
          job.target_first = row(targets, 1);
          job.target_second = row(targets, 2);
        }
      }
      if (q_m_given)
      {
        require(level != ScoreLevel::Q0, "q_m is only used by the ZERO_M and BAND levels");
        check_configurations(arm, *q_m_given, "q_m");
        require(q_m_given->shape(0) == Q0.shape(0), "q_m must have one row per entry");
        job.q_m_given = true;
      }
      job.validate(arm);
      return job;
    }

    EntryScores entry_scores(
      const Arm & arm, const In2 & Q0, const In2 & directions, const In1 & dweights, const In2 & tangents,
      const In1 & qweights, double s_max, ScoreLevel level, const In2 & targets, const NewtonOptions & newton,
      std::optional<In2> q_m_given, int threads)
    {
      check_configurations(arm, Q0, "Q0");
      const EntryScoreJob job = entry_job(
        arm, Q0, score_inputs(arm, directions, dweights, tangents, qweights, s_max), level, targets, newton,
        q_m_given);
      const Index n = static_cast<Index>(Q0.shape(0)), nq = arm.nq;
      const std::size_t k = kScoreCount;
      const bool some = level != ScoreLevel::Q0, band = level == ScoreLevel::BAND;
      EntryScores out;
      out.at_q0.resize(n, kScoreCount);
      if (some)
      {
        out.q_m = q_m_given ? RowMatrix(matrix(*q_m_given)) : RowMatrix(n, nq);
        out.at_qm = ScoreRows(n, kScoreCount);
      }
      if (band)
      {
        out.q_first = RowMatrix(n, nq);
        out.q_second = RowMatrix(n, nq);
        out.at_band = ScoreRows(2 * n, kScoreCount);
      }
      std::mutex mutex;
      struct Work : EntryScoreWork
      {
        Work(const Arm & arm, double * totals, std::mutex & mutex) : EntryScoreWork(arm), totals(totals), mutex(mutex)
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
      nb::gil_scoped_release release;
      // entries are handed out in blocks: one scoring at q0 takes about 0.5 us, so one atomic
      // hand-out per entry would cost a noticeable share (results do not change)
      const std::size_t N = static_cast<std::size_t>(n), block = some ? 16 : 256, blocks = (N + block - 1) / block;
      const std::size_t stride = static_cast<std::size_t>(nq);
      parallel_for(
        blocks, threads, [&] { return std::make_unique<Work>(arm, out.phase_seconds.data(), mutex); },
        [&](Work & work, std::size_t b) {
          for (std::size_t i = b * block; i < std::min(N, (b + 1) * block); ++i)
          {
            EntryScoreRow row;
            row.at_q0 = out.at_q0.data() + i * k;
            if (some)
            {
              row.q_m = out.q_m->data() + i * stride;
              row.at_qm = out.at_qm->data() + i * k;
            }
            if (band)
            {
              row.q_first = out.q_first->data() + i * stride;
              row.q_second = out.q_second->data() + i * stride;
              row.at_first = out.at_band->data() + i * k;
              row.at_second = out.at_band->data() + (N + i) * k;
            }
            entry_score_row(arm, job, Q0.data() + i * stride, work, row, some);
          }
        });
      return out;
    }
  } // namespace

  void bind_scores(nb::module_ & m)
  {
    nb::enum_<ScoreLevel>(m, "ScoreLevel", "How far entry_scores goes: Q0, ZERO_M (q0 and q_m) or BAND.")
      .value("Q0", ScoreLevel::Q0)
      .value("ZERO_M", ScoreLevel::ZERO_M)
      .value("BAND", ScoreLevel::BAND);

    nb::class_<EntryScores>(m, "EntryScores", "Every score of N entries up to a level; None where not computed.")
      .def_ro("at_q0", &EntryScores::at_q0, "(N, 5) e1, e2, e3, e4, L_hat at q0; NaN rows for non-finite q")
      .def_ro("q_m", &EntryScores::q_m, "(N, nq) by Newton to x(s_m) (or given); NaN rows where Newton fails")
      .def_ro("at_qm", &EntryScores::at_qm, "(N, 5)")
      .def_ro("q_first", &EntryScores::q_first, "(N, nq) the coarse band's node at s_1")
      .def_ro("q_second", &EntryScores::q_second, "(N, nq) the coarse band's node at s_2")
      .def_prop_ro(
        "at_band",
        [](const EntryScores & e) -> std::optional<nb::ndarray<nb::numpy, double>> {
          if (!e.at_band)
            return std::nullopt;
          const std::size_t n = static_cast<std::size_t>(e.at_band->rows() / 2);
          return owned(e.at_band->data(), {2, n, static_cast<std::size_t>(kScoreCount)});
        },
        "(2, N, 5) at q_first and at q_second", nb::rv_policy::move)
      .def_ro("phase_seconds", &EntryScores::phase_seconds, "(3,) q0 scores; q_m and its; band nodes and theirs [s]");

    m.def(
      "scores", &scores, "arm"_a, "Q"_a, "directions"_a, "dweights"_a, "tangents"_a, "qweights"_a, "s_max"_a,
      "threads"_a = 1, "Scores (N, 5): e1, e2, e3, e4, L_hat at each configuration; NaN rows for non-finite q.");
    m.def(
      "entry_scores", &entry_scores, "arm"_a, "Q0"_a, "directions"_a, "dweights"_a, "tangents"_a, "qweights"_a,
      "s_max"_a, "level"_a, "targets"_a, "options"_a, "q_m"_a.none(), "threads"_a = 1,
      "Every score of each entry Q0[i] up to `level`, in one pass over `threads` threads; q_m, if given, "
      "replaces the first Newton run.");
  }
} // namespace rik::python
