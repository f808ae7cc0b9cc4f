#include "band.hpp"

#include "format.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rik
{
  /// Relative gap under which two segment errors count as equal.
  constexpr double kTie = 1e-9;
  /// Absolute gap [m] under which two segment errors count as equal.
  constexpr double kTieAbs = 1e-14;
  /// BOUND: a sample closer than this (in t) to another is not added (a corner on a step).
  constexpr double kSameT = 1e-12;
  /// BOUND: refinement aims the chord term C h^2 / 8 at this fraction of the margin.
  constexpr double kAim = 0.5;

  const char * const kStatusNames[6] = {"converged", "joint_limits", "newton_failed",
                                        "node_cap",  "rejected",     "stalled"};

  void BandOptions::validate() const
  {
    newton.validate();
    for (const double value : {tolerance, entry_tolerance, min_segment})
      if (!(std::isfinite(value) && value > 0))
        throw std::invalid_argument("band tolerance, entry_tolerance and min_segment must be positive");
    if (criterion != Criterion::MAX && criterion != Criterion::INTEGRAL)
      throw std::invalid_argument("criterion must be Criterion.MAX or Criterion.INTEGRAL");
    if (max_nodes < 3 || points_per_segment < 2 || resolution < 2)
      throw std::invalid_argument(
        "max_nodes must be at least 3, points_per_segment and resolution at least 2");
    if (continuation < 0 || continuation_max < continuation)
      throw std::invalid_argument("continuation must be >= 0 and continuation_max >= continuation");
    if (tracking != Tracking::BOUND && tracking != Tracking::GRID)
      throw std::invalid_argument("tracking must be Tracking.BOUND or Tracking.GRID");
    if (bound_points < 2 || bound_samples < bound_points + 1)
      throw std::invalid_argument("bound_points must be at least 2 and bound_samples at least bound_points + 1");
  }

  bool uses_bound(const Arm & arm, const Loop & loop, const BandOptions & options)
  {
    return options.tracking == Tracking::BOUND && options.criterion == Criterion::MAX && arm.has_acceleration_bound;
  }

  BandWork::BandWork(const Arm & arm, const BandOptions & options)
  : kin(arm)
  , newton(arm)
  , grid_q(arm.nq)
  , start(arm.nq)
  , scratch_v(arm.nv)
  , walk(arm.nq)
  , failed(arm.nq)
  , point(arm.target_size)
  , e(arm.m)
  {
    errors.reserve(static_cast<std::size_t>(std::max(options.points_per_segment, options.resolution)) + 1);
  }

  namespace
  {
    struct Segment
    {
      double max_error, s_at_max, integral_error;
    };

    int points_for(const BandOptions & options, double length, double s_max)
    {
      return std::max(
        options.points_per_segment, static_cast<int>(std::ceil(options.resolution * length / s_max)));
    }

    /// segment_error() of tracking.py: max inside the segment, its s, trapezoid integral.
    Segment segment_error(
      const Arm & arm,
      const Loop & loop,
      double s_a,
      const Vector & q_a,
      double s_b,
      const Vector & q_b,
      int points,
      BandWork & work)
    {
      const double step = 1.0 / points, ds = s_b - s_a;
      work.errors.resize(static_cast<std::size_t>(points) + 1);
      for (int k = 0; k <= points; ++k)
      {
        const double t = k == points ? 1.0 : k * step;
        if (arm.is_vector_space)
          work.grid_q = q_a + t * (q_b - q_a);
        else
          interpolate(arm, q_a, q_b, t, work.grid_q);
        loop.point(s_a + t * ds, work.point);
        work.errors[k] = tracking_error(arm, work.kin, work.grid_q, work.point, work.e);
      }
      int best = 1; // np.argmax over errors[1:-1]: the first maximum, or the first NaN
      for (int k = 2; k < points && !std::isnan(work.errors[best]); ++k)
        if (std::isnan(work.errors[k]) || work.errors[k] > work.errors[best])
          best = k;
      const Eigen::Map<const Vector> errors(work.errors.data(), points + 1);
      const double sum = 0.5 * (errors.tail(points) + errors.head(points)).sum();
      const double t_best = best * step;
      return {work.errors[best], s_a + t_best * ds, sum * ds / points};
    }

    /// Residual norms at (s, q): e = ||x(s) - k(q)||, its position part p = ||p* - p|| and,
    /// for a pose, the chordal distance c = ||R*^T R - I||_F = 2 sqrt(2) sin(phi / 2) of the
    /// rotation error (phi = |log3(R* R^T)|, 0 otherwise), counted.
    Sample residuals(const Arm & arm, const Loop & loop, double s, const Vector & q, BandWork & work, long & fk_calls)
    {
      loop.point(s, work.point);
      ++fk_calls;
      const SE3 & tip = placement(arm, work.kin, q);
      residual(arm, tip, work.point, work.e);
      Sample out{work.e.norm(), 0.0, 0.0};
      if (arm.kind != TaskKind::POSE)
      {
        out.p = out.e;
        return out;
      }
      out.p = work.e.head<3>().norm();
      Eigen::Matrix3d wanted;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
          wanted(r, c) = work.point[3 + 3 * r + c];
      out.c = (wanted.transpose() * tip.rotation() - Eigen::Matrix3d::Identity()).norm();
      return out;
    }

    /// residuals() at fraction t of the segment.
    Sample sample(
      const Arm & arm, const Loop & loop, double s_a, double ds, const Vector & q_a, const Vector & q_b, double t,
      BandWork & work, long & fk_calls)
    {
      if (arm.is_vector_space)
        work.grid_q = q_a + t * (q_b - q_a);
      else
        interpolate(arm, q_a, q_b, t, work.grid_q);
      return residuals(arm, loop, s_a + t * ds, work.grid_q, work, fk_calls);
    }

    /// The curvature constants of one segment: C_p >= sup ||d^2 (p* - p) / dt^2|| and, for a
    /// pose, C_R >= sup ||d^2 (R*^T R) / dt^2||_F (0 otherwise).
    struct Curvature
    {
      double position, rotation;
      bool pose;
      double weight; // w [m/rad]
    };

    /// Bound [m] on the error inside a sub-interval of width h between samples a and b:
    /// position bp = max(p_a, p_b) + C_p h^2 / 8 and, for a pose, chordal cb = max(c_a, c_b) +
    /// C_R h^2 / 8, phi_b = 2 asin(min(1, cb / (2 sqrt 2))), bound sqrt(bp^2 + w^2 phi_b^2).
    double interval_bound(const Sample & a, const Sample & b, double h, const Curvature & C)
    {
      const double bp = std::max(a.p, b.p) + C.position * h * h / 8;
      if (!C.pose)
        return bp;
      const double cb = std::max(a.c, b.c) + C.rotation * h * h / 8;
      const double phi = 2 * std::asin(std::min(1.0, cb / (2 * std::sqrt(2.0))));
      return std::sqrt(bp * bp + C.weight * C.weight * phi * phi);
    }

    /// The BOUND rule on one segment (reference/bound.py: segment_bound), the node samples a,
    /// b given. With r(t) = x(s_a + t ds) - k(q(t)) and C >= sup ||r''|| (corners are
    /// samples, so r is smooth between samples), a sub-interval of width h between samples
    /// r_1, r_2 has ||r(t)|| <= max(||r_1||, ||r_2||) + C h^2 / 8 (the chord is convex in t,
    /// and it deviates from r by at most C (t - t_1)(t_2 - t) / 2): for the position,
    /// C_p = ds^2 kappa + acceleration_bound; for a pose also for R*^T R - I in the Frobenius
    /// norm, C_R = sqrt(2) ((ds Omega + V)^2 + W) (rotation_bound, Omega the loop's angular
    /// rate), and the angle follows from the chordal distance (interval_bound). Samples:
    /// bound_points equal steps and the corners; if all are within tolerance, each
    /// sub-interval whose bound exceeds it is cut into ceil(h sqrt(C / (8 kAim margin))) (at
    /// least 2) equal pieces, C = C_p + w C_R / sqrt(2) and margin = tolerance minus its larger
    /// end error, and checked again, until every bound is within tolerance, or a sample
    /// exceeds it, or the samples would pass bound_samples (or a piece min_segment in s): the
    /// segment then stays above tolerance and the band splits it. Returns the largest
    /// sub-interval bound, s of the worst inner sample and the trapezoid integral.
    Segment segment_bound(
      const Arm & arm,
      const Loop & loop,
      const BandOptions & options,
      double s_a,
      const Vector & q_a,
      const Sample & node_a,
      double s_b,
      const Vector & q_b,
      const Sample & node_b,
      BandWork & work,
      long & fk_calls)
    {
      const double ds = s_b - s_a, tol = options.tolerance;
      difference(arm, q_a, q_b, work.scratch_v);
      Curvature C{ds * ds * loop.curvature_bound() + acceleration_bound(arm, work.scratch_v, q_a, q_b), 0.0,
                  arm.kind == TaskKind::POSE, arm.orientation_weight};
      double step = C.position;
      if (C.pose)
      {
        double V, W;
        rotation_bound(arm, work.scratch_v, V, W);
        const double turn = ds * loop.angular_rate_bound() + V;
        C.rotation = std::sqrt(2.0) * (turn * turn + W);
        step += C.weight * C.rotation / std::sqrt(2.0);
      }
      std::vector<double> & ts = work.ts;
      std::vector<Sample> & samples = work.samples;
      const int n = options.bound_points;
      ts.resize(static_cast<std::size_t>(n) + 1);
      for (int k = 0; k <= n; ++k)
        ts[k] = k == n ? 1.0 : static_cast<double>(k) / n;
      work.corners.clear();
      loop.corners(s_a, s_b, work.corners);
      for (const double corner : work.corners)
      {
        const double t = (corner - s_a) / ds;
        const auto at = std::upper_bound(ts.begin(), ts.end(), t);
        if (at != ts.end() && t - *(at - 1) > kSameT && *at - t > kSameT)
          ts.insert(at, t);
      }
      const std::size_t last = ts.size() - 1;
      samples.assign(ts.size(), Sample{});
      samples[0] = node_a;
      samples[last] = node_b;
      bool failed = !(node_a.e <= tol && node_b.e <= tol);
      for (std::size_t k = 1; k < last; ++k)
      {
        samples[k] = sample(arm, loop, s_a, ds, q_a, q_b, ts[k], work, fk_calls);
        failed = failed || !(samples[k].e <= tol);
      }
      std::size_t i = 0;
      while (!failed && i + 1 < ts.size())
      {
        const double h = ts[i + 1] - ts[i], top = std::max(samples[i].e, samples[i + 1].e);
        if (interval_bound(samples[i], samples[i + 1], h, C) <= tol)
        {
          ++i;
          continue;
        }
        const double want = h * std::sqrt(step / (8 * kAim * (tol - top)));
        if (!(want < options.bound_samples))
          break;
        const int pieces = std::max(2, static_cast<int>(std::ceil(want)));
        if (static_cast<int>(ts.size()) + pieces - 1 > options.bound_samples || h / pieces * ds < options.min_segment)
          break;
        const double t_1 = ts[i];
        for (int j = 1; j < pieces && !failed; ++j)
        {
          const double t = t_1 + (static_cast<double>(j) / pieces) * h;
          const Sample e = sample(arm, loop, s_a, ds, q_a, q_b, t, work, fk_calls);
          ts.insert(ts.begin() + static_cast<std::ptrdiff_t>(i) + j, t);
          samples.insert(samples.begin() + static_cast<std::ptrdiff_t>(i) + j, e);
          failed = !(e.e <= tol);
        }
      }
      double bound = 0.0, integral = 0.0;
      for (std::size_t k = 0; k + 1 < ts.size(); ++k)
      {
        const double h = ts[k + 1] - ts[k];
        const double b = interval_bound(samples[k], samples[k + 1], h, C);
        if (std::isnan(samples[k].e) || std::isnan(samples[k + 1].e))
          bound = kNaN;
        else if (b > bound)
          bound = b;
        integral += 0.5 * (samples[k].e + samples[k + 1].e) * h;
      }
      std::size_t best = 1; // the first largest inner sample, or the first NaN
      for (std::size_t k = 2; k + 1 < ts.size() && !std::isnan(samples[best].e); ++k)
        if (std::isnan(samples[k].e) || samples[k].e > samples[best].e)
          best = k;
      return {bound, s_a + ts[best] * ds, integral * ds};
    }

    BandResult rejected(const Arm & arm, const Loop & loop, const Vector & q0, std::string reason)
    {
      BandResult result;
      result.status = Status::REJECTED;
      result.message = std::move(reason);
      result.s = {0.0, loop.s_max()};
      result.q = {q0, q0};
      result.q_m = Vector::Constant(arm.nq, kNaN);
      return result;
    }

    /// Problem.entry: q0 checked against x(0) and polished by Newton; false if rejected.
    bool entry(
      const Arm & arm,
      const Loop & loop,
      const BandOptions & options,
      Vector & q0,
      BandWork & work,
      std::string & reason)
    {
      if (!q0.allFinite())
      {
        reason = "entry configuration q0 = " + py_list(q0.data(), q0.size()) + " has non-finite values";
        return false;
      }
      Target x0;
      loop.point(0.0, x0);
      const SE3 & tip = placement(arm, work.kin, q0);
      residual(arm, tip, x0, work.e);
      const double offset = work.e.norm();
      if (offset > options.entry_tolerance)
      {
        Target fk;
        target_of(arm, tip, fk);
        const Index shown = std::min<Index>(3, fk.size());
        reason = "entry configuration q0 = " + py_list(q0.data(), q0.size(), 6) + " puts the tip at "
                 + py_list(fk.data(), shown, 6) + ", " + py_g(offset, 3)
                 + " m from the loop start x(0) = " + py_list(x0.data(), shown, 6) + " (tolerance "
                 + py_g(options.entry_tolerance) + " m)";
        return false;
      }
      if (offset < options.newton.tolerance)
        return true;
      const double * anchors[1] = {q0.data()};
      const NewtonResult polished =
        newton_solve(arm, work.kin, work.newton, options.newton, q0, x0, anchors, 1);
      if (!polished.converged)
      {
        reason = "entry configuration q0 = " + py_list(q0.data(), q0.size(), 6)
                 + " could not be brought onto x(0) = " + py_list(x0.data(), x0.size(), 6) + " (error "
                 + py_g(polished.error, 3) + " m)";
        return false;
      }
      q0 = work.newton.q;
      return true;
    }

    void failure(
      const Arm & arm,
      const BandOptions & options,
      const Vector & q,
      double error,
      double s_star,
      BandResult & result)
    {
      const std::vector<std::string> at_limit =
        options.newton.joint_limits ? arm.limits.at_limit(q) : std::vector<std::string>{};
      if (!at_limit.empty())
      {
        result.status = Status::JOINT_LIMITS;
        result.message = "x(s*=" + py_g(s_star, 6) + ") cannot be reached inside the joint limits "
                         + "(at a limit: " + py_join(at_limit, ", ") + "; error " + py_g(error, 3) + " m)";
        return;
      }
      result.status = Status::NEWTON_FAILED;
      result.message = "Newton did not reach x(s*=" + py_g(s_star, 6) + ") within "
                       + std::to_string(options.newton.max_iterations) + " iterations (error "
                       + py_g(error, 3) + " m)";
    }

    /// continuation() of reference/band.py: x(s*) reached from the node (s_from, q_from)
    /// through intermediate targets, the result in work.walk; false if every walk failed.
    bool continuation(
      const Arm & arm,
      const Loop & loop,
      const BandOptions & options,
      double s_from,
      const Vector & q_from,
      double s_star,
      const double * const * anchors,
      BandWork & work,
      int & iterations)
    {
      const int most = options.continuation_max;
      Target target;
      for (int count = options.continuation; count > 0 && count <= most;
           count = count > most / 2 ? most + 1 : 2 * count) // count *= 2, without overflow
      {
        work.walk = q_from;
        bool reached = true;
        for (int i = 1; i <= count && reached; ++i)
        {
          const double s = i == count ? s_star : s_from + (static_cast<double>(i) / count) * (s_star - s_from);
          loop.point(s, target);
          const NewtonResult step =
            newton_solve(arm, work.kin, work.newton, options.newton, work.walk, target, anchors, 2);
          iterations += step.iterations;
          reached = step.converged;
          if (reached)
            work.walk = work.newton.q;
        }
        if (reached)
          return true;
      }
      return false;
    }

    BandResult solve(
      const Arm & arm, const Loop & loop, const BandOptions & options, const Vector & q_entry, BandWork & work)
    {
      Vector q0 = q_entry;
      std::string reason;
      if (!entry(arm, loop, options, q0, work, reason))
        return rejected(arm, loop, q_entry, std::move(reason));

      const double s_max = loop.s_max();
      BandResult result;
      result.s = {0.0, s_max};
      result.q = {q0, q0};
      result.q_m = Vector::Constant(arm.nq, kNaN);
      std::vector<double> & s_nodes = result.s;
      std::vector<Vector> & q_nodes = result.q;
      const bool bound = uses_bound(arm, loop, options);
      std::vector<Sample> node_errors; // BOUND: the residual norms of each node
      // one segment's evaluation by the band's rule (node errors only under BOUND)
      auto evaluate = [&](double s_a, const Vector & q_a, const Sample & e_a, double s_b, const Vector & q_b,
                          const Sample & e_b) {
        if (bound)
          return segment_bound(arm, loop, options, s_a, q_a, e_a, s_b, q_b, e_b, work, result.fk_calls);
        const int points = points_for(options, s_b - s_a, s_max);
        result.fk_calls += points + 1;
        return segment_error(arm, loop, s_a, q_a, s_b, q_b, points, work);
      };
      auto node_error = [&](double s, const Vector & q) {
        if (!bound)
          return Sample{};
        return residuals(arm, loop, s, q, work, result.fk_calls);
      };
      node_errors.push_back(node_error(0.0, q0));
      node_errors.push_back(node_errors[0]);
      std::vector<Segment> segments = {evaluate(0.0, q0, node_errors[0], s_max, q0, node_errors[1])};
      const bool use_max = options.criterion == Criterion::MAX;
      while (true)
      {
        // the worst segment: the first whose error is within TIE of the largest (the two
        // halves of an out-and-back line are mirror images; rounding must not pick one)
        double largest = 0.0;
        for (const Segment & segment : segments)
          largest = std::max(largest, segment.max_error);
        std::size_t worst = 0;
        const double floor = (1.0 - kTie) * largest - kTieAbs;
        while (segments[worst].max_error < floor)
          ++worst;
        double measure = segments[worst].max_error;
        if (!use_max)
        {
          measure = 0.0;
          for (const Segment & segment : segments)
            measure += segment.integral_error;
        }
        if (measure <= options.tolerance)
        {
          result.message = "tracking error " + py_g(measure, 3) + " within tolerance " + py_g(options.tolerance);
          if (result.recovered_steps > 0)
            result.message += "; band steps recovered by continuation: " + std::to_string(result.recovered_steps);
          break;
        }
        if (static_cast<int>(s_nodes.size()) >= options.max_nodes)
        {
          result.status = Status::NODE_CAP;
          result.message = "reached " + std::to_string(options.max_nodes) + " nodes with tracking error "
                           + py_g(measure, 3);
          break;
        }
        const double s_a = s_nodes[worst], s_b = s_nodes[worst + 1];
        const double s_star = segments[worst].s_at_max;
        if (std::min(s_star - s_a, s_b - s_star) < options.min_segment)
        {
          result.status = Status::STALLED;
          result.message = "segment [" + py_g(s_a, 6) + ", " + py_g(s_b, 6) + "] cannot be split further";
          break;
        }
        const Vector & q_a = q_nodes[worst];
        const Vector & q_b = q_nodes[worst + 1];
        interpolate(arm, q_a, q_b, (s_star - s_a) / (s_b - s_a), work.start);
        Target target;
        loop.point(s_star, target);
        const double * anchors[2] = {q_a.data(), q_b.data()};
        const NewtonResult newton =
          newton_solve(arm, work.kin, work.newton, options.newton, work.start, target, anchors, 2);
        result.newton_iterations += newton.iterations;
        result.band_steps += 1;
        const Vector * solved = &work.newton.q;
        if (!newton.converged)
        {
          work.failed = work.newton.q; // continuation reuses the Newton workspace
          const bool left = s_star - s_a <= s_b - s_star;
          const double s_near = left ? s_a : s_b;
          if (!continuation(
                arm, loop, options, s_near, left ? q_a : q_b, s_star, anchors, work, result.newton_iterations))
          {
            failure(arm, options, work.failed, newton.error, s_star, result);
            if (options.continuation > 0)
              result.message += "; continuation from s=" + py_g(s_near, 6) + " in "
                                + std::to_string(options.continuation) + " to "
                                + std::to_string(options.continuation_max) + " steps failed too";
            break;
          }
          solved = &work.walk;
          result.recovered_steps += 1;
        }
        if (result.band_steps == 1)
          result.q_m = *solved;
        Vector q_star = *solved;
        const Sample e_star = node_error(s_star, q_star);
        const Segment left = evaluate(s_a, q_a, node_errors[worst], s_star, q_star, e_star);
        const Segment right = evaluate(s_star, q_star, e_star, s_b, q_b, node_errors[worst + 1]);
        node_errors.insert(node_errors.begin() + static_cast<std::ptrdiff_t>(worst) + 1, e_star);
        s_nodes.insert(s_nodes.begin() + worst + 1, s_star);
        q_nodes.insert(q_nodes.begin() + worst + 1, std::move(q_star));
        segments[worst] = left;
        segments.insert(segments.begin() + worst + 1, right);
      }

      double length = 0.0, max_error = segments[0].max_error, integral = 0.0;
      for (std::size_t k = 0; k + 1 < q_nodes.size(); ++k)
        length += distance(arm, q_nodes[k], q_nodes[k + 1], work.scratch_v);
      for (const Segment & segment : segments)
      {
        if (segment.max_error > max_error)
          max_error = segment.max_error;
        integral += segment.integral_error;
      }
      result.length_rad = length;
      result.max_error = max_error;
      result.integral_error = integral;
      return result;
    }
  } // namespace

  BandResult solve_band(
    const Arm & arm, const Loop & loop, const BandOptions & options, const Vector & q0, BandWork & work)
  {
    BandResult result;
    try
    {
      result = solve(arm, loop, options, q0, work);
    }
    catch (const std::exception & error) // e.g. from Pinocchio; recorded like solve_each does
    {
      result = rejected(arm, loop, q0, std::string("RuntimeError: ") + error.what());
    }
    result.x.resize(static_cast<Index>(result.s.size()), arm.target_size);
    for (std::size_t k = 0; k < result.s.size(); ++k)
    {
      loop.point(result.s[k], work.point);
      result.x.row(static_cast<Index>(k)) = work.point.transpose();
    }
    return result;
  }
} // namespace rik
