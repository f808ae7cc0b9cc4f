// Binding of the arm (arm.hpp), the X-loop (loop.hpp) and batched forward kinematics.
#include "python/binding.hpp"

#include "loop.hpp"
#include "parallel.hpp"

#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <memory>

namespace rik::python
{
  using namespace nb::literals;

  namespace
  {
    /// Tip placements of N configurations: translations (N, 3), rotations (N, 9) row by row.
    struct Placements
    {
      RowMatrix translations, rotations;
    };

    Placements fk_batch(const Arm & arm, const In2 & Q, int threads)
    {
      check_configurations(arm, Q, "Q");
      const Index n = static_cast<Index>(Q.shape(0));
      Placements out{RowMatrix(n, 3), RowMatrix(n, 9)};
      nb::gil_scoped_release release;
      parallel_for(
        static_cast<std::size_t>(n), threads, [&] { return std::make_unique<ArmWork>(arm); },
        [&](ArmWork & work, std::size_t i) {
          const SE3 & M = placement(arm, work, row(Q, i));
          const Index k = static_cast<Index>(i);
          out.translations.row(k) = M.translation().transpose();
          for (int r = 0; r < 3; ++r)
            out.rotations.row(k).segment<3>(3 * r) = M.rotation().row(r);
        });
      return out;
    }

    void check_pair(const Arm & a, const In1 & q_a, const In1 & q_b, const char * what)
    {
      require(a.has_acceleration_bound, std::string("this arm has no ") + what
                                          + " bound (a joint is not revolute or prismatic)");
      require(
        static_cast<int>(q_a.shape(0)) == a.nq && static_cast<int>(q_b.shape(0)) == a.nq,
        "q_a and q_b must have nq = " + std::to_string(a.nq) + " values");
    }
  } // namespace

  void bind_arm(nb::module_ & m)
  {
    nb::enum_<TaskKind>(m, "TaskKind", "The task map: XY (planar position), XYZ (position), POSE (position and rotation).")
      .value("XY", TaskKind::XY)
      .value("XYZ", TaskKind::XYZ)
      .value("POSE", TaskKind::POSE);

    nb::class_<Arm>(m, "Arm", "A Pinocchio model with its tip frame and task map.")
      .def(
        nb::init<const std::string &, int, TaskKind, double>(),
        "serialized_model"_a, "frame_id"_a, "task_kind"_a, "orientation_weight"_a = 0.1,
        "Arm(model.saveToString(), frame_id, task_kind, orientation_weight [m/rad])")
      .def_ro("nq", &Arm::nq)
      .def_ro("nv", &Arm::nv)
      .def_ro("m", &Arm::m)
      .def_ro("target_size", &Arm::target_size)
      .def_prop_ro("frame_id", [](const Arm & a) { return static_cast<int>(a.frame_id); })
      .def_ro("task_kind", &Arm::kind)
      .def_ro("orientation_weight", &Arm::orientation_weight)
      .def_ro("is_vector_space", &Arm::is_vector_space)
      .def_ro("error_weights", &Arm::error_weights, "(nv,) w with |e(q + dq) - e(q)| <= sum_i w_i |dq_i| [m].")
      .def_prop_ro("bounded_joints", [](const Arm & a) { return a.limits.names; })
      .def_ro("has_acceleration_bound", &Arm::has_acceleration_bound)
      .def(
        "acceleration_bound",
        [](const Arm & a, const In1 & q_a, const In1 & q_b) {
          check_pair(a, q_a, q_b, "acceleration");
          const Vector qa = vector(q_a), qb = vector(q_b);
          Vector v(a.nv);
          difference(a, qa, qb, v);
          return acceleration_bound(a, v, qa, qb);
        },
        "q_a"_a, "q_b"_a, "Upper bound [m] on ||d^2 p / dt^2|| of the tip along interpolate(q_a, q_b, t), t in [0, 1].")
      .def(
        "rotation_bound",
        [](const Arm & a, const In1 & q_a, const In1 & q_b) {
          check_pair(a, q_a, q_b, "rotation");
          Vector v(a.nv);
          difference(a, vector(q_a), vector(q_b), v);
          double V, W;
          rotation_bound(a, v, V, W);
          return std::sqrt(2.0) * (V * V + W);
        },
        "q_a"_a, "q_b"_a,
        "Upper bound on ||d^2 R / dt^2||_F of the tip rotation along interpolate(q_a, q_b, t): sqrt(2) (V^2 + W).");

    nb::class_<Loop>(m, "Loop", "An X-loop by arc length: polygon or circle, optionally with orientation.")
      .def_static(
        "polygon", [](const In2 & vertices) { return Loop::polygon(matrix(vertices)); }, "vertices"_a,
        "Closed polygon through vertices (K, d) at unit speed, x(0) = vertices[0].")
      .def_static(
        "circle",
        [](const In1 & center, double radius, const In1 & u, const In1 & v) {
          return Loop::circle(vector(center), radius, vector(u), vector(v));
        },
        "center"_a, "radius"_a, "u"_a, "v"_a, "Circle c + r (cos(s/r) u + sin(s/r) v).")
      .def_static(
        "pose",
        [](const Loop & position, const In1 & keyframe_s, const In2 & keyframe_rotations) {
          return Loop::pose(position, vector(keyframe_s), matrix(keyframe_rotations));
        },
        "position"_a, "keyframe_s"_a, "keyframe_rotations"_a,
        "Pose loop: a 3-D position loop with keyframes s (K,) and rotations (K, 9) row by row.")
      .def_prop_ro("s_max", &Loop::s_max)
      .def_prop_ro("dim", &Loop::dim)
      .def_prop_ro("is_pose", &Loop::is_pose)
      .def_prop_ro("curvature_bound", &Loop::curvature_bound)
      .def_prop_ro("angular_rate_bound", &Loop::angular_rate_bound)
      .def(
        "point",
        [](const Loop & loop, const In1 & s) {
          RowMatrix out(static_cast<Index>(s.shape(0)), loop.dim());
          Target x;
          for (Index i = 0; i < out.rows(); ++i)
          {
            loop.point(s.data()[i], x);
            out.row(i) = x.transpose();
          }
          return out;
        },
        "s"_a, "Points x(s), shape (len(s), dim).");

    nb::class_<Placements>(m, "Placements", "Tip placements of N configurations.")
      .def_ro("translations", &Placements::translations, "(N, 3) [m]")
      .def_prop_ro(
        "rotations",
        [](const Placements & p) {
          return owned(p.rotations.data(), {static_cast<std::size_t>(p.rotations.rows()), 3, 3});
        },
        "(N, 3, 3)", nb::rv_policy::move);
    m.def(
      "fk_batch", &fk_batch, "arm"_a, "Q"_a, "threads"_a = 1,
      "Tip placements at configurations Q (N, nq), over `threads` threads (0: one per core).");
  }
} // namespace rik::python
