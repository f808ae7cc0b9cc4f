// The elastic band (Algorithms 1 and 2), exactly as rik_pin.reference.band.solve_problem:
// entry check and polish (Problem.entry), then repeatedly: the segment with the largest
// tracking error on its even grid, Newton from L_cont(s*) = interpolate(q_a, q_b, lambda)
// with anchors (q_a, q_b), insertion of (s*, q); stopping on the criterion (max or
// integral), the node cap, a failed Newton run (joint limits / newton failed) or a segment
// too short to split (stalled). A failed Newton run is first retried by continuation: from
// the nearer neighbouring node (s_n, q_n) through the targets x(s_n + (i / k) (s* - s_n)),
// i = 1..k, each run from the last, k = continuation doubled up to continuation_max.
//
// Tracking rules (BandOptions::tracking): GRID evaluates each segment on points_for() equal
// steps (the paper's dense grid); BOUND samples it coarsely and refines only where the
// second-order bound ||r(t)|| <= max(||r_1||, ||r_2||) + C h^2 / 8 could exceed the tolerance
// (segment_bound() in band.cpp), so that a converged loop is certified pointwise. BOUND
// applies to the MAX criterion on arms with Arm::has_acceleration_bound (any task map, the
// pose's rotation through its chordal distance); otherwise the band uses GRID.
#pragma once

#include "arm.hpp"
#include "loop.hpp"
#include "newton.hpp"

#include <string>
#include <vector>

namespace rik
{
  /// StopReason of qloop.py; the codes are the order of kStatusNames.
  enum class Status : int
  {
    CONVERGED = 0,
    JOINT_LIMITS = 1,
    NEWTON_FAILED = 2,
    NODE_CAP = 3,
    REJECTED = 4,
    STALLED = 5
  };
  extern const char * const kStatusNames[6];

  enum class Criterion : int
  {
    MAX = 0,
    INTEGRAL = 1
  };

  enum class Tracking : int
  {
    BOUND = 0,
    GRID = 1
  };

  /// The fields of rik_pin.solver.BandOptions, Newton's nested.
  struct BandOptions
  {
    double tolerance = 1e-3;
    Criterion criterion = Criterion::MAX;
    NewtonOptions newton;
    int max_nodes = 2000;
    int points_per_segment = 16;
    int resolution = 256;
    double min_segment = 1e-7;
    double entry_tolerance = 1e-3;
    int continuation = 4;      // 0: off
    int continuation_max = 32; // >= continuation
    Tracking tracking = Tracking::BOUND;
    int bound_points = 4;   // BOUND: initial equal steps of a segment (>= 2)
    int bound_samples = 64; // BOUND: most samples of a segment (>= bound_points + 1)

    void validate() const;
  };

  struct BandResult
  {
    Status status = Status::CONVERGED;
    std::string message;
    std::vector<double> s;
    std::vector<Vector> q;
    double length_rad = kNaN;
    double max_error = kNaN;
    double integral_error = kNaN;
    int newton_iterations = 0;
    int band_steps = 0;
    int recovered_steps = 0; // band steps continuation recovered
    long fk_calls = 0;       // tip placements evaluated by the tracking check (not Newton's)
    Vector q_m; // NaN if no band step was taken
    RowMatrix x; // (K, target_size): the loop's points at the nodes
    double cpu_seconds = 0.0, wall_seconds = 0.0; // of this solve: its thread's CPU time, steady wall time
  };

  /// BOUND: residual norms at one sample: e = ||x(s) - k(q)|| [m], its position part p [m]
  /// and, for a pose, the chordal distance c = ||R*^T R - I||_F of the rotation error.
  struct Sample
  {
    double e = 0., p = 0., c = 0.;
  };

  /// Per-thread band workspace.
  struct BandWork
  {
    BandWork(const Arm & arm, const BandOptions & options);
    ArmWork kin;
    NewtonWork newton;
    Vector grid_q, start, scratch_v;
    Vector walk, failed; // continuation's iterate; the failed run's configuration
    Target point;
    TaskVector e;
    std::vector<double> errors;
    std::vector<double> ts, corners; // BOUND: a segment's samples t
    std::vector<Sample> samples;     // BOUND: their residual norms
  };

  /// Whether the band runs the BOUND rule with these options on this arm and loop.
  bool uses_bound(const Arm & arm, const Loop & loop, const BandOptions & options);

  /// Solve the band from entry q0 (nq,); a rejected entry comes back with Status::REJECTED.
  BandResult solve_band(
    const Arm & arm, const Loop & loop, const BandOptions & options, const Vector & q0, BandWork & work);
} // namespace rik
